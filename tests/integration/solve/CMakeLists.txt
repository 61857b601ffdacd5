# `startrack solve` as a real process: bad input (docs/attitude.md "Bad input") on the 10 deg
# database of tests/integration/daemon (fixture wide_database), and its WCS read by
# astropy and astrometry.net's wcsinfo.
startrack_add_test(NAME integration_solve_bad_input LABEL integration
  SOURCES bad_input_test.cpp LIBS nlohmann_json::nlohmann_json PkgConfig::CFITSIO
  FIXTURES "catalog_file;wide_database" TIMEOUT 200)
target_compile_definitions(integration_solve_bad_input PRIVATE
  STARTRACK_BIN="$<TARGET_FILE:startrack>")
add_dependencies(integration_solve_bad_input startrack)

# The WCS headers read by astropy (skipped with a message when python3-astropy is absent)
# and astrometry.net's wcsinfo.
startrack_add_test(NAME integration_solve_wcs_readers LABEL integration
  SOURCES wcs_readers_test.cpp LIBS startrack_fits_wcs nlohmann_json::nlohmann_json
  TIMEOUT 120)

# solve --calibration --time --wcs-dir end to end: catalog places through the written
# TAN-SIP header land on the rendered stars.
startrack_add_test(NAME integration_solve_wcs_cli LABEL integration
  SOURCES wcs_cli_test.cpp LIBS startrack_calib_fit nlohmann_json::nlohmann_json
  FIXTURES "catalog_file;wide_database" TIMEOUT 120)
target_compile_definitions(integration_solve_wcs_cli PRIVATE
  STARTRACK_BIN="$<TARGET_FILE:startrack>")
add_dependencies(integration_solve_wcs_cli startrack)

# Time, site and weather from the FITS keywords: refraction removed from yaw/pitch/roll.
startrack_add_test(NAME integration_solve_refraction LABEL integration
  SOURCES refraction_cli_test.cpp LIBS startrack_calib_fit nlohmann_json::nlohmann_json
  FIXTURES "catalog_file;wide_database" TIMEOUT 120)
target_compile_definitions(integration_solve_refraction PRIVATE
  STARTRACK_BIN="$<TARGET_FILE:startrack>")
add_dependencies(integration_solve_refraction startrack)

# solve-field's habits in `startrack solve`: stdin names, --ra/--dec/--radius, --scale-*,
# the database-range reason, --centroids (JSON lines, FITS .xyls), --corr-dir,
# --new-fits-dir, exit codes and the nearest subcommand.
startrack_add_test(NAME integration_solve_field_habits LABEL integration
  SOURCES solve_field_cli_test.cpp LIBS startrack_fits startrack_astro nlohmann_json::nlohmann_json
  FIXTURES "catalog_file;wide_database" TIMEOUT 300)
target_compile_definitions(integration_solve_field_habits PRIVATE
  STARTRACK_BIN="$<TARGET_FILE:startrack>")
add_dependencies(integration_solve_field_habits startrack)

# solve --dark/--flat on bad calibration frames: each error names the file and the value.
startrack_add_test(NAME integration_solve_dark_flat LABEL integration
  SOURCES dark_flat_cli_test.cpp LIBS nlohmann_json::nlohmann_json PkgConfig::CFITSIO
  FIXTURES "catalog_file;wide_database" TIMEOUT 120)
target_compile_definitions(integration_solve_dark_flat PRIVATE
  STARTRACK_BIN="$<TARGET_FILE:startrack>")
add_dependencies(integration_solve_dark_flat startrack)
