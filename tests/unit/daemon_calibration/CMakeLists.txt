# unit tests of daemon/calibration
startrack_add_test(NAME unit_daemon_calibration LABEL unit TIMEOUT 60
  SOURCES calibration_manager_test.cpp
  LIBS startrack_calibration_manager startrack_sim startrack_seed_scenario)
