// startrackd on a GigE Vision camera over the real protocol on loopback: `startrack fakecam`
// (Aravis' fake-camera API, live sky frames) -> startrackd's aravis plugin -> DDS -> this
// test. Attitude within 3 sigma of the fakecam's truth at the configured rate; 1% packet
// loss with every frame solved or counted; the camera killed and restarted, and absent at
// start: the daemon reports, keeps running, reconnects by itself.
#include <signal.h>

#include <numeric>

#include "tests/integration/daemon/daemon_test_support.hpp"

namespace startrack::testing {
namespace {

using namespace std::chrono_literals;

constexpr double kFrameRateHz = 3.0;

std::vector<std::string> fakecam_argv(const std::filesystem::path& dir, double drop_fraction) {
  return {STARTRACK_BIN,     "fakecam",
          "--sensor",        std::string(STARTRACK_SOURCE_DIR) + "/config/sensors/wide-10deg.yaml",
          "--catalog",       std::string(STARTRACK_STATE_DIR) + "/catalog.stcat",
          "--ra-deg",        "80",
          "--dec-deg",       "20",
          "--roll-deg",      "30",
          "--frame-rate",    std::to_string(kFrameRateHz),
          "--drop-fraction", std::to_string(drop_fraction),
          "--truth",         (dir / "fakecam-truth.jsonl").string()};
}

bool wait_for_ready(ChildProcess& fakecam, std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end && fakecam.running()) {
    if (fakecam.stdout_text().find("fakecam: ready") != std::string::npos) return true;
    std::this_thread::sleep_for(50ms);
  }
  return false;
}

std::filesystem::path gige_config(const std::filesystem::path& dir, const std::string& sensor_id) {
  DaemonConfig c;
  c.sensor_id = sensor_id;
  auto path = write_config(dir, c);
  // Replace the sim source with the camera.
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  std::string text = s.str();
  text = text.substr(0, text.find("source:\n"));
  text +=
      "source:\n  type: aravis\n  aravis:\n"
      "    address: 127.0.0.1\n    pixel_format: Mono16\n    exposure_s: 0.1\n"
      "    frame_rate_hz: " +
      std::to_string(kFrameRateHz) +
      "\n    packet_size: 8192\n    loss_timeout_s: 1.5\n"
      "    reconnect_backoff_s: {initial: 0.3, max: 1.0}\n    time: {mode: host}\n";
  std::ofstream(path) << text;
  return path;
}

Eigen::Matrix3d static_truth(const std::filesystem::path& file) {
  const auto truth = read_truth(file);
  if (truth.empty()) throw std::runtime_error("no fakecam truth");
  return truth.begin()->second;  // a fixed ICRS pointing: every frame has the same attitude
}

TEST(DaemonGigECamera, AttitudeOverGigEVisionOnTruthAtTheConfiguredRate) {
  const auto dir = scratch_dir("gige");
  ChildProcess fakecam(fakecam_argv(dir, 0.0), {}, dir / "fakecam");
  ASSERT_TRUE(wait_for_ready(fakecam, 30s)) << fakecam.stderr_text();
  Subscriber subscriber("it-gige");
  ChildProcess daemon(daemon_argv(gige_config(dir, "it-gige")), loopback_env(), dir / "startrackd");
  ASSERT_TRUE(subscriber.wait_until([](const auto& r) { return r.attitudes.size() >= 24; }, 90s))
      << daemon.stderr_text();
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(5s).value_or(-1), 0) << daemon.stderr_text();
  const auto received = subscriber.snapshot();
  const Eigen::Matrix3d truth = static_truth(dir / "fakecam-truth.jsonl");
  SigmaTally tally;
  for (const auto& a : received.attitudes) {
    ASSERT_EQ(a.status, startrack_ATTITUDE_VALID) << dds::to_string(a.reason);
    EXPECT_EQ(a.time_source, startrack_TIME_HOST_CORRECTED);
    tally.add(worst_three_sigma_ratio(a, truth));
  }
  EXPECT_TRUE(tally.ok()) << tally.summary();
  // Sustained rate: the health reports after the first two seconds.
  std::vector<double> rates;
  for (std::size_t i = 4; i < received.health.size(); ++i) {
    rates.push_back(received.health[i].frame_rate_hz);
  }
  ASSERT_GE(rates.size(), 4u);
  const double mean =
      std::accumulate(rates.begin(), rates.end(), 0.0) / static_cast<double>(rates.size());
  EXPECT_NEAR(mean, kFrameRateHz, 0.1 * kFrameRateHz) << "frames per second received";
  // Streaming throughout (the last report, after SIGTERM, says the source has finished).
  for (std::size_t i = 2; i + 1 < received.health.size(); ++i) {
    EXPECT_EQ(received.health[i].camera_state, startrack_CAMERA_STREAMING) << "report " << i;
  }
}

TEST(DaemonGigECamera, OnePercentPacketLossEveryFrameSolvedOrCounted) {
  const auto dir = scratch_dir("gigeloss");
  ChildProcess fakecam(fakecam_argv(dir, 0.01), {}, dir / "fakecam");
  ASSERT_TRUE(wait_for_ready(fakecam, 30s)) << fakecam.stderr_text();
  Subscriber subscriber("it-gigeloss");
  ChildProcess daemon(daemon_argv(gige_config(dir, "it-gigeloss")), loopback_env(),
                      dir / "startrackd");
  std::this_thread::sleep_for(10s);
  fakecam.signal(SIGTERM);  // production stops; the daemon then sees the camera go
  ASSERT_TRUE(fakecam.wait(10s).has_value());
  std::this_thread::sleep_for(2500ms);
  const auto produced = read_truth(dir / "fakecam-truth.jsonl").size();
  ASSERT_TRUE(subscriber.wait_until(
      [](const auto& r) { return !r.health.empty() && r.health.back().camera_losses >= 1; }, 10s));
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(8s).value_or(-1), 0) << daemon.stderr_text();
  const auto received = subscriber.snapshot();
  const dds::SensorHealth& h = received.health.back();
  // dropped_other holds the source's other drops and the pipeline's stale frames (none here:
  // 3 Hz against ~0.1 s of solving, max_frame_age_s 2).
  const std::uint64_t counted =
      h.frames_received + h.dropped_incomplete + h.dropped_timeout + h.dropped_other;
  std::printf(
      "fakecam produced %zu frames; daemon: %llu received (%llu published, %llu valid), "
      "%llu incomplete, %llu timeout, %llu other, %llu queue-full\n",
      produced, static_cast<unsigned long long>(h.frames_received),
      static_cast<unsigned long long>(h.frames_processed),
      static_cast<unsigned long long>(h.frames_valid),
      static_cast<unsigned long long>(h.dropped_incomplete),
      static_cast<unsigned long long>(h.dropped_timeout),
      static_cast<unsigned long long>(h.dropped_other),
      static_cast<unsigned long long>(h.dropped_queue_full));
  ASSERT_GT(produced, 10u);
  // Every frame the camera sent is either received or counted by cause. The one in flight
  // when the camera stopped may be neither, or be counted (its stream cut off: a timeout or
  // a frame-id gap) without a truth line, which fakecam writes only once a frame is rendered
  // (seen once in a fresh-clone CI run: 30 produced, 31 counted). So within one, either way.
  EXPECT_GE(counted + 1, produced);
  EXPECT_LE(counted, produced + 1);
  EXPECT_GT(h.dropped_incomplete + h.dropped_timeout, 0u) << "1% packet loss lost no frame?";
  // Every frame received is published or dropped by the pipeline with its cause.
  EXPECT_EQ(h.frames_received, h.frames_processed + h.dropped_queue_full);
  for (const auto& a : received.attitudes) {
    EXPECT_EQ(a.status, startrack_ATTITUDE_VALID) << "a delivered frame must be whole";
  }
}

TEST(DaemonGigECamera, CameraLostAndBackAndAbsentAtStart) {
  const auto dir = scratch_dir("gigelost");
  Subscriber subscriber("it-gigelost");
  // Absent at start: the daemon starts, reports, keeps trying.
  ChildProcess daemon(daemon_argv(gige_config(dir, "it-gigelost")), loopback_env(),
                      dir / "startrackd");
  ASSERT_TRUE(subscriber.wait_until(
      [](const auto& r) {
        return !r.health.empty() && r.health.back().camera_state != startrack_CAMERA_STREAMING;
      },
      30s))
      << daemon.stderr_text();
  EXPECT_TRUE(daemon.running());
  auto fakecam = std::make_unique<ChildProcess>(
      fakecam_argv(dir, 0.0), std::map<std::string, std::string>{}, dir / "fakecam1");
  ASSERT_TRUE(wait_for_ready(*fakecam, 30s));
  ASSERT_TRUE(subscriber.wait_until(
      [](const auto& r) {
        return !r.attitudes.empty() && r.attitudes.back().status == startrack_ATTITUDE_VALID;
      },
      20s))
      << "no valid attitude after the camera appeared\n"
      << daemon.stderr_text();

  // Killed mid-stream (a pulled cable): loss reported within loss_timeout_s (+ one health
  // period), the daemon keeps running.
  fakecam->signal(SIGKILL);
  fakecam->wait(5s);
  const auto t_kill = std::chrono::steady_clock::now();
  ASSERT_TRUE(subscriber.wait_until(
      [](const auto& r) {
        return !r.health.empty() && r.health.back().camera_state != startrack_CAMERA_STREAMING &&
               r.health.back().camera_losses >= 1;
      },
      10s))
      << daemon.stderr_text();
  const double detect_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_kill).count();
  EXPECT_LT(detect_s, 1.5 + 0.5 + 0.5) << "loss_timeout_s 1.5, health period 0.5 s";
  std::this_thread::sleep_for(2s);
  EXPECT_TRUE(daemon.running());

  // Back: valid attitude again within 5 s of its return.
  const std::size_t before = subscriber.attitude_count();
  fakecam = std::make_unique<ChildProcess>(fakecam_argv(dir, 0.0),
                                           std::map<std::string, std::string>{}, dir / "fakecam2");
  ASSERT_TRUE(wait_for_ready(*fakecam, 30s));
  const auto t_back = std::chrono::steady_clock::now();
  ASSERT_TRUE(subscriber.wait_until(
      [&](const auto& r) {
        return r.attitudes.size() > before && r.attitudes.back().status == startrack_ATTITUDE_VALID;
      },
      10s))
      << daemon.stderr_text();
  const double back_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_back).count();
  EXPECT_LT(back_s, 5.0);
  ASSERT_TRUE(subscriber.wait_until(
      [](const auto& r) { return !r.health.empty() && r.health.back().reconnections >= 1; }, 5s));
  std::printf(
      "camera loss reported after %.2f s; valid attitude %.2f s after the camera's return\n",
      detect_s, back_s);
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(8s).value_or(-1), 0) << daemon.stderr_text();
}

}  // namespace
}  // namespace startrack::testing
