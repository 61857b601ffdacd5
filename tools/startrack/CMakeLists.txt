# The `startrack` CLI: one file per subcommand (cmd_*.cpp). `startrack` itself holds the
# commands a one-image process needs; calibrate, monitor and fakecam are helper executables
# `startrack-CMD` that `startrack CMD` executes (external_commands.hpp), so Ceres, Cyclone DDS
# and Aravis are loaded only by the processes that use them (docs/identification.md, start-up).
set(startrack_cli_definitions
  STARTRACK_VERSION="${PROJECT_VERSION}"
  # The installed paths (state directory, stellarium-data): generated/install_paths.hpp.
)
add_library(startrack_cli_main STATIC run_cli.cpp state_paths.cpp)
target_link_libraries(startrack_cli_main PUBLIC CLI11::CLI11 startrack_install_paths startrack_version
  PRIVATE startrack_warnings)
target_compile_definitions(startrack_cli_main PRIVATE ${startrack_cli_definitions})

add_executable(startrack
  main.cpp
  external_commands.cpp
  cmd_catalog.cpp
  cmd_simulate.cpp
  cmd_extract.cpp
  cmd_db.cpp
  cmd_solve.cpp)
target_compile_definitions(startrack PRIVATE ${startrack_cli_definitions})
target_link_libraries(startrack PRIVATE startrack_cli_main startrack_warnings
  nlohmann_json::nlohmann_json)
target_link_libraries(startrack PRIVATE startrack_catalog)
target_link_libraries(startrack PRIVATE startrack_image startrack_fits startrack_fits_observation)
target_link_libraries(startrack PRIVATE startrack_sim_output startrack_sim)
# simulate --motion ship: the ship profile and its INS file.
target_link_libraries(startrack PRIVATE startrack_sim_sequence startrack_ins_file startrack_cli_ins)
target_link_libraries(startrack PRIVATE startrack_ident startrack_attitude)
target_link_libraries(startrack PRIVATE startrack_solve)
# solve --calibration reads calibration files (calibration_file.cpp); no Ceres code is pulled in.
target_link_libraries(startrack PRIVATE startrack_calib_fit)
target_link_libraries(startrack PRIVATE startrack_fits_wcs)  # solve --wcs-dir

# The simulated INS options and records of simulate and navsim (ins_options.hpp).
add_library(startrack_cli_ins STATIC ins_options.cpp)
target_link_libraries(startrack_cli_ins PUBLIC CLI11::CLI11 startrack_sim_sequence startrack_ins_file
  PRIVATE startrack_attitude startrack_warnings)

# The DDS Security options of the DDS commands (calibrate --remote, monitor).
add_library(startrack_cli_dds_security STATIC dds_security_options.cpp)
target_link_libraries(startrack_cli_dds_security PUBLIC CLI11::CLI11
  PRIVATE startrack_config startrack_warnings)


# The client of a CalibrationRequest (remote_request.hpp): calibrate --remote and
# calibration rollback.
add_library(startrack_cli_remote STATIC cmd_calibrate_remote.cpp)
target_link_libraries(startrack_cli_remote PUBLIC startrack_cli_main startrack_dds
  PUBLIC startrack_cli_dds_security PRIVATE startrack_config startrack_warnings startrack_astro)

add_executable(startrack-calibrate calibrate_main.cpp cmd_calibrate.cpp)
target_compile_definitions(startrack-calibrate PRIVATE ${startrack_cli_definitions})
target_link_libraries(startrack-calibrate PRIVATE startrack_cli_main startrack_cli_remote
  startrack_warnings
  nlohmann_json::nlohmann_json startrack_fits startrack_fits_observation startrack_sim_output
  startrack_ident startrack_calib_fit startrack_calibration_frames startrack_solve
  startrack_dds startrack_cli_dds_security startrack_svg  # startrack_svg: --report figures
  startrack_ins_file)  # --base-attitude

add_executable(startrack-monitor monitor_main.cpp cmd_monitor.cpp)
target_compile_definitions(startrack-monitor PRIVATE ${startrack_cli_definitions})
target_link_libraries(startrack-monitor PRIVATE startrack_cli_main startrack_warnings
  nlohmann_json::nlohmann_json startrack_dds startrack_cli_dds_security)

add_executable(startrack-fakecam fakecam_main.cpp cmd_fakecam.cpp)
target_compile_definitions(startrack-fakecam PRIVATE ${startrack_cli_definitions})
target_link_libraries(startrack-fakecam PRIVATE startrack_cli_main startrack_warnings
  startrack_fakecam startrack_sim_settings)

# navsim: a simulated INS publishing startrack/BaseAttitude beside a startrackd on its sim
# source (the same motion and epoch; core/sim/ins_stream).
add_executable(startrack-navsim navsim_main.cpp cmd_navsim.cpp)
target_compile_definitions(startrack-navsim PRIVATE ${startrack_cli_definitions})
target_link_libraries(startrack-navsim PRIVATE startrack_cli_main startrack_warnings
  startrack_dds startrack_cli_dds_security startrack_sim_settings startrack_sim_sequence
  startrack_config startrack_ins_file startrack_cli_ins)

# status: the latest SensorHealth and CalibrationStatus of every sensor (one-shot).
add_executable(startrack-status status_main.cpp cmd_status.cpp)
target_compile_definitions(startrack-status PRIVATE ${startrack_cli_definitions})
target_link_libraries(startrack-status PRIVATE startrack_cli_main startrack_warnings
  nlohmann_json::nlohmann_json startrack_dds startrack_astro startrack_cli_dds_security)

# calibration list | show | rollback: the calibrations of the state directory; a rollback is a
# CalibrationRequest (startrack_cli_remote).
add_executable(startrack-calibration calibration_main.cpp cmd_calibration.cpp)
target_compile_definitions(startrack-calibration PRIVATE ${startrack_cli_definitions})
target_link_libraries(startrack-calibration PRIVATE startrack_cli_main startrack_cli_remote
  startrack_warnings nlohmann_json::nlohmann_json startrack_calib_fit startrack_cli_dds_security)

# Building (and testing) `startrack` builds the commands it runs.
add_dependencies(startrack startrack-calibrate startrack-monitor startrack-fakecam
  startrack-status startrack-calibration startrack-navsim)
