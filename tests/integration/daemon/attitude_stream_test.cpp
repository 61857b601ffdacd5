// startrackd on its sim source -> Cyclone DDS on loopback -> this test's subscriber: every
// attitude within 3 sigma of the simulator's truth, no unexplained sequence gaps, SensorHealth
// counts equal to what arrived, SIGTERM exits 0 within 2 s.
#include <signal.h>

#include "tests/integration/daemon/daemon_test_support.hpp"

namespace startrack::testing {
namespace {

using namespace std::chrono_literals;

TEST(DaemonAttitudeStream, EveryAttitudeOnTruthAndEveryFrameAccountedFor) {
  const auto dir = scratch_dir("stream");
  DaemonConfig config;
  config.frame_rate_hz = 4.0;
  const auto config_file = write_config(dir, config);
  Subscriber subscriber(config.sensor_id);
  ChildProcess daemon(daemon_argv(config_file), loopback_env(), dir / "startrackd");
  ASSERT_TRUE(subscriber.wait_until([](const auto& r) { return r.attitudes.size() >= 30; }, 60s))
      << "attitudes received: " << subscriber.attitude_count() << "\n"
      << daemon.stderr_text();
  const auto t_term = std::chrono::steady_clock::now();
  daemon.signal(SIGTERM);
  const auto code = daemon.wait(5s);
  const double stop_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_term).count();
  ASSERT_TRUE(code.has_value()) << "startrackd did not exit within 5 s of SIGTERM";
  EXPECT_EQ(*code, 0) << daemon.stderr_text();
  EXPECT_LT(stop_s, 2.0) << "SIGTERM to exit";
  std::this_thread::sleep_for(300ms);  // the final SensorHealth

  const auto received = subscriber.snapshot();
  const auto truth = read_truth(dir / "truth.jsonl");
  ASSERT_FALSE(truth.empty());
  int valid = 0;
  double worst = 0.0;
  for (const dds::Attitude& a : received.attitudes) {
    EXPECT_EQ(dds::to_string(a.sensor_id), config.sensor_id);
    if (a.status != startrack_ATTITUDE_VALID) {
      ADD_FAILURE() << "frame " << a.sequence << " not valid: " << dds::to_string(a.reason);
      continue;
    }
    ++valid;
    const auto t = truth.find(a.frame_time.utc_posix_ns);
    ASSERT_NE(t, truth.end()) << "no truth for frame " << a.sequence;
    const double ratio = worst_three_sigma_ratio(a, t->second);
    worst = std::max(worst, ratio);
    EXPECT_LE(ratio, 1.0) << "frame " << a.sequence << ": error "
                          << cross_boresight_error_arcsec(a, t->second)
                          << "\" cross-boresight, sigma "
                          << rad_to_arcsec(a.sigma_cross_boresight_rad) << "\"";
    EXPECT_TRUE(a.local_level_valid);
    EXPECT_GT(a.stars_matched, 8u);
    EXPECT_EQ(dds::to_string(a.sensor_model), "physical");
  }
  EXPECT_GE(valid, 30);
  std::printf("worst |error| / (3 sigma + 0.3\") over %d frames: %.2f\n", valid, worst);

  // Sequence numbers: strictly increasing; every gap explained by a counted drop.
  ASSERT_FALSE(received.health.empty());
  const dds::SensorHealth& last = received.health.back();
  std::uint64_t gaps = 0;
  for (std::size_t i = 1; i < received.attitudes.size(); ++i) {
    ASSERT_GT(received.attitudes[i].sequence, received.attitudes[i - 1].sequence);
    gaps += received.attitudes[i].sequence - received.attitudes[i - 1].sequence - 1;
  }
  const std::uint64_t first = received.attitudes.front().sequence;
  EXPECT_EQ(gaps + first, last.dropped_queue_full + last.dropped_other)
      << "sequence gaps not explained by SensorHealth's drop counters";
  EXPECT_EQ(last.frames_processed, received.attitudes.size() + first)
      << "SensorHealth frames_processed vs attitudes received";
  EXPECT_EQ(last.frames_received,
            last.frames_processed + last.dropped_queue_full + last.dropped_other);
  EXPECT_EQ(last.frames_valid, static_cast<std::uint64_t>(valid));
  EXPECT_EQ(last.camera_state, startrack_CAMERA_STREAMING);
}

}  // namespace
}  // namespace startrack::testing
