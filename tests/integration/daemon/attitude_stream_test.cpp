// startrackd on its sim source -> Cyclone DDS on loopback -> this test's subscriber: every
// attitude within 3 sigma of the simulator's truth, no unexplained sequence gaps, SensorHealth
// counts equal to what arrived, SIGTERM exits 0 within 2 s.
#include <signal.h>

#include <algorithm>
#include <atomic>

#include "adapters/dds/timestamp.hpp"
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
  SigmaTally tally;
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
    tally.add(ratio);
    EXPECT_LE(ratio, 4.0 / 3.0) << "frame " << a.sequence << ": error "
                                << cross_boresight_error_arcsec(a, t->second)
                                << "\" cross-boresight, sigma "
                                << rad_to_arcsec(a.sigma_cross_boresight_rad) << "\"";
    EXPECT_TRUE(a.local_level_valid);
    EXPECT_GT(a.stars_matched, 8u);
    EXPECT_EQ(dds::to_string(a.sensor_model), "physical");
  }
  EXPECT_GE(valid, 30);
  EXPECT_TRUE(tally.ok()) << tally.summary();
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

// A moving ship's position on DDS: the daemon has no static site; the ship's navigation
// publishes its position on startrack/ShipPosition; once it has arrived, every attitude's
// yaw/pitch/roll to local level agree with the simulator's truth within 3 sigma (before, the
// attitude says local_level_valid false).
TEST(DaemonAttitudeStream, ShipPositionFromDdsGivesTheLocalLevel) {
  const auto dir = scratch_dir("position");
  DaemonConfig config;
  config.sensor_id = "it-position";
  config.site = "";
  config.extra = "position: {from_dds: true, max_age_s: 3.0}\n";
  const auto config_file = write_config(dir, config);
  Subscriber subscriber(config.sensor_id);
  dds::Topic<dds::ShipPosition> topic(subscriber.participant());
  dds::Writer<dds::ShipPosition> writer(subscriber.participant(), topic);
  dds::ShipPosition p{};
  dds::copy_bounded(p.sensor_id, config.sensor_id);
  p.lon_rad = deg_to_rad(121.394444);
  p.lat_rad = deg_to_rad(38.522222);
  p.height_m = 50.0;
  p.time = dds::timestamp_now();
  writer.write(p);  // transient-local: the daemon gets it when it joins
  ChildProcess daemon(daemon_argv(config_file), loopback_env(), dir / "startrackd");
  std::atomic<bool> stop{false};
  std::thread navigation([&] {
    while (!stop) {
      std::this_thread::sleep_for(500ms);
      p.time = dds::timestamp_now();
      writer.write(p);
    }
  });
  const bool enough =
      subscriber.wait_until([](const auto& r) { return r.attitudes.size() >= 16; }, 60s);
  stop = true;
  navigation.join();
  ASSERT_TRUE(enough) << daemon.stderr_text();
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(5s).value_or(-1), 0) << daemon.stderr_text();

  std::map<std::int64_t, nlohmann::json> truth;
  {
    std::ifstream in(dir / "truth.jsonl");
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      const auto j = nlohmann::json::parse(line);
      truth[j.at("utc_posix_ns").get<std::int64_t>()] = j;
    }
  }
  int checked = 0, before_position = 0;
  SigmaTally position_tally;
  for (const dds::Attitude& a : subscriber.snapshot().attitudes) {
    ASSERT_EQ(a.status, startrack_ATTITUDE_VALID) << dds::to_string(a.reason);
    if (!a.local_level_valid) {
      EXPECT_EQ(checked, 0) << "frame " << a.sequence << ": the position was lost again";
      ++before_position;
      continue;
    }
    const auto t = truth.find(a.frame_time.utc_posix_ns);
    ASSERT_NE(t, truth.end());
    const double allowance_rad = arcsec_to_rad(0.3);  // diurnal aberration (see support)
    const double dyaw =
        std::remainder(a.yaw_rad - deg_to_rad(t->second.at("yaw_deg").get<double>()), 2.0 * kPi);
    const double dpitch = a.pitch_rad - deg_to_rad(t->second.at("pitch_deg").get<double>());
    const double droll = a.roll_rad - deg_to_rad(t->second.at("roll_base_deg").get<double>());
    position_tally.add(
        std::max({std::abs(dyaw) / (3.0 * a.sigma_yaw_rad + allowance_rad),
                  std::abs(dpitch) / (3.0 * a.sigma_pitch_rad + allowance_rad),
                  std::abs(droll) / (3.0 * a.sigma_roll_level_rad + allowance_rad)}));
    ++checked;
  }
  EXPECT_GE(checked, 12);
  EXPECT_TRUE(position_tally.ok()) << "yaw/pitch/roll: " << position_tally.summary();
  EXPECT_LE(before_position, 4) << "the transient-local position took long to arrive";
}

}  // namespace
}  // namespace startrack::testing
