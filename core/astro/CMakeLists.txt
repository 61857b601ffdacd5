# startrack_astro: time scales (POSIX time, UTC, TAI, TT, UT1), sidereal time, apparent and
# observed places, gnomonic projection; under every layer that needs a time or a place.
add_library(startrack_astro STATIC
  time_scales.cpp
  posix_time.cpp
  earth_orientation.cpp
  sidereal.cpp
  site.cpp
  places.cpp
  gnomonic.cpp)
target_link_libraries(startrack_astro
  PUBLIC Eigen3::Eigen PkgConfig::ERFA
  PRIVATE startrack_warnings)
