# core/ident: pattern database, lost-in-space and tracking identification with verification.
# startrack_ident: the production library (core/solve, the CLI's `db` commands, the daemon).
add_library(startrack_ident STATIC
  pattern_shape.cpp
  sky_grid.cpp
  pattern_database.cpp
  verification_stamp.cpp
  false_match.cpp
  identifier.cpp
  catalog_input.cpp
  point_sources.cpp)
target_link_libraries(startrack_ident
  PUBLIC startrack_attitude startrack_catalog startrack_astro Eigen3::Eigen
  PRIVATE startrack_warnings OpenSSL::Crypto)

# startrack_ident_star_lists: synthetic star lists (database stars through a pinhole, with
# noise, missing and false stars) for tests/unit/ident and bench/ident only, never linked by
# startrack, startrackd or their libraries.
add_library(startrack_ident_star_lists STATIC star_list_simulation.cpp)
target_link_libraries(startrack_ident_star_lists
  PUBLIC startrack_ident
  PRIVATE startrack_warnings)
