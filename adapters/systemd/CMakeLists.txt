# startrack_systemd: the sd_notify protocol (READY, STATUS, WATCHDOG, STOPPING) on libsystemd,
# and the signal handling (SIGTERM/SIGINT/SIGHUP read from a signalfd); for startrackd only.
add_library(startrack_systemd STATIC
  service_notifier.cpp
  signal_waiter.cpp)
target_link_libraries(startrack_systemd
  PUBLIC Threads::Threads
  PRIVATE PkgConfig::SYSTEMD spdlog::spdlog startrack_warnings)
