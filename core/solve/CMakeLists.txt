# startrack_solve: one frame in, one attitude out (extraction, every identification attempt,
# attitude through the sensor model or the fitted pinhole), the frame conditions, the solve
# session (model in use, tracking prior) and the one table of solver settings; shared by
# `startrack solve`, the daemon and the calibration manager.
add_library(startrack_solve STATIC
  frame_solver.cpp frame_conditions.cpp solve_session.cpp solver_settings.cpp
  head_observation.cpp)
target_link_libraries(startrack_solve
  PUBLIC startrack_image startrack_ident startrack_attitude startrack_calib Eigen3::Eigen
  PRIVATE startrack_warnings)

# startrack_calibration_frames: solved frames -> calibration frames (reference places of the
# matched stars); shared by the daemon's remote calibration and `startrack calibrate` on images.
add_library(startrack_calibration_frames STATIC calibration_frames.cpp)
target_link_libraries(startrack_calibration_frames
  PUBLIC startrack_solve startrack_calib_fit startrack_astro startrack_attitude Eigen3::Eigen
  PRIVATE startrack_warnings)

# startrack_sip_wcs: the FITS TAN / TAN-SIP WCS equivalent to a solved frame (pure fit); for
# adapters/fits/wcs_file (`startrack solve --wcs-dir`).
add_library(startrack_sip_wcs STATIC sip_wcs.cpp)
target_link_libraries(startrack_sip_wcs
  PUBLIC startrack_calib Eigen3::Eigen
  PRIVATE startrack_warnings)
