# core/sim (see docs/architecture.md)

# ---- startrack_sim_detector (image/extraction engineer): the pixel-level renderer ----------
add_library(startrack_sim_detector STATIC
  detector.cpp
  psf_fisher.cpp)
target_link_libraries(startrack_sim_detector
  PUBLIC startrack_image Eigen3::Eigen
  PRIVATE startrack_warnings)
# ---- end of startrack_sim_detector ---------------------------------------------------------

# ---- startrack_sim (simulator engineer): sky scene with exact ground truth -----------------
add_library(startrack_sim STATIC
  sensor_description.cpp
  sky_scene.cpp
  synthetic_sky.cpp)
target_link_libraries(startrack_sim
  PUBLIC startrack_sim_detector startrack_calib startrack_frames startrack_attitude
         startrack_astro
  PRIVATE startrack_warnings)
# ---- end of startrack_sim -------------------------------------------------------------------

# ---- startrack_sim_sequence (frame-source helper): frames along a motion profile -----------
add_library(startrack_sim_sequence STATIC sky_sequence.cpp)
target_link_libraries(startrack_sim_sequence
  PUBLIC startrack_sim startrack_catalog
  PRIVATE startrack_warnings)
# ---- end of startrack_sim_sequence ---------------------------------------------------------
