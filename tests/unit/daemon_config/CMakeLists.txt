# unit tests of daemon/config (startrackd's typed settings)
startrack_add_test(NAME unit_daemon_config LABEL unit TIMEOUT 60
  SOURCES settings_test.cpp LIBS startrack_daemon_config startrack_calib_fit)
# the example config's source section against the sim plugin's parser
startrack_add_test(NAME unit_daemon_config_example LABEL unit TIMEOUT 60
  SOURCES example_source_test.cpp LIBS startrack_daemon_config startrack_sim_settings)
