# startrack_calib: the sensor models (docs/conventions.md); for solve, calib_fit, sim, sip_wcs
# and the daemon's configuration.
add_library(startrack_calib STATIC
  sensor_model.cpp)
target_link_libraries(startrack_calib
  PUBLIC Eigen3::Eigen Ceres::ceres
  PRIVATE startrack_warnings)

# startrack_calib_fit: calibration against the stars: calibration data, the seed's
# single-frame fits, the multi-frame Ceres fit, validation statistics, calibration files and
# the calibration run shared by `startrack calibrate` and the daemon (docs/calibration.md).
add_library(startrack_calib_fit STATIC
  calibration_data.cpp
  single_frame_fit.cpp
  multi_frame_fit.cpp
  validation.cpp
  calibration_file.cpp
  frames_json.cpp
  calibration_run.cpp
  head_set_fit.cpp)
target_link_libraries(startrack_calib_fit
  PUBLIC startrack_calib startrack_astro startrack_attitude Eigen3::Eigen Ceres::ceres
         nlohmann_json::nlohmann_json
  PRIVATE startrack_warnings OpenSSL::Crypto)
