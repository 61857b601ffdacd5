# startrackd end to end: real processes (startrackd, startrack calibrate --remote) on loopback
# DDS, checked against the simulator's truth. Need the catalog (fixture catalog_file) and the
# 10 deg pattern database (fixture wide_database, built here with the CLI).
add_test(NAME integration_daemon_database_build
  COMMAND startrack db build --catalog ${STARTRACK_STATE_DIR}/catalog.stcat
          --fov-min 8 --fov-max 12 --mag-limit 7 --out ${STARTRACK_STATE_DIR}/wide-10deg.stpdb)
set_tests_properties(integration_daemon_database_build PROPERTIES
  FIXTURES_SETUP wide_database FIXTURES_REQUIRED catalog_file LABELS integration TIMEOUT 300)

foreach(name attitude_stream lifecycle remote_calibration check_config remote_calibration_security
             fixed_pattern)
  startrack_add_test(NAME integration_daemon_${name} LABEL integration
    SOURCES ${name}_test.cpp LIBS startrack_dds startrack_attitude nlohmann_json::nlohmann_json
    FIXTURES "catalog_file;wide_database" TIMEOUT 300)
  target_compile_definitions(integration_daemon_${name} PRIVATE
    STARTRACKD_BIN="$<TARGET_FILE:startrackd>" STARTRACK_BIN="$<TARGET_FILE:startrack>")
  add_dependencies(integration_daemon_${name} startrackd startrack)
endforeach()

# The daemon solves through the same FrameSolver as `startrack solve`: the 8 real-sky ESA
# tetra3 frames replayed (skips without ../shared/data), and a rendered frame whose foreground
# blobs own the median width, solved by the compact second attempt.
startrack_add_test(NAME integration_daemon_realsky_replay LABEL integration
  SOURCES realsky_replay_test.cpp
  LIBS startrack_dds startrack_attitude startrack_astro nlohmann_json::nlohmann_json
  FIXTURES "catalog_file;wide_database" TIMEOUT 200)
startrack_add_test(NAME integration_daemon_compact_retry LABEL integration
  SOURCES compact_retry_test.cpp
  LIBS startrack_dds startrack_attitude startrack_sim_sequence startrack_sim_output startrack_fits
       startrack_ident startrack_image nlohmann_json::nlohmann_json
  FIXTURES "catalog_file;wide_database" TIMEOUT 200)
foreach(name realsky_replay compact_retry)
  target_compile_definitions(integration_daemon_${name} PRIVATE
    STARTRACKD_BIN="$<TARGET_FILE:startrackd>" STARTRACK_BIN="$<TARGET_FILE:startrack>")
  add_dependencies(integration_daemon_${name} startrackd)
endforeach()

# The daemon's Attitude through Fast DDS (the independent subscriber of tests/integration/fastdds).
if(TARGET fastdds_attitude_subscriber)
  startrack_add_test(NAME integration_daemon_fastdds_reader LABEL integration
    SOURCES fastdds_reader_test.cpp LIBS startrack_dds startrack_attitude nlohmann_json::nlohmann_json
    FIXTURES "catalog_file;wide_database" TIMEOUT 200)
  target_compile_definitions(integration_daemon_fastdds_reader PRIVATE
    STARTRACKD_BIN="$<TARGET_FILE:startrackd>" STARTRACK_BIN="$<TARGET_FILE:startrack>"
    FASTDDS_SUBSCRIBER="$<TARGET_FILE:fastdds_attitude_subscriber>")
  add_dependencies(integration_daemon_fastdds_reader startrackd fastdds_attitude_subscriber)
endif()

# Over GigE Vision on loopback: startrack fakecam -> the aravis plugin. GVCP port 3956 on
# 127.0.0.1 is shared with tests/integration/aravis: RESOURCE_LOCK gige_127_0_0_1; and it
# runs alone (RUN_SERIAL): GVCP timeouts under a loaded 2-core machine are not what it tests.
startrack_add_test(NAME integration_daemon_gige_camera LABEL integration
  SOURCES gige_camera_test.cpp LIBS startrack_dds startrack_attitude nlohmann_json::nlohmann_json
  FIXTURES "catalog_file;wide_database" TIMEOUT 300)
target_compile_definitions(integration_daemon_gige_camera PRIVATE
  STARTRACKD_BIN="$<TARGET_FILE:startrackd>" STARTRACK_BIN="$<TARGET_FILE:startrack>")
add_dependencies(integration_daemon_gige_camera startrackd startrack)
set_tests_properties(integration_daemon_gige_camera PROPERTIES RESOURCE_LOCK gige_127_0_0_1 RUN_SERIAL TRUE)
# DDS Security end to end (issue 14): the identities of deploy/security/make-security.sh, the
# daemon secured, refused/never-matching participants, and a tcpdump capture of lo (root;
# tcpdump from scripts/debian-packages.txt: without it the test fails, it does not skip).
find_program(STARTRACK_TCPDUMP tcpdump PATHS /usr/sbin /usr/bin)
if(NOT STARTRACK_TCPDUMP)
  set(STARTRACK_TCPDUMP "")
endif()
startrack_add_test(NAME integration_daemon_dds_security LABEL integration
  SOURCES dds_security_test.cpp
  LIBS startrack_dds startrack_attitude startrack_config nlohmann_json::nlohmann_json
  FIXTURES "catalog_file;wide_database" TIMEOUT 600)
target_compile_definitions(integration_daemon_dds_security PRIVATE
  STARTRACKD_BIN="$<TARGET_FILE:startrackd>" STARTRACK_BIN="$<TARGET_FILE:startrack>"
  TCPDUMP_BIN="${STARTRACK_TCPDUMP}")
add_executable(dds_security_probe dds_security_probe.cpp)
target_link_libraries(dds_security_probe PRIVATE startrack_dds startrack_config startrack_warnings)
target_compile_definitions(integration_daemon_dds_security PRIVATE
  DDS_SECURITY_PROBE="$<TARGET_FILE:dds_security_probe>")
add_dependencies(integration_daemon_dds_security startrackd startrack dds_security_probe)
# The capture sees all of lo: alone on the machine, and no other test's daemon in it.
set_tests_properties(integration_daemon_dds_security PROPERTIES RUN_SERIAL TRUE)
# The remote calibration checks the attitude never pauses while the fit runs: alone on the
# machine, so another test's load does not make the simulator skip frames.
set_tests_properties(integration_daemon_remote_calibration PROPERTIES RUN_SERIAL TRUE)
# A remote leading calibration with time.iers_file and position.from_dds: the fit uses each
# frame's own conditions (the IERS UT1, the ShipPosition's site), checked against the truth.
startrack_add_test(NAME integration_daemon_remote_calibration_conditions LABEL integration
  SOURCES remote_calibration_conditions_test.cpp
  LIBS startrack_dds startrack_attitude startrack_calib_fit startrack_sim_output
       nlohmann_json::nlohmann_json
  FIXTURES "catalog_file;wide_database" TIMEOUT 300)
target_compile_definitions(integration_daemon_remote_calibration_conditions PRIVATE
  STARTRACKD_BIN="$<TARGET_FILE:startrackd>" STARTRACK_BIN="$<TARGET_FILE:startrack>")
add_dependencies(integration_daemon_remote_calibration_conditions startrackd startrack)
set_tests_properties(integration_daemon_remote_calibration_conditions PROPERTIES RUN_SERIAL TRUE)
# Operations: `startrack status`, `startrack calibration list/show/rollback` (a rollback over
# DDS), journald-native logging to a stand-in socket, --version.
startrack_add_test(NAME integration_daemon_operations LABEL integration
  SOURCES operations_test.cpp LIBS startrack_dds startrack_attitude startrack_calib_fit
          nlohmann_json::nlohmann_json
  FIXTURES "catalog_file;wide_database" TIMEOUT 400)
target_compile_definitions(integration_daemon_operations PRIVATE
  STARTRACKD_BIN="$<TARGET_FILE:startrackd>" STARTRACK_BIN="$<TARGET_FILE:startrack>")
add_dependencies(integration_daemon_operations startrackd startrack)
# The lifecycle test writes calibration files of its own (the corrupt-current fallback).
target_link_libraries(integration_daemon_lifecycle PRIVATE startrack_calib_fit)
# The INS as the base reference (issue 15): startrack navsim's BaseAttitude stream beside the
# sim source (live star-minus-INS comparison with a heading bias), and bad INS input over DDS.
startrack_add_test(NAME integration_daemon_base_attitude LABEL integration
  SOURCES base_attitude_test.cpp LIBS startrack_dds startrack_attitude nlohmann_json::nlohmann_json
  FIXTURES "catalog_file;wide_database" TIMEOUT 300)
target_compile_definitions(integration_daemon_base_attitude PRIVATE
  STARTRACKD_BIN="$<TARGET_FILE:startrackd>" STARTRACK_BIN="$<TARGET_FILE:startrack>"
  NAVSIM_BIN="$<TARGET_FILE:startrack-navsim>")
add_dependencies(integration_daemon_base_attitude startrackd startrack-navsim)
# Two heads over GigE Vision (issue 16): two fakecams -> one startrackd with a heads: list ->
# DDS; in its own network namespace (root), so its GVCP addresses and DDS domain 44 are its own.
startrack_add_test(NAME integration_daemon_heads_gige LABEL integration
  SOURCES heads_gige_test.cpp LIBS startrack_dds startrack_attitude nlohmann_json::nlohmann_json
  FIXTURES "catalog_file;wide_database" TIMEOUT 120)
target_compile_definitions(integration_daemon_heads_gige PRIVATE
  STARTRACKD_BIN="$<TARGET_FILE:startrackd>" STARTRACK_BIN="$<TARGET_FILE:startrack>")
add_dependencies(integration_daemon_heads_gige startrackd startrack)
# A remote leading calibration on a ship underway against navsim's noisy INS (issue 15).
startrack_add_test(NAME integration_daemon_remote_ship_calibration LABEL integration
  SOURCES remote_ship_calibration_test.cpp
  LIBS startrack_dds startrack_attitude startrack_calib_fit startrack_sim_output
       nlohmann_json::nlohmann_json
  FIXTURES "catalog_file;wide_database" TIMEOUT 120)
target_compile_definitions(integration_daemon_remote_ship_calibration PRIVATE
  STARTRACKD_BIN="$<TARGET_FILE:startrackd>" STARTRACK_BIN="$<TARGET_FILE:startrack>"
  NAVSIM_BIN="$<TARGET_FILE:startrack-navsim>")
add_dependencies(integration_daemon_remote_ship_calibration startrackd startrack startrack-navsim)
set_tests_properties(integration_daemon_remote_ship_calibration PROPERTIES RUN_SERIAL TRUE)
# The set calibration of two sim heads (issue 16 item 3): `startrack calibrate --remote`
# without a head -> the daemon's joint set fit, both heads' models applied as one unit; DDS
# domain 58 (its own). Two renders a second: alone on the machine.
startrack_add_test(NAME integration_daemon_remote_set_calibration LABEL integration
  SOURCES remote_set_calibration_test.cpp
  LIBS startrack_dds startrack_attitude startrack_calib_fit nlohmann_json::nlohmann_json
  FIXTURES "catalog_file;wide_database" TIMEOUT 120)
target_compile_definitions(integration_daemon_remote_set_calibration PRIVATE
  STARTRACKD_BIN="$<TARGET_FILE:startrackd>" STARTRACK_BIN="$<TARGET_FILE:startrack>")
add_dependencies(integration_daemon_remote_set_calibration startrackd startrack)
set_tests_properties(integration_daemon_remote_set_calibration PROPERTIES RUN_SERIAL TRUE)
