// startrackd as a systemd service, without systemd: the NOTIFY_SOCKET protocol read from our
// own socket (READY, STATUS, WATCHDOG, STOPPING), SIGTERM exits 0 within 2 s, a bad
// configuration exits 2 naming the key and value, --check-config.
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <cstring>

#include "tests/integration/daemon/daemon_test_support.hpp"

namespace startrack::testing {
namespace {

using namespace std::chrono_literals;

class NotifySocket {
 public:
  explicit NotifySocket(const std::filesystem::path& path) : path_(path) {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
    if (bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
      throw std::runtime_error("bind " + path.string());
    }
    timeval tv{0, 100000};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  }
  ~NotifySocket() {
    close(fd_);
    std::filesystem::remove(path_);
  }
  // Messages until `line` is among them or timeout; all messages seen are kept.
  bool wait_for(const std::string& line, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (seen(line)) return true;
      char buffer[4096];
      const ssize_t n = recv(fd_, buffer, sizeof buffer, 0);
      if (n > 0) {
        std::string text(buffer, static_cast<std::size_t>(n));
        std::size_t start = 0;
        while (start < text.size()) {
          const std::size_t nl = text.find('\n', start);
          lines_.push_back(
              text.substr(start, nl == std::string::npos ? std::string::npos : nl - start));
          if (nl == std::string::npos) break;
          start = nl + 1;
        }
      }
    }
    return seen(line);
  }
  bool seen(const std::string& prefix) const {
    for (const auto& l : lines_) {
      if (l.rfind(prefix, 0) == 0) return true;
    }
    return false;
  }
  std::string all() const {
    std::string s;
    for (const auto& l : lines_) s += l + "\n";
    return s;
  }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  std::vector<std::string> lines_;
};

TEST(DaemonLifecycle, NotifyProtocolAndCleanStop) {
  const auto dir = scratch_dir("lifecycle");
  DaemonConfig config;
  config.sensor_id = "it-lifecycle";
  const auto config_file = write_config(dir, config);
  NotifySocket notify(dir / "notify.sock");
  auto env = loopback_env();
  env["NOTIFY_SOCKET"] = (dir / "notify.sock").string();
  env["WATCHDOG_USEC"] = "1000000";  // ping every 0.5 s
  ChildProcess daemon(daemon_argv(config_file), env, dir / "startrackd");
  ASSERT_TRUE(notify.wait_for("READY=1", 30s)) << notify.all() << daemon.stderr_text();
  EXPECT_TRUE(notify.wait_for("WATCHDOG=1", 3s)) << notify.all();
  EXPECT_TRUE(notify.wait_for("STATUS=camera streaming", 5s)) << notify.all();
  const auto t_term = std::chrono::steady_clock::now();
  daemon.signal(SIGTERM);
  const auto code = daemon.wait(5s);
  const double stop_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_term).count();
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << daemon.stderr_text();
  EXPECT_LT(stop_s, 2.0);
  EXPECT_TRUE(notify.wait_for("STOPPING=1", 1s)) << notify.all();
}

TEST(DaemonLifecycle, BadConfigurationExitsTwoNamingKeyAndValue) {
  const auto dir = scratch_dir("badconfig");
  DaemonConfig config;
  config.extra = "";
  auto config_file = write_config(dir, config);
  {
    std::ofstream out(config_file, std::ios::app);
    out << "calibration: {max_frames: -5}\n";
  }
  ChildProcess daemon(daemon_argv(config_file), loopback_env(), dir / "startrackd");
  const auto code = daemon.wait(20s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 2);
  const std::string err = daemon.stderr_text();
  EXPECT_NE(err.find("calibration.max_frames"), std::string::npos) << err;
  EXPECT_NE(err.find("-5"), std::string::npos) << err;
}

TEST(DaemonLifecycle, MissingDatabaseIsNamed) {
  const auto dir = scratch_dir("nodb");
  DaemonConfig config;
  auto config_file = write_config(dir, config);
  std::string text;
  {
    std::ifstream in(config_file);
    std::stringstream s;
    s << in.rdbuf();
    text = s.str();
  }
  const std::string db = std::string(STARTRACK_STATE_DIR) + "/wide-10deg.stpdb";
  text.replace(text.find(db), db.size(), (dir / "absent.stpdb").string());
  std::ofstream(config_file) << text;
  ChildProcess daemon(daemon_argv(config_file), loopback_env(), dir / "startrackd");
  const auto code = daemon.wait(20s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 2);
  EXPECT_NE(daemon.stderr_text().find("absent.stpdb"), std::string::npos) << daemon.stderr_text();
}

TEST(DaemonLifecycle, CheckConfigValidatesWithoutStarting) {
  const auto dir = scratch_dir("check");
  const auto config_file = write_config(dir, DaemonConfig{});
  auto argv = daemon_argv(config_file);
  argv.push_back("--check-config");
  ChildProcess check(argv, loopback_env(), dir / "check");
  const auto code = check.wait(20s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << check.stderr_text();
  EXPECT_NE(check.stdout_text().find("valid"), std::string::npos) << check.stdout_text();
}

}  // namespace
}  // namespace startrack::testing
