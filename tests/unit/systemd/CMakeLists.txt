# unit tests of adapters/systemd (sd_notify protocol, signals, journald's native protocol) and of the unit file in deploy/
startrack_add_test(NAME unit_systemd LABEL unit TIMEOUT 60
  SOURCES service_notifier_test.cpp signal_waiter_test.cpp journal_sink_test.cpp
  LIBS startrack_systemd)
# systemd-analyze verify on deploy/startrackd.service (skipped when the tool is missing)
startrack_add_test(NAME unit_systemd_unit_file LABEL unit TIMEOUT 60
  SOURCES unit_file_test.cpp)
