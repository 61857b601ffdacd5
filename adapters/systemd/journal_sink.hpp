#pragma once
// An spdlog sink that sends each message to systemd-journald over the journal's native
// protocol (systemd's "Native Journal Protocol"): one AF_UNIX datagram per message to
// /run/systemd/journal/socket (or the path given: tests use a socket stand-in), holding
//   MESSAGE            the formatted text (the sink's pattern, "%v" by default)
//   PRIORITY           the syslog level: trace/debug 7, info 6, warn 4, error 3, critical 2
//   SYSLOG_IDENTIFIER  e.g. "startrackd"
//   SENSOR_ID          the daemon's sensor id, when set (set_sensor_id; "" = not sent)
//   CODE_FILE, CODE_LINE, CODE_FUNC  when the call site is known (SPDLOG_* macros)
// each as KEY=VALUE\n, or, for a value holding a newline, in the binary-safe form
// KEY\n <64-bit little-endian length> VALUE\n. So `journalctl -p warning -u startrackd` and
// `journalctl SENSOR_ID=...` filter by them.
//
// A message the socket refuses (journald not running, a datagram above its size limit) is
// written to stderr instead as "[level] text", so nothing is lost and nothing goes twice.
// Thread-safe (spdlog's base_sink with a mutex); never throws from log().

#include <spdlog/sinks/base_sink.h>

#include <filesystem>
#include <mutex>
#include <string>
#include <string_view>

namespace startrack::systemd {

// journald's socket of the native protocol.
inline constexpr const char* kJournalSocketPath = "/run/systemd/journal/socket";

// The syslog priority (0 emerg .. 7 debug) of an spdlog level.
int syslog_priority(spdlog::level::level_enum level);

// Appends one field to a native-protocol datagram: KEY=VALUE\n, or the binary-safe form when
// `value` holds a newline.
void append_journal_field(std::string& datagram, std::string_view key, std::string_view value);

class JournalSink final : public spdlog::sinks::base_sink<std::mutex> {
 public:
  // Opens an unbound datagram socket (throws std::system_error when it cannot); the journal
  // at `socket_path` need not exist yet.
  explicit JournalSink(std::string syslog_identifier,
                       std::filesystem::path socket_path = kJournalSocketPath);
  ~JournalSink() override;
  JournalSink(const JournalSink&) = delete;
  JournalSink& operator=(const JournalSink&) = delete;

  // SENSOR_ID of every later message ("" = the field is left out).
  void set_sensor_id(std::string sensor_id);

  // True when a socket is bound at the path now (a datagram socket connects to it; nothing
  // is sent). For start-up: the daemon logs to stderr when false.
  bool reachable() const;

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override;
  void flush_() override {}

 private:
  std::string identifier_;
  std::filesystem::path socket_path_;
  std::string sensor_id_;
  int fd_ = -1;
};

}  // namespace startrack::systemd
