# startrack_systemd: the sd_notify protocol (READY, STATUS, WATCHDOG, STOPPING) on libsystemd,
# journald logging, and the signal handling (SIGTERM/SIGINT/SIGHUP read from a signalfd); for startrackd only.
# journal_sink.cpp: an spdlog sink speaking journald's native protocol (no libsystemd).
add_library(startrack_systemd STATIC
  service_notifier.cpp
  signal_waiter.cpp
  journal_sink.cpp)
target_link_libraries(startrack_systemd
  PUBLIC Threads::Threads spdlog::spdlog
  PRIVATE PkgConfig::SYSTEMD startrack_warnings)
