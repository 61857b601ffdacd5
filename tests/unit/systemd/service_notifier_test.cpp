// The sd_notify protocol as systemd sees it: the test binds its own AF_UNIX datagram socket
// (a path, and the abstract "@name" form), points NOTIFY_SOCKET at it and reads what the
// notifier sends. Without NOTIFY_SOCKET nothing is sent and nothing fails.
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

#include "adapters/systemd/service_notifier.hpp"

namespace startrack::systemd {
namespace {

// A datagram socket bound like systemd's notify socket; NOTIFY_SOCKET is set while it lives.
class NotifySocket {
 public:
  // `abstract`: Linux abstract namespace (NOTIFY_SOCKET="@name"), else a file path.
  explicit NotifySocket(bool abstract) {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw std::runtime_error("socket failed");
    const std::string name = "startrack-notify-test-" + std::to_string(getpid());
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    socklen_t length = 0;
    if (abstract) {
      address.sun_path[0] = '\0';  // abstract: a leading NUL, no file
      std::memcpy(address.sun_path + 1, name.data(), name.size());
      length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + 1 + name.size());
      env_value_ = "@" + name;
    } else {
      path_ = std::filesystem::temp_directory_path() / (name + ".sock");
      std::filesystem::remove(path_);
      std::strncpy(address.sun_path, path_.c_str(), sizeof address.sun_path - 1);
      length = static_cast<socklen_t>(sizeof address);
      env_value_ = path_.string();
    }
    if (bind(fd_, reinterpret_cast<const sockaddr*>(&address), length) != 0) {
      close(fd_);
      throw std::runtime_error("bind failed: " + std::string(std::strerror(errno)));
    }
    setenv("NOTIFY_SOCKET", env_value_.c_str(), 1);
  }
  ~NotifySocket() {
    unsetenv("NOTIFY_SOCKET");
    close(fd_);
    if (!path_.empty()) std::filesystem::remove(path_);
  }

  // The next datagram, or nullopt after `timeout_ms`.
  std::optional<std::string> receive(int timeout_ms = 2000) const {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) != 1) return std::nullopt;
    char buffer[4096];
    const ssize_t n = recv(fd_, buffer, sizeof buffer, 0);
    if (n < 0) return std::nullopt;
    return std::string(buffer, static_cast<std::size_t>(n));
  }

 private:
  int fd_ = -1;
  std::filesystem::path path_;
  std::string env_value_;
};

void expect_protocol(const NotifySocket& socket) {
  ServiceNotifier notifier;
  EXPECT_TRUE(notifier.enabled());
  EXPECT_TRUE(notifier.ready());
  EXPECT_EQ(socket.receive(), "READY=1");
  EXPECT_TRUE(notifier.status("solving: 2.0 fps,\nlatency 80 ms"));
  EXPECT_EQ(socket.receive(), "STATUS=solving: 2.0 fps, latency 80 ms");  // one line
  EXPECT_TRUE(notifier.watchdog());
  EXPECT_EQ(socket.receive(), "WATCHDOG=1");
  EXPECT_TRUE(notifier.ready("camera and DDS up"));
  EXPECT_EQ(socket.receive(), "READY=1\nSTATUS=camera and DDS up");
  EXPECT_TRUE(notifier.stopping());
  EXPECT_EQ(socket.receive(), "STOPPING=1");
  EXPECT_EQ(socket.receive(100), std::nullopt);  // nothing else was sent
}

TEST(ServiceNotifier, SendsReadyStatusWatchdogStoppingToAPathSocket) {
  const NotifySocket socket(/*abstract=*/false);
  expect_protocol(socket);
}

TEST(ServiceNotifier, SendsToAnAbstractSocket) {
  const NotifySocket socket(/*abstract=*/true);
  expect_protocol(socket);
}

TEST(ServiceNotifier, WithoutNotifySocketNothingFails) {
  unsetenv("NOTIFY_SOCKET");
  ServiceNotifier notifier;
  EXPECT_FALSE(notifier.enabled());
  EXPECT_FALSE(notifier.ready());
  EXPECT_FALSE(notifier.status("x"));
  EXPECT_FALSE(notifier.watchdog());
  EXPECT_FALSE(notifier.stopping());
}

TEST(ServiceNotifier, SocketThatIsGoneIsReportedNotThrown) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("startrack-no-such-socket-" + std::to_string(getpid())))
                               .string();
  setenv("NOTIFY_SOCKET", path.c_str(), 1);
  ServiceNotifier notifier;
  EXPECT_FALSE(notifier.ready());
  unsetenv("NOTIFY_SOCKET");
}

TEST(ServiceNotifier, WatchdogIntervalFromTheEnvironment) {
  ServiceNotifier notifier;
  unsetenv("WATCHDOG_USEC");
  unsetenv("WATCHDOG_PID");
  EXPECT_EQ(notifier.watchdog_interval(), std::nullopt);

  setenv("WATCHDOG_USEC", "4000000", 1);
  setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);
  EXPECT_EQ(notifier.watchdog_interval(), std::chrono::microseconds(4000000));
  EXPECT_EQ(notifier.watchdog_ping_interval(), std::chrono::microseconds(2000000));

  // Meant for another process (e.g. the parent of a forked child): off for this one.
  setenv("WATCHDOG_PID", std::to_string(getpid() + 1).c_str(), 1);
  EXPECT_EQ(notifier.watchdog_interval(), std::nullopt);

  setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);
  setenv("WATCHDOG_USEC", "soon", 1);
  EXPECT_EQ(notifier.watchdog_interval(), std::nullopt);  // unusable: a warning, no throw
  unsetenv("WATCHDOG_USEC");
  unsetenv("WATCHDOG_PID");
}

TEST(ServiceNotifier, StderrIsJournalOnlyWhenJournalStreamNamesIt) {
  unsetenv("JOURNAL_STREAM");
  EXPECT_FALSE(stderr_is_journal());
  setenv("JOURNAL_STREAM", "1:2", 1);  // some other stream
  EXPECT_FALSE(stderr_is_journal());
  struct stat st {};
  ASSERT_EQ(fstat(2, &st), 0);
  const std::string mine = std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
  setenv("JOURNAL_STREAM", mine.c_str(), 1);
  EXPECT_TRUE(stderr_is_journal());
  unsetenv("JOURNAL_STREAM");
}

}  // namespace
}  // namespace startrack::systemd
