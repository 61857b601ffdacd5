// startrackd as a systemd service, without systemd: the NOTIFY_SOCKET protocol read from our
// own socket (READY, STATUS, WATCHDOG, STOPPING), SIGTERM exits 0 within 2 s, a bad
// configuration exits 2 naming the key and value, --check-config. Failing to a known-good
// state: a stuck acquisition thread stops the watchdog pings and SIGTERM still ends the
// process in time; a corrupt current calibration falls back to the last good one; one
// daemon per state directory and per sensor id; temporary files of interrupted writes go.
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>

#include <cstring>

#include "core/calib/calibration_file.hpp"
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
      receive();
    }
    return seen(line);
  }
  // Collects messages for `duration`; returns how many of them start with `prefix`.
  int count_during(const std::string& prefix, std::chrono::milliseconds duration) {
    const std::size_t first = lines_.size();
    const auto end = std::chrono::steady_clock::now() + duration;
    while (std::chrono::steady_clock::now() < end) receive();
    int n = 0;
    for (std::size_t i = first; i < lines_.size(); ++i) n += lines_[i].rfind(prefix, 0) == 0;
    return n;
  }
  bool seen(const std::string& prefix) const {
    for (const auto& l : lines_) {
      if (l.rfind(prefix, 0) == 0) return true;
    }
    return false;
  }
  // One datagram (or the 0.1 s receive timeout), split into its lines.
  void receive() {
    char buffer[4096];
    const ssize_t n = recv(fd_, buffer, sizeof buffer, 0);
    if (n <= 0) return;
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
  // No dds.security: every STATUS= line says the daemon is unsecured (issue 14).
  EXPECT_NE(notify.all().find("; DDS UNSECURED"), std::string::npos) << notify.all();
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

// Issue 13 item 3: the sim source's truth file is a FIFO nobody reads, so the acquisition
// thread blocks in open(2) inside the source. The watchdog must stop within the configured
// stall bound (2 s here), STATUS must say so, and SIGTERM must still end the process within
// 3 s with the stop-timeout exit code (5) naming the abandoned thread.
TEST(DaemonLifecycle, StuckAcquisitionStopsTheWatchdogAndStopIsBounded) {
  const auto dir = scratch_dir("stuck");
  ASSERT_EQ(mkfifo((dir / "truth.jsonl").c_str(), 0600), 0);
  DaemonConfig config;
  config.sensor_id = "it-stuck";
  config.extra = "pipeline: {workers: 2, queue_capacity: 4, stall_timeout_s: 2.0}\n";
  auto config_file = write_config(dir, config);
  {
    // The harness writes its own pipeline line: keep only ours.
    std::ifstream in(config_file);
    std::stringstream text;
    text << in.rdbuf();
    std::string t = text.str();
    const std::string harness = "pipeline: {workers: 2, queue_capacity: 4}\n";
    t.erase(t.find(harness), harness.size());
    std::ofstream(config_file) << t;
  }
  NotifySocket notify(dir / "notify.sock");
  auto env = loopback_env();
  env["NOTIFY_SOCKET"] = (dir / "notify.sock").string();
  env["WATCHDOG_USEC"] = "1000000";  // ping every 0.5 s while healthy
  ChildProcess daemon(daemon_argv(config_file), env, dir / "startrackd");
  ASSERT_TRUE(notify.wait_for("READY=1", 30s)) << notify.all() << daemon.stderr_text();
  // The bound (2 s) and one ping period (0.5 s) of slack pass, then 3 s without one ping.
  (void)notify.count_during("WATCHDOG=1", 2500ms);
  EXPECT_EQ(notify.count_during("WATCHDOG=1", 3s), 0) << notify.all();
  EXPECT_TRUE(notify.seen("STATUS=STALLED: acquisition thread")) << notify.all();
  const auto t_term = std::chrono::steady_clock::now();
  daemon.signal(SIGTERM);
  const auto code = daemon.wait(3s);
  const double stop_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_term).count();
  ASSERT_TRUE(code.has_value()) << "SIGTERM not obeyed within 3 s\n" << daemon.stderr_text();
  std::printf("stuck acquisition: SIGTERM to exit %.2f s, exit code %d\n", stop_s, *code);
  EXPECT_LT(stop_s, 3.0);
  EXPECT_EQ(*code, 5) << daemon.stderr_text();
  const std::string err = daemon.stderr_text();
  EXPECT_NE(err.find("acquisition did not end within pipeline.stop_timeout_s"), std::string::npos)
      << err;
  EXPECT_NE(err.find("pipeline stalled: acquisition thread"), std::string::npos) << err;
}

// A stored calibration for the 10 deg sensor, `created_utc` as given.
std::string write_calibration(const std::filesystem::path& dir, const std::string& created_utc,
                              bool dry_run) {
  calib::CalibrationRecord r;
  r.created_utc = created_utc;
  r.software_version = "test";
  r.mode = "optical";
  r.model = calib::SensorModel::nominal(calib::SensorModelType::kPhysical,
                                        {1024, 1024, 512.0 / std::tan(deg_to_rad(5.0))});
  const int n = calib::num_params(r.model.type());
  r.param_free.assign(static_cast<std::size_t>(n), false);
  r.covariance = Eigen::MatrixXd::Zero(n, n);
  r.provenance = {{"source", "lifecycle test"}, {"dry_run", dry_run}};
  calib::finalize_record(r);
  calib::write_calibration_file(r, dir / (r.id + ".json"));
  return r.id;
}

// Issue 13 item 4: current.json points at a truncated file; four older valid calibrations
// and a newer dry run are in the folder. The daemon starts with the newest valid one that
// was not a dry run, says so in the log and in CalibrationStatus, and solves through it.
TEST(DaemonLifecycle, CorruptCurrentCalibrationFallsBackToTheLastGoodOne) {
  const auto dir = scratch_dir("corruptcal");
  const auto cal_dir = dir / "calibrations";
  std::filesystem::create_directories(cal_dir);
  std::string newest_good;
  for (int day = 1; day <= 4; ++day)
    newest_good =
        write_calibration(cal_dir, "2026-12-0" + std::to_string(day) + "T12:00:00Z", false);
  const std::string dry_run = write_calibration(cal_dir, "2026-12-05T12:00:00Z", true);
  {
    std::ofstream bad(cal_dir / "cal-0badc0de0badc0de.json");
    bad << "{\"format\": \"startrack-calibration\", \"version\": 1, \"id\": \"cal-0bad";
  }
  std::filesystem::create_symlink("cal-0badc0de0badc0de.json", cal_dir / "current.json");
  DaemonConfig config;
  config.sensor_id = "it-corruptcal";
  const auto config_file = write_config(dir, config);
  Subscriber sub(config.sensor_id);
  ChildProcess daemon(daemon_argv(config_file), loopback_env(), dir / "startrackd");
  const bool running = sub.wait_until(
      [&](const Subscriber::Received& r) { return r.attitudes.size() >= 2 && !r.statuses.empty(); },
      40s);
  const auto code = daemon.wait(0ms);
  ASSERT_FALSE(code.has_value()) << "exited " << *code << "\n" << daemon.stderr_text();
  ASSERT_TRUE(running) << daemon.stderr_text();
  const auto got = sub.snapshot();
  EXPECT_EQ(dds::to_string(got.attitudes.back().calibration_id), newest_good);
  const std::string reason = dds::to_string(got.statuses.back().reason);
  EXPECT_NE(reason.find("start-up fallback to " + newest_good), std::string::npos) << reason;
  EXPECT_EQ(dds::to_string(got.statuses.back().calibration_id_in_use), newest_good);
  const std::string err = daemon.stderr_text();
  EXPECT_NE(err.find("[error] calibration in"), std::string::npos) << err;
  EXPECT_NE(err.find("cal-0badc0de0badc0de.json"), std::string::npos) << err;
  EXPECT_EQ(err.find("using " + dry_run), std::string::npos) << err;
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(5s).value_or(-1), 0) << daemon.stderr_text();
}

// The history of current.json decides what "last good" is: a newer calibration that was
// never made current (e.g. fitted while the daemon stopped) is not preferred to it.
TEST(DaemonLifecycle, CorruptCurrentFallsBackAlongItsHistory) {
  const auto dir = scratch_dir("calhistory");
  const auto cal_dir = dir / "calibrations";
  std::filesystem::create_directories(cal_dir);
  const std::string was_current = write_calibration(cal_dir, "2026-12-01T12:00:00Z", false);
  const std::string never_current = write_calibration(cal_dir, "2026-12-02T12:00:00Z", false);
  std::ofstream(cal_dir / "cal-0badc0de0badc0de.json") << "{";
  std::ofstream(cal_dir / "current.history") << was_current << ".json\ncal-0badc0de0badc0de.json\n";
  std::filesystem::create_symlink("cal-0badc0de0badc0de.json", cal_dir / "current.json");
  DaemonConfig config;
  config.sensor_id = "it-calhistory";
  const auto config_file = write_config(dir, config);
  Subscriber sub(config.sensor_id);
  ChildProcess daemon(daemon_argv(config_file), loopback_env(), dir / "startrackd");
  ASSERT_TRUE(
      sub.wait_until([](const Subscriber::Received& r) { return !r.attitudes.empty(); }, 40s))
      << daemon.stderr_text();
  EXPECT_EQ(dds::to_string(sub.snapshot().attitudes.back().calibration_id), was_current)
      << "not " << never_current << "\n"
      << daemon.stderr_text();
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(5s).value_or(-1), 0) << daemon.stderr_text();
}

// Issue 13 item 5: a second daemon on the same state directory is refused (exit 4) naming
// the first one's pid; a third with the same sensor id on another state directory is
// refused for the sensor id seen on DDS.
TEST(DaemonLifecycle, OneDaemonPerStateDirectoryAndPerSensorId) {
  const auto dir = scratch_dir("single");
  DaemonConfig config;
  config.sensor_id = "it-single";
  const auto config_file = write_config(dir, config);
  NotifySocket notify(dir / "notify.sock");
  auto env = loopback_env();
  env["NOTIFY_SOCKET"] = (dir / "notify.sock").string();
  ChildProcess first(daemon_argv(config_file), env, dir / "first");
  ASSERT_TRUE(notify.wait_for("READY=1", 30s)) << notify.all() << first.stderr_text();

  ChildProcess second(daemon_argv(config_file), loopback_env(), dir / "second");
  const auto second_code = second.wait(20s);
  ASSERT_TRUE(second_code.has_value()) << "a second daemon on the same state directory runs";
  EXPECT_EQ(*second_code, 4);
  EXPECT_NE(
      second.stderr_text().find("in use by another startrackd (pid " + std::to_string(first.pid())),
      std::string::npos)
      << second.stderr_text();

  const auto other_dir = scratch_dir("single-other");
  const auto other_config = write_config(other_dir, config);
  ChildProcess third(daemon_argv(other_config), loopback_env(), other_dir / "third");
  const auto third_code = third.wait(30s);
  ASSERT_TRUE(third_code.has_value()) << "a second publisher of sensor it-single runs";
  EXPECT_EQ(*third_code, 4);
  EXPECT_NE(third.stderr_text().find("sensor id 'it-single' is in use"), std::string::npos)
      << third.stderr_text();

  first.signal(SIGTERM);
  EXPECT_EQ(first.wait(5s).value_or(-1), 0) << first.stderr_text();
}

// Issue 13 item 8: temporary files of interrupted writes whose process is gone are removed
// at start; one of a live process (this test) and files that only look alike stay.
TEST(DaemonLifecycle, StaleTemporaryFilesAreRemovedAtStart) {
  const auto dir = scratch_dir("leftovers");
  const auto cal_dir = dir / "calibrations";
  std::filesystem::create_directories(cal_dir);
  // A pid that is certainly not alive: a child that has been reaped.
  const pid_t gone = fork();
  if (gone == 0) _exit(0);
  ASSERT_GT(gone, 0);
  ASSERT_EQ(waitpid(gone, nullptr, 0), gone);
  const std::string dead = std::to_string(gone);
  const std::string live = std::to_string(getpid());
  const std::vector<std::string> stale = {"cal-0123456789abcdef.json.tmp." + dead,
                                          "current.json.tmp-" + dead};
  const std::vector<std::string> kept = {"cal-0123456789abcdef.json.tmp." + live,
                                         "current.json.tmp-" + live, "notes.tmp.txt",
                                         "cal-0123456789abcdef.json.tmp.x" + dead};
  for (const auto& name : stale) std::ofstream(cal_dir / name) << "{\"trunc";
  for (const auto& name : kept) std::ofstream(cal_dir / name) << "{\"trunc";
  DaemonConfig config;
  config.sensor_id = "it-leftovers";
  const auto config_file = write_config(dir, config);
  NotifySocket notify(dir / "notify.sock");
  auto env = loopback_env();
  env["NOTIFY_SOCKET"] = (dir / "notify.sock").string();
  ChildProcess daemon(daemon_argv(config_file), env, dir / "startrackd");
  ASSERT_TRUE(notify.wait_for("READY=1", 30s)) << notify.all() << daemon.stderr_text();
  for (const auto& name : stale) EXPECT_FALSE(std::filesystem::exists(cal_dir / name)) << name;
  for (const auto& name : kept) EXPECT_TRUE(std::filesystem::exists(cal_dir / name)) << name;
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(5s).value_or(-1), 0) << daemon.stderr_text();
}

}  // namespace
}  // namespace startrack::testing
