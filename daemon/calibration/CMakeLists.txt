# startrack_calibration_manager: remote calibration in startrackd, for its service. DDS-free:
# request/status types, the calibration directory (current.json), and the manager thread
# (docs/calibration.md, "Remote calibration in the daemon"). The reference places of
# the collected stars: core/solve/calibration_frames.hpp (shared with `startrack calibrate`).
add_library(startrack_calibration_manager STATIC
  calibration_request.cpp
  calibration_store.cpp
  calibration_manager.cpp
  calibration_router.cpp
  head_set_manager.cpp)
target_link_libraries(startrack_calibration_manager
  PUBLIC startrack_calibration_frames startrack_calib_fit startrack_attitude startrack_astro
         startrack_ident startrack_image Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE startrack_warnings)
target_link_libraries(startrack_calibration_manager PRIVATE startrack_version)
