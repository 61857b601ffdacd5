# One frame in, one attitude out (extraction, identification, attitude through the sensor
# model): shared by `startrack solve`, the daemon's workers and the calibration manager.
add_library(startrack_solve STATIC frame_solver.cpp)
target_link_libraries(startrack_solve
  PUBLIC startrack_image startrack_ident startrack_attitude startrack_calib Eigen3::Eigen
  PRIVATE startrack_warnings)
