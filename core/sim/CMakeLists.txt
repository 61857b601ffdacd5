# core/sim: the simulator (docs/simulation.md).

# startrack_sim_detector: the pixel-level renderer (PSF, noise, saturation, defects) and the
# PSF Fisher bound; for startrack_sim, the extraction tests and benches.
add_library(startrack_sim_detector STATIC
  detector.cpp
  psf_fisher.cpp)
target_link_libraries(startrack_sim_detector
  PUBLIC startrack_image Eigen3::Eigen
  PRIVATE startrack_warnings)

# startrack_sim: sky scene with exact ground truth, sensor descriptions, synthetic skies; for
# `startrack simulate`, sim_sequence, ident_report and the simulation benches and tests.
add_library(startrack_sim STATIC
  sensor_description.cpp
  sky_scene.cpp
  synthetic_sky.cpp)
target_link_libraries(startrack_sim
  PUBLIC startrack_sim_detector startrack_calib startrack_frames startrack_attitude
         startrack_astro
  PRIVATE startrack_warnings)

# startrack_sim_sequence: frames along a motion profile (static, leading, ship); for the sim
# and replay frame sources and the fake camera.
add_library(startrack_sim_sequence STATIC sky_sequence.cpp ins_stream.cpp)
target_link_libraries(startrack_sim_sequence
  PUBLIC startrack_sim startrack_catalog
  PRIVATE startrack_warnings)
