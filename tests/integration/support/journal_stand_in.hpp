#pragma once
// A stand-in of systemd-journald's native socket for tests (these machines run no systemd):
// binds an AF_UNIX datagram socket at a path and parses each datagram as journald does
// (systemd's "Native Journal Protocol"): fields KEY=VALUE\n, or KEY\n + 64-bit little-endian
// length + VALUE + \n for binary-safe values. Written from the protocol's description, not
// from the sink's code, so a sink that speaks it wrongly fails here.

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace startrack::testing {

// One journal entry: its fields (a repeated key keeps the last value) and whether each was
// sent in the binary-safe form.
struct JournalEntry {
  std::map<std::string, std::string> fields;
  std::map<std::string, bool> binary;
  std::string field(const std::string& key) const {
    const auto it = fields.find(key);
    return it == fields.end() ? std::string() : it->second;
  }
};

// Parses one datagram; throws std::runtime_error on a malformed one.
inline JournalEntry parse_journal_datagram(const std::string& d) {
  JournalEntry e;
  std::size_t at = 0;
  while (at < d.size()) {
    const std::size_t line_end = d.find('\n', at);
    if (line_end == std::string::npos) throw std::runtime_error("field without a final newline");
    const std::string line = d.substr(at, line_end - at);
    const std::size_t eq = line.find('=');
    if (eq != std::string::npos) {
      e.fields[line.substr(0, eq)] = line.substr(eq + 1);
      e.binary[line.substr(0, eq)] = false;
      at = line_end + 1;
      continue;
    }
    // Binary-safe: KEY\n, 8 bytes little-endian size, value, \n.
    const std::size_t size_at = line_end + 1;
    if (size_at + 8 > d.size()) throw std::runtime_error("binary field " + line + ": no size");
    std::uint64_t size = 0;
    for (std::size_t i = 8; i-- > 0;)
      size = (size << 8) | static_cast<unsigned char>(d[size_at + i]);
    const std::size_t value_at = size_at + 8;
    if (value_at + size + 1 > d.size() || d[value_at + size] != '\n')
      throw std::runtime_error("binary field " + line + ": size " + std::to_string(size) +
                               " does not match the datagram");
    e.fields[line] = d.substr(value_at, size);
    e.binary[line] = true;
    at = value_at + size + 1;
  }
  return e;
}

class JournalStandIn {
 public:
  explicit JournalStandIn(std::filesystem::path path) : path_(std::move(path)) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw std::runtime_error("socket failed");
    std::filesystem::remove(path_);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    if (path_.native().size() >= sizeof address.sun_path)
      throw std::runtime_error("socket path too long: " + path_.string());
    std::strncpy(address.sun_path, path_.c_str(), sizeof address.sun_path - 1);
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
      ::close(fd_);
      throw std::runtime_error("bind failed: " + std::string(std::strerror(errno)));
    }
  }
  ~JournalStandIn() {
    ::close(fd_);
    std::filesystem::remove(path_);
  }
  JournalStandIn(const JournalStandIn&) = delete;
  JournalStandIn& operator=(const JournalStandIn&) = delete;

  const std::filesystem::path& path() const { return path_; }

  // The next entry, or nullopt after `timeout_ms` without one.
  std::optional<JournalEntry> receive(int timeout_ms = 2000) const {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return std::nullopt;
    std::string buffer(1 << 17, '\0');
    const ssize_t n = ::recv(fd_, buffer.data(), buffer.size(), 0);
    if (n < 0) return std::nullopt;
    buffer.resize(static_cast<std::size_t>(n));
    return parse_journal_datagram(buffer);
  }

  // Every entry until none arrives for `quiet_ms`.
  std::vector<JournalEntry> drain(int quiet_ms = 300) const {
    std::vector<JournalEntry> out;
    while (auto e = receive(quiet_ms)) out.push_back(std::move(*e));
    return out;
  }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

// A stand-in that reads on its own thread, as journald does: a sender blocks on a full socket
// queue (net.unix.max_dgram_qlen, 10 datagrams by default) otherwise.
class JournalRecorder {
 public:
  explicit JournalRecorder(std::filesystem::path path)
      : socket_(std::move(path)), thread_([this] { loop(); }) {}
  ~JournalRecorder() {
    stop_ = true;
    thread_.join();
  }
  JournalRecorder(const JournalRecorder&) = delete;
  JournalRecorder& operator=(const JournalRecorder&) = delete;

  const std::filesystem::path& path() const { return socket_.path(); }
  std::vector<JournalEntry> entries() {
    std::lock_guard lock(mutex_);
    return entries_;
  }

 private:
  void loop() {
    while (!stop_) {
      if (auto e = socket_.receive(50)) {
        std::lock_guard lock(mutex_);
        entries_.push_back(std::move(*e));
      }
    }
  }
  JournalStandIn socket_;
  std::mutex mutex_;
  std::vector<JournalEntry> entries_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace startrack::testing
