# unit tests of daemon/config (startrackd's typed settings)
startrack_add_test(NAME unit_daemon_config LABEL unit TIMEOUT 60
  SOURCES settings_test.cpp LIBS startrack_daemon_config startrack_calib_fit)
# the example config's source section against the sim plugin's parser
startrack_add_test(NAME unit_daemon_config_example LABEL unit TIMEOUT 60
  SOURCES example_source_test.cpp LIBS startrack_daemon_config startrack_sim_settings)
# DDS Security settings: dds.security / dds.security_file, the security-file reader, the file
# checks of --check-config and of a secured participant, the CLI's identity options
startrack_add_test(NAME unit_dds_security_settings LABEL unit TIMEOUT 60
  SOURCES dds_security_settings_test.cpp
  LIBS startrack_daemon_config startrack_config startrack_dds startrack_cli_dds_security)
