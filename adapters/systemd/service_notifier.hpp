#pragma once
// The sd_notify protocol (libsystemd) for startrackd under a Type=notify unit: READY=1 once
// the camera and DDS are up, STATUS=<text> for `systemctl status`, WATCHDOG=1 pings, and
// STOPPING=1 at the start of a shutdown (docs/operations.md).
//
// Outside systemd (NOTIFY_SOCKET unset) every call is a no-op that logs at debug level, so the
// daemon runs the same from a shell. A failure to send is logged as a warning and never
// throws: the service keeps running (systemd's start timeout or watchdog handles the rest).
// Thread-safe: each call sends one datagram.

#include <chrono>
#include <optional>
#include <string>
#include <string_view>

namespace startrack::systemd {

class ServiceNotifier {
 public:
  ServiceNotifier() = default;

  // True when NOTIFY_SOCKET is set (now), i.e. the messages go somewhere.
  bool enabled() const;

  // Each returns true when the message was sent, false when NOTIFY_SOCKET is unset or the
  // send failed.
  bool ready();                        // READY=1
  bool status(std::string_view text);  // STATUS=<text> (line breaks become spaces)
  bool watchdog();                     // WATCHDOG=1
  bool stopping();                     // STOPPING=1
  // READY=1 and STATUS=<text> in one message (systemd takes both at once).
  bool ready(std::string_view status_text);

  // The watchdog period systemd expects (WatchdogSec= of the unit, via WATCHDOG_USEC and
  // WATCHDOG_PID; sd_watchdog_enabled), or nullopt when the watchdog is off for this process.
  std::optional<std::chrono::microseconds> watchdog_interval() const;

  // Half of watchdog_interval() (systemd's recommendation for the ping period), or nullopt.
  std::optional<std::chrono::microseconds> watchdog_ping_interval() const;

 private:
  bool send(const std::string& message, std::string_view what);
};

// True when stderr is connected to the journal (JOURNAL_STREAM names stderr's device and
// inode), so log lines may carry "<N>" syslog priority prefixes instead of timestamps.
bool stderr_is_journal();

}  // namespace startrack::systemd
