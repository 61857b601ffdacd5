# startrack_catalog: Stellarium import, the compact memory-mapped catalog file, cone queries;
# for ident (database build), sim_sequence and the CLI's catalog commands.
add_library(startrack_catalog STATIC
  star_catalog.cpp
  catalog_file.cpp
  cone_places.cpp
  geodesic_grid.cpp
  kstars_reference.cpp
  stellarium_import.cpp)
target_link_libraries(startrack_catalog
  PUBLIC startrack_astro
  PRIVATE startrack_warnings OpenSSL::Crypto nlohmann_json::nlohmann_json)
