# startrack: the CLI for operators and tests, one file per subcommand (cmd_*.cpp), wired in
# main.cpp.
add_executable(startrack
  main.cpp
  cmd_catalog.cpp
  cmd_simulate.cpp
  cmd_extract.cpp
  cmd_db.cpp
  cmd_solve.cpp
  cmd_calibrate.cpp
  cmd_monitor.cpp
  cmd_calibrate_remote.cpp
  cmd_fakecam.cpp)
target_link_libraries(startrack PRIVATE startrack_warnings CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(startrack PRIVATE
  STARTRACK_VERSION="${PROJECT_VERSION}"
  STARTRACK_STELLARIUM_STARS_DIR="${STARTRACK_STELLARIUM_STARS_DIR}"
  STARTRACK_STATE_DIR="${STARTRACK_STATE_DIR}")
# Each subcommand's owner adds its libraries here.
target_link_libraries(startrack PRIVATE startrack_catalog)
target_link_libraries(startrack PRIVATE startrack_image startrack_fits)
target_link_libraries(startrack PRIVATE startrack_sim_output startrack_sim)
target_link_libraries(startrack PRIVATE startrack_ident startrack_attitude)
target_link_libraries(startrack PRIVATE startrack_calib_fit startrack_calibration_frames startrack_fits_observation)
target_link_libraries(startrack PRIVATE startrack_dds)      # monitor, calibrate --remote
target_link_libraries(startrack PRIVATE startrack_fakecam)  # fakecam
target_link_libraries(startrack PRIVATE startrack_solve)
target_link_libraries(startrack PRIVATE startrack_fits_wcs)  # solve --wcs-dir
