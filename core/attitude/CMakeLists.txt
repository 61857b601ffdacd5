# startrack_attitude: Wahba solution with covariance, boresight/roll, apparent directions
# (aberration), yaw/pitch/roll to local level, the fusion of several heads (fusion.hpp); for
# ident, solve, calib_fit and sim.
add_library(startrack_attitude STATIC
  wahba.cpp
  fusion.cpp
  boresight.cpp
  apparent_directions.cpp
  local_level.cpp)
target_link_libraries(startrack_attitude
  PUBLIC startrack_frames startrack_astro Eigen3::Eigen
  PRIVATE startrack_warnings)

# startrack_frames: rotation and frame conventions (frames.hpp, docs/conventions.md): ICRS <->
# base from boresight/roll, NED at a site, base yaw/pitch/roll; for attitude and sim.
add_library(startrack_frames STATIC
  frames.cpp
  mounting.cpp)
target_link_libraries(startrack_frames
  PUBLIC startrack_astro Eigen3::Eigen
  PRIVATE startrack_warnings)
