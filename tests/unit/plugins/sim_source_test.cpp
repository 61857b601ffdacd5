// plugins/sim: settings errors, pacing, frame times, the truth file, late consumers, stop.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/common/input_error.hpp"
#include "core/image/opencv_interop.hpp"
#include "plugins/sim/sim_settings.hpp"
#include "plugins/sim/sim_source.hpp"
#include "tests/unit/plugins/plugin_test_support.hpp"

namespace startrack::plugins {
namespace {

using namespace std::chrono_literals;
using testing::ScratchDir;

class SimSourceTest : public ::testing::Test {
 protected:
  SimSourceTest() {
    dir_.write("sensor.yaml", testing::small_sensor_yaml());
    context_.key_path = "source.sim";
    context_.config_dir = dir_.path().string();
    context_.state_dir = (dir_.path() / "state").string();
  }

  // A valid section; tests change or add keys.
  YAML::Node section(const std::string& extra = "") const {
    return YAML::Load(
        "sensor_file: sensor.yaml\n"
        "synthetic_sky: true\n"
        "start_time: 2013-12-14T12:00:00Z\n"
        "motion: {profile: static, ra_deg: 83.8, dec_deg: -5.4, roll_deg: 30}\n" +
        extra);
  }

  // The message of the InputError parse_sim_settings throws for `node`.
  std::string error_of(const YAML::Node& node) const {
    try {
      (void)parse_sim_settings(node, context_);
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no error)";
  }

  ScratchDir dir_;
  SourceContext context_;
};

TEST_F(SimSourceTest, ParsesEveryKey) {
  const SimSettings s = parse_sim_settings(
      YAML::Load("sensor_file: sensor.yaml\n"
                 "synthetic_sky: true\n"
                 "synthetic_stars_per_sq_deg: 30\n"
                 "frame_rate_hz: 5\n"
                 "start_time: 2013-12-14T12:00:00.5Z\n"
                 "frames: 7\n"
                 "seed: 9\n"
                 "exposure_s: 0.05\n"
                 "dut1_s: 0.1\n"
                 "smear_steps: 4\n"
                 "motion: {profile: ship, heading_deg: 90, heading_rate_deg_s: 0.1,\n"
                 "         roll_amplitude_deg: 8, roll_period_s: 12, pitch_amplitude_deg: 3,\n"
                 "         pitch_period_s: 7, yaw_amplitude_deg: 1, yaw_period_s: 40,\n"
                 "         turns: [{start_s: 20, duration_s: 30, heading_change_deg: 90}]}\n"
                 "site: {lon_deg: 121.39, lat_deg: 38.52, height_m: 50}\n"
                 "weather: {pressure_hpa: 1010, temperature_c: 5, relative_humidity: 0.6}\n"
                 "truth_file: truth.jsonl\n"),
      context_);
  EXPECT_EQ(s.sensor.name, "test-small-2deg");
  EXPECT_TRUE(s.synthetic_sky);
  EXPECT_EQ(s.synthetic_stars_per_sq_deg, 30.0);
  EXPECT_EQ(s.frame_rate_hz, 5.0);
  ASSERT_TRUE(s.start_utc_ns);
  EXPECT_EQ(*s.start_utc_ns, testing::seed_utc_ns() + 500'000'000);
  EXPECT_EQ(s.frames, 7u);
  EXPECT_EQ(s.sequence.seed, 9u);
  EXPECT_EQ(s.exposure_s, 0.05);
  EXPECT_EQ(s.sequence.earth_orientation.dut1_s, 0.1);
  EXPECT_EQ(s.sequence.smear_steps, 4);
  EXPECT_EQ(s.sequence.motion.profile, sim::MotionProfile::kShip);
  EXPECT_NEAR(s.sequence.motion.heading_rad, kPi / 2.0, 1e-15);
  EXPECT_EQ(s.sequence.motion.yaw_period_s, 40.0);
  ASSERT_EQ(s.sequence.motion.turns.size(), 1u);
  EXPECT_EQ(s.sequence.motion.turns[0].duration_s, 30.0);
  EXPECT_NEAR(s.sequence.motion.turns[0].heading_change_rad, kPi / 2.0, 1e-15);
  ASSERT_TRUE(s.sequence.site);
  EXPECT_NEAR(rad_to_deg(s.sequence.site->latitude_rad), 38.52, 1e-12);
  EXPECT_EQ(s.sequence.weather.pressure_hpa, 1010.0);
  EXPECT_EQ(s.truth_file, dir_.path() / "truth.jsonl");

  const SimSettings defaults = parse_sim_settings(section(), context_);
  EXPECT_EQ(defaults.frame_rate_hz, 2.0);
  EXPECT_EQ(defaults.exposure_s, 0.1);  // the sensor file's
  EXPECT_EQ(defaults.frames, 0u);
  EXPECT_EQ(defaults.sequence.weather.pressure_hpa, 0.0);
  // The real sky has about 12 stars per square degree to V = 10.5 (the sensor limit).
  EXPECT_NEAR(defaults.synthetic_stars_per_sq_deg, 12.0, 1.5);
  EXPECT_FALSE(parse_sim_settings(YAML::Load("sensor_file: sensor.yaml\nsynthetic_sky: true\n"
                                             "motion: {ra_deg: 1, dec_deg: 2}\n"),
                                  context_)
                   .start_utc_ns);
}

TEST_F(SimSourceTest, ErrorsNameTheKeyPathAndTheValue) {
  const auto expect_error = [&](const YAML::Node& node, const std::vector<std::string>& parts) {
    const std::string message = error_of(node);
    for (const std::string& part : parts) {
      EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
    }
  };
  expect_error(section("frame_rat_hz: 3\n"), {"source.sim.frame_rat_hz", "unknown"});
  expect_error(section("frame_rate_hz: -1\n"), {"source.sim.frame_rate_hz", "-1", "> 0"});
  expect_error(section("frame_rate_hz: fast\n"), {"source.sim.frame_rate_hz", "'fast'"});
  expect_error(section("exposure_s: 0\n"), {"source.sim.exposure_s", "0"});
  expect_error(YAML::Load("sensor_file: sensor.yaml\nsynthetic_sky: true\n"
                          "start_time: yesterday\nmotion: {ra_deg: 1, dec_deg: 2}\n"),
               {"source.sim.start_time", "'yesterday'"});
  expect_error(section("frames: -3\n"), {"source.sim.frames", "'-3'"});
  expect_error(YAML::Load("sensor_file: sensor.yaml\nsynthetic_sky: true\n"
                          "motion: {profile: leading}\n"),
               {"source.sim.site", "leading"});
  expect_error(YAML::Load("sensor_file: sensor.yaml\nsynthetic_sky: true\n"
                          "motion: {profile: ship, roll_amplitude_deg: 5, roll_period_s: 0}\n"
                          "site: {lon_deg: 1, lat_deg: 2}\n"),
               {"source.sim.motion.roll_period_s", "0"});
  expect_error(YAML::Load("sensor_file: sensor.yaml\nsynthetic_sky: true\n"
                          "motion: {profile: leading, ra_deg: 10}\n"
                          "site: {lon_deg: 1, lat_deg: 2}\n"),
               {"source.sim.motion.ra_deg", "leading"});
  expect_error(YAML::Load("sensor_file: sensor.yaml\nsynthetic_sky: true\n"
                          "motion: {profile: wobble}\n"),
               {"source.sim.motion.profile", "'wobble'"});
  expect_error(YAML::Load("sensor_file: sensor.yaml\nsynthetic_sky: true\nmotion: {}\n"),
               {"source.sim.motion.ra_deg", "required"});
  expect_error(section("site: {lon_deg: 1, lat_deg: 95}\n"), {"source.sim.site.lat_deg", "95"});
  expect_error(section("site: {lon_deg: 1, lat_deg: 2, altitude: 3}\n"),
               {"source.sim.site.altitude"});
  expect_error(section("weather: {pressure_hpa: -5}\n"), {"source.sim.weather.pressure_hpa", "-5"});
  expect_error(section("dut1_s: 2\n"), {"source.sim.dut1_s", "2"});
  expect_error(section("smear_steps: 0\n"), {"source.sim.smear_steps", "0"});
  expect_error(
      YAML::Load("sensor_file: sensor.yaml\nsynthetic_sky: true\n"
                 "site: {lon_deg: 1, lat_deg: 2}\n"
                 "motion: {profile: ship, turns: [{start_s: 5, heading_change_deg: 90}]}\n"),
      {"source.sim.motion.turns[0].duration_s", "missing"});
  expect_error(YAML::Load("sensor_file: sensor.yaml\nsynthetic_sky: true\n"
                          "site: {lon_deg: 1, lat_deg: 2}\n"
                          "motion: {profile: ship, turns: 3}\n"),
               {"source.sim.motion.turns", "a list"});
  expect_error(section("truth_file: no/such/folder/t.jsonl\n"),
               {"source.sim.truth_file", "no/such/folder"});
  expect_error(YAML::Load("synthetic_sky: true\nmotion: {ra_deg: 1, dec_deg: 2}\n"),
               {"source.sim.sensor_file", "required"});
  expect_error(YAML::Load("sensor_file: missing.yaml\nsynthetic_sky: true\n"
                          "motion: {ra_deg: 1, dec_deg: 2}\n"),
               {"source.sim.sensor_file", "missing.yaml"});
  expect_error(YAML::Load("sensor_file: sensor.yaml\nmotion: {ra_deg: 1, dec_deg: 2}\n"),
               {"source.sim.catalog", "catalog.stcat"});
  expect_error(YAML::Load("[1, 2]"), {"source.sim", "a list"});
}

// Errors carry the configuration file and the line of the value (the section was handed to
// the plugin's reader by the daemon), and an unknown key in any section names the known ones.
TEST_F(SimSourceTest, ErrorsNameTheFileAndLineAndRefuseUnknownKeysInEverySection) {
  context_.source_name = "startrackd.yaml";
  const auto expect_error = [&](const YAML::Node& node, const std::vector<std::string>& parts) {
    const std::string message = error_of(node);
    for (const std::string& part : parts) {
      EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
    }
  };
  // section() holds four lines; the extra key is on line 5.
  expect_error(section("frame_rate_hz: -1\n"),
               {"source.sim.frame_rate_hz '-1' (from startrackd.yaml line 5)", "> 0"});
  expect_error(section("frames: 1e23\n"), {"source.sim.frames '1e23' (from startrackd.yaml line 5)",
                                           "is outside [0, 9223372036854775807]"});
  expect_error(
      section("frame_rat_hz: 3\n"),
      {"'source.sim.frame_rat_hz' (from startrackd.yaml line 5)", "unknown", "frame_rate_hz"});
  expect_error(
      YAML::Load("sensor_file: sensor.yaml\nsynthetic_sky: true\n"
                 "motion: {ra_deg: 1, dec_deg: 2, rol_deg: 3}\n"),
      {"'source.sim.motion.rol_deg' (from startrackd.yaml line 3)", "unknown", "roll_deg"});
  expect_error(section("site: {lon_deg: 1, lat_deg: 2, altitude: 3}\n"),
               {"'source.sim.site.altitude' (from startrackd.yaml line 5)", "height_m"});
  expect_error(section("weather: {pressur_hpa: 1000}\n"),
               {"'source.sim.weather.pressur_hpa' (from startrackd.yaml line 5)", "pressure_hpa"});
  // An error inside the sensor file names that file and its line, after the key that chose it.
  dir_.write("broken.yaml", testing::small_sensor_yaml() + "colour: red\n");
  expect_error(YAML::Load("sensor_file: broken.yaml\nsynthetic_sky: true\n"
                          "motion: {ra_deg: 1, dec_deg: 2}\n"),
               {"source.sim.sensor_file (from startrackd.yaml line 1)",
                (dir_.path() / "broken.yaml").string() + " line 17", "'colour'"});
}

// Frames come at frame_rate_hz on the steady clock, with the simulated UTC start + i / rate,
// consecutive sequence numbers, and the truth line of each frame is in the file when the frame
// is returned.
TEST_F(SimSourceTest, PacesFramesAndWritesTheTruthFirst) {
  const double rate_hz = 10.0;
  const int count = 8;
  const std::unique_ptr<FrameSource> source =
      make_sim_source(section("frame_rate_hz: 10\nframes: 8\ntruth_file: truth.jsonl\n"), context_);
  EXPECT_EQ(source->name(), "sim");
  std::vector<std::chrono::steady_clock::time_point> arrivals;
  std::ifstream truth;
  for (int i = 0; i < count; ++i) {
    const std::optional<Frame> frame = source->next_frame(2s);
    ASSERT_TRUE(frame) << i;
    arrivals.push_back(std::chrono::steady_clock::now());
    EXPECT_EQ(frame->source_sequence, static_cast<std::uint64_t>(i));
    EXPECT_EQ(frame->utc_mid_exposure_ns, testing::seed_utc_ns() + i * 100'000'000LL);
    EXPECT_EQ(frame->time_source, FrameTimeSource::kSimulated);
    EXPECT_EQ(frame->time_sigma_s, 0.0);
    EXPECT_EQ(startrack::image::to_mat(frame->pixels).type(), CV_16UC1);
    EXPECT_EQ(startrack::image::to_mat(frame->pixels).cols, 256);
    EXPECT_EQ(frame->exposure_s, 0.1);
    if (i == 0) truth.open(dir_.path() / "truth.jsonl");
    std::string line;
    ASSERT_TRUE(std::getline(truth, line)) << "no truth line for frame " << i;
    const nlohmann::json j = nlohmann::json::parse(line);
    EXPECT_EQ(j.at("source_sequence").get<std::uint64_t>(), frame->source_sequence);
    EXPECT_EQ(j.at("utc_posix_ns").get<std::int64_t>(), frame->utc_mid_exposure_ns);
    EXPECT_EQ(j.at("q_base_from_icrs").size(), 4u);
    EXPECT_NEAR(j.at("ra_deg").get<double>(), 83.8, 1e-9);
    EXPECT_NEAR(j.at("dec_deg").get<double>(), -5.4, 1e-9);
    EXPECT_NEAR(j.at("roll_deg").get<double>(), 30.0, 1e-9);
    EXPECT_GT(j.at("stars_rendered").get<int>(), 0);
    EXPECT_EQ(j.at("exposure_s").get<double>(), 0.1);
    EXPECT_FALSE(j.contains("yaw_deg"));  // no site
    EXPECT_EQ(j.at("utc").get<std::string>().substr(0, 19), "2013-12-14T12:00:00");
  }
  // Frame 0 is due at the first call and comes as soon as it is rendered; later frames are
  // rendered while the caller waits and come on schedule, so from frame 1 on only the
  // wake-up jitter of two instants counts: a few ms on a loaded 2-core machine, 30 ms of
  // 600 ms is a wide bound.
  const double span_s = std::chrono::duration<double>(arrivals.back() - arrivals[1]).count();
  EXPECT_NEAR(span_s, (count - 2) / rate_hz, 0.03);
  EXPECT_FALSE(source->next_frame(100ms));
  const SourceHealth health = source->health();
  EXPECT_EQ(health.state, CameraState::kFinished);
  EXPECT_EQ(health.frames_delivered, static_cast<std::uint64_t>(count));
  EXPECT_EQ(health.other.at("late_frames"), 0u);
}

// A consumer late by several periods gets the latest slot at once (no burst) and the skipped
// slots show as a counted gap in source_sequence.
TEST_F(SimSourceTest, LateConsumerSkipsAndCounts) {
  const std::unique_ptr<FrameSource> source =
      make_sim_source(section("frame_rate_hz: 5\n"), context_);
  ASSERT_TRUE(source->next_frame(1s));
  std::this_thread::sleep_for(900ms);  // 4.5 periods
  const auto before = std::chrono::steady_clock::now();
  const std::optional<Frame> frame = source->next_frame(1s);
  ASSERT_TRUE(frame);
  // Rendering only (~10 ms, more on a loaded machine), no wait for a later slot (200 ms).
  EXPECT_LT(std::chrono::steady_clock::now() - before, 150ms);
  const std::uint64_t late = source->health().other.at("late_frames");
  EXPECT_GE(frame->source_sequence, 4u);
  EXPECT_EQ(late, frame->source_sequence - 1);
  EXPECT_EQ(
      frame->utc_mid_exposure_ns,
      testing::seed_utc_ns() + static_cast<std::int64_t>(frame->source_sequence) * 200'000'000);
  // The next one comes on schedule again, without a gap.
  const std::optional<Frame> next = source->next_frame(1s);
  ASSERT_TRUE(next);
  EXPECT_EQ(next->source_sequence, frame->source_sequence + 1);
}

TEST_F(SimSourceTest, TimeoutKeepsTheFrameAndStopUnblocks) {
  const std::unique_ptr<FrameSource> source =
      make_sim_source(section("frame_rate_hz: 0.5\n"), context_);
  ASSERT_TRUE(source->next_frame(1s));     // frame 0 is due at once
  EXPECT_FALSE(source->next_frame(50ms));  // frame 1 is due in 2 s
  EXPECT_EQ(source->health().state, CameraState::kStreaming);
  std::thread stopper([&] {
    std::this_thread::sleep_for(100ms);
    source->stop();
  });
  const auto before = std::chrono::steady_clock::now();
  EXPECT_FALSE(source->next_frame(10s));
  EXPECT_LT(std::chrono::steady_clock::now() - before, 1s);
  stopper.join();
  EXPECT_FALSE(source->next_frame(10s));  // at once after stop()
  EXPECT_EQ(source->health().frames_delivered, 1u);
}

// Site profiles put the base angles in the truth line.
TEST_F(SimSourceTest, LeadingTruthHasLevelAngles) {
  const std::unique_ptr<FrameSource> source = make_sim_source(
      YAML::Load("sensor_file: sensor.yaml\nsynthetic_sky: true\nframe_rate_hz: 50\n"
                 "start_time: 2013-12-14T12:00:00Z\nmotion: {profile: leading}\n"
                 "site: {lon_deg: 121.39, lat_deg: 38.52}\ntruth_file: t.jsonl\n"),
      context_);
  ASSERT_TRUE(source->next_frame(1s));
  std::ifstream truth(dir_.path() / "t.jsonl");
  std::string line;
  ASSERT_TRUE(std::getline(truth, line));
  const nlohmann::json j = nlohmann::json::parse(line);
  EXPECT_EQ(j.at("yaw_deg").get<double>(), 0.0);
  EXPECT_EQ(j.at("pitch_deg").get<double>(), 0.0);
  EXPECT_EQ(j.at("roll_base_deg").get<double>(), 0.0);
  EXPECT_EQ(j.at("place").get<std::string>(), "observed");
  // The boresight is near the zenith: Dec ~ latitude (precession since J2000 moves it < 0.2 deg).
  EXPECT_NEAR(j.at("dec_deg").get<double>(), 38.52, 0.2);
}

}  // namespace
}  // namespace startrack::plugins
