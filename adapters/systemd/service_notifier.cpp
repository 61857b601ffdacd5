#include "adapters/systemd/service_notifier.hpp"

#include <sys/stat.h>
#include <systemd/sd-daemon.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string>

#include <spdlog/spdlog.h>

namespace startrack::systemd {

bool ServiceNotifier::enabled() const {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  return socket != nullptr && *socket != '\0';
}

bool ServiceNotifier::send(const std::string& message, std::string_view what) {
  if (!enabled()) {
    spdlog::debug("not started by systemd (NOTIFY_SOCKET unset): {} not sent", what);
    return false;
  }
  const int result = sd_notify(0, message.c_str());
  if (result < 0) {
    spdlog::warn("sd_notify {} to {} failed: {}", what, std::getenv("NOTIFY_SOCKET"),
                 std::strerror(-result));
    return false;
  }
  spdlog::trace("sd_notify {}", what);
  return result > 0;
}

namespace {

// One line: the protocol separates assignments by newlines.
std::string single_line(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return out;
}

}  // namespace

bool ServiceNotifier::ready() {
  return send("READY=1", "READY=1");
}

bool ServiceNotifier::ready(std::string_view status_text) {
  return send("READY=1\nSTATUS=" + single_line(status_text), "READY=1 with STATUS");
}

bool ServiceNotifier::status(std::string_view text) {
  return send("STATUS=" + single_line(text), "STATUS");
}

bool ServiceNotifier::watchdog() {
  return send("WATCHDOG=1", "WATCHDOG=1");
}

bool ServiceNotifier::stopping() {
  return send("STOPPING=1", "STOPPING=1");
}

std::optional<std::chrono::microseconds> ServiceNotifier::watchdog_interval() const {
  std::uint64_t usec = 0;
  const int result = sd_watchdog_enabled(0, &usec);
  if (result < 0) {
    spdlog::warn("the systemd watchdog settings (WATCHDOG_USEC, WATCHDOG_PID) are not usable: {}",
                 std::strerror(-result));
    return std::nullopt;
  }
  if (result == 0 || usec == 0) return std::nullopt;
  return std::chrono::microseconds(static_cast<std::chrono::microseconds::rep>(usec));
}

std::optional<std::chrono::microseconds> ServiceNotifier::watchdog_ping_interval() const {
  const auto interval = watchdog_interval();
  if (!interval) return std::nullopt;
  return *interval / 2;
}

bool stderr_is_journal() {
  const char* stream = std::getenv("JOURNAL_STREAM");
  if (stream == nullptr) return false;
  unsigned long long device = 0, inode = 0;
  char* end = nullptr;
  device = std::strtoull(stream, &end, 10);
  if (end == stream || *end != ':') return false;
  const char* inode_text = end + 1;
  inode = std::strtoull(inode_text, &end, 10);
  if (end == inode_text || *end != '\0') return false;
  struct stat st {};
  if (fstat(2, &st) != 0) return false;
  return static_cast<unsigned long long>(st.st_dev) == device &&
         static_cast<unsigned long long>(st.st_ino) == inode;
}

}  // namespace startrack::systemd
