# `startrack calibrate` on image files (FITS keywords for time, site, weather), end to end with
# real processes against the simulator's truth. Needs the catalog (fixture catalog_file) and
# the 10 deg pattern database (fixture wide_database, tests/integration/daemon).
startrack_add_test(NAME integration_calibrate_images LABEL integration
  SOURCES calibrate_images_test.cpp LIBS startrack_calib_fit startrack_fits nlohmann_json::nlohmann_json
  FIXTURES "catalog_file;wide_database" TIMEOUT 120)
target_compile_definitions(integration_calibrate_images PRIVATE
  STARTRACK_BIN="$<TARGET_FILE:startrack>")
add_dependencies(integration_calibrate_images startrack)
