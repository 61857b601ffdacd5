#include "adapters/systemd/journal_sink.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <system_error>

namespace startrack::systemd {

namespace {

// The socket address of `path`; false when the path does not fit sun_path.
bool unix_address(const std::filesystem::path& path, sockaddr_un& address) {
  address = {};
  address.sun_family = AF_UNIX;
  const std::string& text = path.native();
  if (text.empty() || text.size() >= sizeof address.sun_path) return false;
  std::memcpy(address.sun_path, text.data(), text.size());
  return true;
}

}  // namespace

int syslog_priority(spdlog::level::level_enum level) {
  switch (level) {
    case spdlog::level::trace:
    case spdlog::level::debug:
      return 7;  // LOG_DEBUG
    case spdlog::level::info:
      return 6;  // LOG_INFO
    case spdlog::level::warn:
      return 4;  // LOG_WARNING
    case spdlog::level::err:
      return 3;  // LOG_ERR
    case spdlog::level::critical:
      return 2;  // LOG_CRIT
    case spdlog::level::off:
    case spdlog::level::n_levels:
      break;
  }
  return 6;
}

void append_journal_field(std::string& datagram, std::string_view key, std::string_view value) {
  datagram.append(key);
  if (value.find('\n') == std::string_view::npos) {
    datagram.push_back('=');
    datagram.append(value);
  } else {
    // KEY\n, the value's size as 64-bit little endian, the value, \n.
    datagram.push_back('\n');
    std::uint64_t size = value.size();
    for (int i = 0; i < 8; ++i) {
      datagram.push_back(static_cast<char>(size & 0xFFU));
      size >>= 8;
    }
    datagram.append(value);
  }
  datagram.push_back('\n');
}

JournalSink::JournalSink(std::string syslog_identifier, std::filesystem::path socket_path)
    : identifier_(std::move(syslog_identifier)), socket_path_(std::move(socket_path)) {
  set_pattern_("%v");
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "journal socket");
}

JournalSink::~JournalSink() {
  if (fd_ >= 0) ::close(fd_);
}

void JournalSink::set_sensor_id(std::string sensor_id) {
  std::lock_guard lock(mutex_);
  sensor_id_ = std::move(sensor_id);
}

bool JournalSink::reachable() const {
  sockaddr_un address;
  if (!unix_address(socket_path_, address)) return false;
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  const bool connected =
      ::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0;
  ::close(fd);
  return connected;
}

void JournalSink::sink_it_(const spdlog::details::log_msg& msg) {
  spdlog::memory_buf_t text;
  formatter_->format(msg, text);
  std::string_view message(text.data(), text.size());
  if (!message.empty() && message.back() == '\n') message.remove_suffix(1);

  std::string datagram;
  datagram.reserve(message.size() + 160);
  append_journal_field(datagram, "MESSAGE", message);
  append_journal_field(datagram, "PRIORITY", std::to_string(syslog_priority(msg.level)));
  append_journal_field(datagram, "SYSLOG_IDENTIFIER", identifier_);
  if (!sensor_id_.empty()) append_journal_field(datagram, "SENSOR_ID", sensor_id_);
  if (!msg.source.empty()) {
    append_journal_field(datagram, "CODE_FILE", msg.source.filename);
    append_journal_field(datagram, "CODE_LINE", std::to_string(msg.source.line));
    append_journal_field(datagram, "CODE_FUNC", msg.source.funcname);
  }

  sockaddr_un address;
  const bool sent = unix_address(socket_path_, address) &&
                    ::sendto(fd_, datagram.data(), datagram.size(), MSG_NOSIGNAL,
                             reinterpret_cast<const sockaddr*>(&address),
                             sizeof address) == static_cast<ssize_t>(datagram.size());
  if (!sent) {
    // Not lost: the unit's stderr goes to the journal too (as plain text).
    const auto level = spdlog::level::to_string_view(msg.level);
    std::fprintf(stderr, "[%.*s] %.*s\n", static_cast<int>(level.size()), level.data(),
                 static_cast<int>(message.size()), message.data());
  }
}

}  // namespace startrack::systemd
