# core/ident (identification/attitude engineer): pattern database, lost-in-space and tracking
# identification with verification.
add_library(startrack_ident STATIC
  pattern_shape.cpp
  sky_grid.cpp
  pattern_database.cpp
  verification_stamp.cpp
  false_match.cpp
  identifier.cpp
  star_list_simulation.cpp
  catalog_input.cpp
  point_sources.cpp)
target_link_libraries(startrack_ident
  PUBLIC startrack_attitude startrack_catalog startrack_astro Eigen3::Eigen
  PRIVATE startrack_warnings OpenSSL::Crypto)
