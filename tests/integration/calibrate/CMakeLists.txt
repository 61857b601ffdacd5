# `startrack calibrate` on image files (FITS keywords for time, site, weather), end to end with
# real processes against the simulator's truth. Needs the catalog (fixture catalog_file) and
# the 10 deg pattern database (fixture wide_database, tests/integration/daemon).
startrack_add_test(NAME integration_calibrate_images LABEL integration
  SOURCES calibrate_images_test.cpp LIBS startrack_calib_fit startrack_fits nlohmann_json::nlohmann_json
  FIXTURES "catalog_file;wide_database" TIMEOUT 120)
target_compile_definitions(integration_calibrate_images PRIVATE
  STARTRACK_BIN="$<TARGET_FILE:startrack>")
add_dependencies(integration_calibrate_images startrack)

# `startrack calibrate --mounting --base-attitude` on a mounted head's FITS frames from a
# rolling ship plus an INS file (issue 15).
startrack_add_test(NAME integration_calibrate_ship_images LABEL integration
  SOURCES calibrate_ship_test.cpp LIBS startrack_calib_fit startrack_astro startrack_frames
  nlohmann_json::nlohmann_json FIXTURES "catalog_file;wide_database" TIMEOUT 120)
target_compile_definitions(integration_calibrate_ship_images PRIVATE
  STARTRACK_BIN="$<TARGET_FILE:startrack>")
add_dependencies(integration_calibrate_ship_images startrack)
