# The Debian package end to end: scripts/package.sh, lintian, dpkg -i, the installed defaults,
# systemd-analyze on the installed units, dpkg -r and --purge (package_test.sh says what).
# It installs a package system-wide, so it runs only with STARTRACK_TEST_INSTALL_PACKAGE=1
# (.ci/run sets it and runs `ctest -L package` after the other tests); else it is skipped.
add_test(NAME package_install
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(package_install PROPERTIES LABELS package TIMEOUT 1500 RUN_SERIAL TRUE
  SKIP_RETURN_CODE 77 ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml")
