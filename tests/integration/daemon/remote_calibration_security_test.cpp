// The remote calibration against a hostile or careless requester (issue 13, items 1, 2, 6,
// 10), end to end: startrackd on the sim source, `startrack calibrate --remote` and raw
// CalibrationRequests on loopback DDS.
//   - a leading request with its own site (0.5 deg off) is refused by default, twice, and
//     the installation in use stays the commissioned one;
//   - 30 rejected requests of one requester do not lock out another; the other's request is
//     cancelled with `calibrate --remote --cancel ID`;
//   - a requester with a newline writes no line of its own into the daemon's log;
//   - a daemon killed mid-calibration is seen by `calibrate --remote` within seconds (exit 7).
#include <signal.h>

#include <regex>
#include <sstream>

#include "adapters/dds/bounded_string.hpp"
#include "tests/integration/daemon/daemon_test_support.hpp"

namespace startrack::testing {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr int kExitRejected = 4;
constexpr int kExitFailed = 5;
constexpr int kExitDaemonLost = 7;

std::vector<std::string> remote_argv(const std::string& sensor_id, std::vector<std::string> extra) {
  std::vector<std::string> argv{STARTRACK_BIN, "calibrate", "--remote", "--sensor-id", sensor_id,
                                "--mode",      "leading",   "--model",  "physical"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

// The request id `startrack calibrate --remote` printed ("request ID sent to ..."), waiting
// for it up to `timeout`.
std::string sent_request_id(const ChildProcess& remote, std::chrono::milliseconds timeout) {
  const std::regex sent("request (\\S+) sent to");
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    std::smatch m;
    const std::string out = remote.stdout_text();
    if (std::regex_search(out, m, sent)) return m[1];
    std::this_thread::sleep_for(20ms);
  }
  return "";
}

bool has_state(const Subscriber::Received& r, const std::string& id,
               startrack_CalibrationState state) {
  for (const auto& s : r.statuses) {
    if (dds::to_string(s.request_id) == id && s.state == state) return true;
  }
  return false;
}

TEST(DaemonCalibrationSecurity, OverridesFloodCancelAndLogInjection) {
  const auto dir = scratch_dir("calsec");
  DaemonConfig config;
  config.sensor_id = "it-calsec";
  config.profile = "leading";
  config.frame_rate_hz = 2.0;
  const auto config_file = write_config(dir, config);
  Subscriber subscriber(config.sensor_id);
  dds::Topic<dds::CalibrationRequest> topic(subscriber.participant());
  dds::Writer<dds::CalibrationRequest> writer(subscriber.participant(), topic);
  ChildProcess daemon(daemon_argv(config_file), loopback_env(), dir / "startrackd");
  ASSERT_TRUE(subscriber.wait_until([](const auto& r) { return r.attitudes.size() >= 4; }, 60s))
      << daemon.stderr_text();
  ASSERT_TRUE(writer.wait_for_readers(1, 5000ms));

  // Item 1: the ratchet. Two leading requests with the site moved 0.5 deg north (what moved
  // pitch by -0.5 deg, then -1 deg, before): both refused, the model in use stays.
  for (int k = 0; k < 2; ++k) {
    ChildProcess remote(
        remote_argv(config.sensor_id,
                    {"--frames", "24", "--site-lon", "121.394444", "--site-lat", "39.022222",
                     "--site-height", "50", "--requester", "ratchet-test", "--timeout", "60"}),
        loopback_env(), dir / ("ratchet-" + std::to_string(k)));
    const auto code = remote.wait(90s);
    ASSERT_TRUE(code.has_value());
    EXPECT_EQ(*code, kExitRejected) << remote.stdout_text() << remote.stderr_text();
    EXPECT_NE(remote.stdout_text().find("override refused"), std::string::npos)
        << remote.stdout_text();
  }
  {
    // The requester exits on the status it read; this subscriber is another participant and
    // may take the same sample a little later: wait for both before counting (a daemon that
    // published one still fails the count below).
    const auto ratchet_statuses = [](const auto& r) {
      int n = 0;
      for (const auto& s : r.statuses) n += dds::to_string(s.requester) == "ratchet-test";
      return n;
    };
    subscriber.wait_until([&](const auto& r) { return ratchet_statuses(r) >= 2; }, 10s);
    const auto r = subscriber.snapshot();
    int refused = 0;
    for (const auto& s : r.statuses) {
      if (dds::to_string(s.requester) != "ratchet-test") continue;
      EXPECT_EQ(s.state, startrack_CALIBRATION_REJECTED);
      EXPECT_EQ(dds::to_string(s.overrides), "site");
      EXPECT_EQ(dds::to_string(s.calibration_id_in_use), "configured-physical");
      ++refused;
    }
    EXPECT_EQ(refused, 2);
    // Attitude still computed with the configured (commissioned) model.
    ASSERT_FALSE(r.attitudes.empty());
    EXPECT_EQ(dds::to_string(r.attitudes.back().calibration_id), "configured-physical");
    EXPECT_FALSE(std::filesystem::exists(dir / "calibrations" / "current.json"));
  }

  // Item 6: a requester with a newline and a fake log line.
  {
    dds::CalibrationRequest r{};
    dds::copy_bounded(r.sensor_id, config.sensor_id);
    dds::copy_bounded(r.request_id, "inject-1");
    dds::copy_bounded(r.requester, "ops\n[error] FAKE: attitude invalid, call bridge");
    r.mode = startrack_CALIBRATION_LEADING;
    dds::copy_bounded(r.model, "physical");
    r.frames = 24;
    writer.write(r);
    ASSERT_TRUE(subscriber.wait_until(
        [](const auto& rec) { return has_state(rec, "inject-1", startrack_CALIBRATION_REJECTED); },
        10s));
    const auto rec = subscriber.snapshot();
    for (const auto& s : rec.statuses) {
      if (dds::to_string(s.request_id) != "inject-1") continue;
      EXPECT_NE(dds::to_string(s.reason).find("requester"), std::string::npos)
          << dds::to_string(s.reason);
    }
  }

  // Item 2: 30 rejected requests (frames below min_frames) from one requester, then the
  // operator's request is accepted; the operator cancels it.
  for (int i = 0; i < 30; ++i) {
    dds::CalibrationRequest r{};
    dds::copy_bounded(r.sensor_id, config.sensor_id);
    dds::copy_bounded(r.request_id, "hostile-" + std::to_string(i));
    dds::copy_bounded(r.requester, "hostile");
    r.mode = startrack_CALIBRATION_LEADING;
    dds::copy_bounded(r.model, "physical");
    r.frames = 1;
    writer.write(r);
  }
  ASSERT_TRUE(subscriber.wait_until(
      [](const auto& rec) { return has_state(rec, "hostile-29", startrack_CALIBRATION_REJECTED); },
      10s));
  ChildProcess remote(remote_argv(config.sensor_id, {"--frames", "400", "--requester",
                                                     "operator@bridge", "--timeout", "120"}),
                      loopback_env(), dir / "operator");
  const std::string id = sent_request_id(remote, 20s);
  ASSERT_FALSE(id.empty()) << remote.stderr_text();
  ASSERT_TRUE(subscriber.wait_until(
      [&](const auto& rec) { return has_state(rec, id, startrack_CALIBRATION_COLLECTING); }, 10s))
      << daemon.stderr_text();
  ChildProcess cancel({STARTRACK_BIN, "calibrate", "--remote", "--sensor-id", config.sensor_id,
                       "--cancel", id, "--requester", "operator@bridge", "--timeout", "30"},
                      loopback_env(), dir / "cancel");
  const auto cancel_code = cancel.wait(40s);
  ASSERT_TRUE(cancel_code.has_value());
  EXPECT_EQ(*cancel_code, 0) << cancel.stdout_text() << cancel.stderr_text();
  const auto remote_code = remote.wait(20s);
  ASSERT_TRUE(remote_code.has_value());
  EXPECT_EQ(*remote_code, kExitFailed) << remote.stdout_text() << remote.stderr_text();
  EXPECT_NE(remote.stdout_text().find("cancelled by 'operator@bridge'"), std::string::npos)
      << remote.stdout_text();
  // A cancel of a request that is not running: exit 4.
  ChildProcess cancel_again(
      {STARTRACK_BIN, "calibrate", "--remote", "--sensor-id", config.sensor_id, "--cancel",
       "no-such-request", "--requester", "operator@bridge", "--timeout", "30"},
      loopback_env(), dir / "cancel-again");
  EXPECT_EQ(cancel_again.wait(40s).value_or(-1), kExitRejected) << cancel_again.stdout_text();

  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(5s).value_or(-1), 0) << daemon.stderr_text();
  // The injected text is in the log only escaped, on the daemon's own line.
  const std::string log = daemon.stderr_text();
  std::istringstream lines(log);
  std::string line;
  while (std::getline(lines, line)) {
    EXPECT_NE(line.rfind("[error] FAKE", 0), 0u) << "an injected log line: " << line;
  }
  EXPECT_NE(log.find("ops\\n[error] FAKE"), std::string::npos);
}

TEST(DaemonCalibrationSecurity, RequesterSeesADaemonKilledMidCalibrationWithinSeconds) {
  const auto dir = scratch_dir("calsec-kill");
  DaemonConfig config;
  config.sensor_id = "it-calsec-kill";
  config.profile = "leading";
  config.frame_rate_hz = 2.0;
  const auto config_file = write_config(dir, config);
  Subscriber subscriber(config.sensor_id);
  ChildProcess daemon(daemon_argv(config_file), loopback_env(), dir / "startrackd");
  ASSERT_TRUE(subscriber.wait_until([](const auto& r) { return r.attitudes.size() >= 4; }, 60s))
      << daemon.stderr_text();
  ChildProcess remote(remote_argv(config.sensor_id, {"--frames", "400", "--requester", "kill-test",
                                                     "--timeout", "120"}),
                      loopback_env(), dir / "remote");
  const std::string id = sent_request_id(remote, 20s);
  ASSERT_FALSE(id.empty()) << remote.stderr_text();
  ASSERT_TRUE(subscriber.wait_until(
      [&](const auto& r) { return has_state(r, id, startrack_CALIBRATION_COLLECTING); }, 10s));
  std::this_thread::sleep_for(500ms);  // the requester has its COLLECTING state too
  const auto killed = Clock::now();
  daemon.signal(SIGKILL);
  const auto code = remote.wait(30s);
  const double seen_after_s = std::chrono::duration<double>(Clock::now() - killed).count();
  std::printf("calibrate --remote exited %d, %.2f s after the daemon was killed\n",
              code.value_or(-1), seen_after_s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, kExitDaemonLost) << remote.stderr_text();
  // The liveliness lease (2 s) plus the requester's 100 ms poll and the scheduler.
  EXPECT_LT(seen_after_s, 5.0);
  EXPECT_NE(remote.stderr_text().find("is gone"), std::string::npos) << remote.stderr_text();
}

}  // namespace
}  // namespace startrack::testing
