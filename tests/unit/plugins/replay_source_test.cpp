// plugins/replay: file order, times (times file, FITS DATE-AVG / DATE-OBS + EXPTIME / 2,
// start_time + i / rate), unreadable files counted, end and loop, pacing, settings errors.
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "adapters/fits/image_io.hpp"
#include "adapters/sim_output/sim_fits.hpp"
#include "core/astro/posix_time.hpp"
#include "core/common/input_error.hpp"
#include "core/image/opencv_interop.hpp"
#include "core/sim/sky_sequence.hpp"
#include "core/sim/synthetic_sky.hpp"
#include "plugins/replay/replay_source.hpp"
#include "tests/unit/plugins/plugin_test_support.hpp"

namespace startrack::plugins {
namespace {

using namespace std::chrono_literals;
using testing::ScratchDir;

cv::Mat test_image(int value) {
  return cv::Mat(8, 12, CV_16UC1, cv::Scalar(value));
}

class ReplaySourceTest : public ::testing::Test {
 protected:
  ReplaySourceTest() {
    frames_ = dir_.path() / "frames";
    std::filesystem::create_directories(frames_);
    // b.fits: DATE-OBS (start) and EXPTIME: the time is the middle of the exposure.
    const std::vector<adapters::FitsKeyword> b{
        {"DATE-OBS", std::string("2013-12-14T12:00:01.000"), ""},
        {"EXPTIME", 0.2, ""},
        {"EGAIN", 0.5, ""}};
    adapters::write_fits(frames_ / "b.fits", startrack::image::view_of(test_image(200)), b);
    // a.fits: DATE-AVG (mid-exposure) wins over DATE-OBS.
    const std::vector<adapters::FitsKeyword> a{
        {"DATE-OBS", std::string("2013-12-14T11:59:59.950"), ""},
        {"DATE-AVG", std::string("2013-12-14T12:00:00.000"), ""},
        {"EXPTIME", 0.1, ""}};
    adapters::write_fits(frames_ / "a.fits", startrack::image::view_of(test_image(100)), a);
    dir_.write("frames/c_bad.fits", "SIMPLE  = T  this is not a FITS file");
    cv::Mat png(8, 12, CV_8UC1, cv::Scalar(40));
    adapters::write_png(frames_ / "d.png", startrack::image::view_of(png));
    dir_.write("frames/notes.txt", "not a frame");
    context_.key_path = "source.replay";
    context_.config_dir = dir_.path().string();
  }

  std::unique_ptr<FrameSource> make(const std::string& extra) const {
    return make_replay_source(YAML::Load("folder: frames\n" + extra), context_);
  }

  std::string error_of(const std::string& yaml) const {
    try {
      (void)make_replay_source(YAML::Load(yaml), context_);
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no error)";
  }

  ScratchDir dir_;
  std::filesystem::path frames_;
  SourceContext context_;
};

TEST_F(ReplaySourceTest, ReplaysInNameOrderWithFileTimesAndCountsUnreadableFiles) {
  const std::unique_ptr<FrameSource> source = make("start_time: 2020-01-01T00:00:00Z\n");
  EXPECT_EQ(source->name(), "replay");
  std::vector<Frame> frames;
  while (auto frame = source->next_frame(1s)) frames.push_back(std::move(*frame));
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].origin, "a.fits");
  EXPECT_EQ(frames[1].origin, "b.fits");
  EXPECT_EQ(frames[2].origin, "d.png");
  EXPECT_EQ(frames[0].source_sequence, 0u);
  EXPECT_EQ(frames[1].source_sequence, 1u);
  EXPECT_EQ(frames[2].source_sequence, 3u);  // 2 = c_bad.fits, counted below
  EXPECT_EQ(frames[0].utc_mid_exposure_ns, testing::seed_utc_ns());
  EXPECT_EQ(frames[1].utc_mid_exposure_ns, testing::seed_utc_ns() + 1'100'000'000);
  EXPECT_EQ(frames[0].time_source, FrameTimeSource::kFile);
  // No time in a PNG: start_time + 3 s (unpaced: one second per frame).
  EXPECT_EQ(frames[2].utc_mid_exposure_ns,
            astro::posix_ns_from_iso8601("2020-01-01T00:00:03Z", "test"));
  EXPECT_EQ(frames[2].time_source, FrameTimeSource::kSimulated);
  EXPECT_EQ(startrack::image::to_mat(frames[0].pixels).type(), CV_16UC1);
  EXPECT_EQ(frames[0].pixels.at<std::uint16_t>(3, 4), 100);
  EXPECT_EQ(startrack::image::to_mat(frames[2].pixels).type(), CV_8UC1);
  EXPECT_EQ(frames[2].bit_depth, 8);
  EXPECT_EQ(frames[1].exposure_s, 0.2);
  EXPECT_EQ(frames[1].gain, 0.5);
  EXPECT_TRUE(std::isnan(frames[2].exposure_s));
  const SourceHealth health = source->health();
  EXPECT_EQ(health.state, CameraState::kFinished);
  EXPECT_EQ(health.frames_delivered, 3u);
  EXPECT_EQ(health.dropped_other, 1u);
  EXPECT_EQ(source->next_frame(10ms), std::nullopt);
  EXPECT_NE(health.detail.find("c_bad.fits"), std::string::npos) << health.detail;
  const std::unique_ptr<FrameSource> bad_only = make("pattern: c_bad.fits\n");
  EXPECT_FALSE(bad_only->next_frame(1s));
  EXPECT_EQ(bad_only->health().dropped_other, 1u);
  EXPECT_NE(bad_only->health().detail.find("c_bad.fits"), std::string::npos)
      << bad_only->health().detail;
  EXPECT_EQ(bad_only->health().state, CameraState::kFinished);
}

TEST_F(ReplaySourceTest, TimesFileAndPattern) {
  dir_.write("times.txt",
             "# name time\n"
             "a.fits 2021-06-01T10:00:00.25Z\n"
             "\n"
             "b.fits 2021-06-01T10:00:00.75Z\n");
  const std::unique_ptr<FrameSource> source =
      make("pattern: '?.fits'\ntimes_file: times.txt\nloop: false\n");
  const auto a = source->next_frame(1s);
  const auto b = source->next_frame(1s);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->origin, "a.fits");
  EXPECT_EQ(a->utc_mid_exposure_ns, astro::posix_ns_from_iso8601("2021-06-01T10:00:00.25Z", "t"));
  EXPECT_EQ(b->utc_mid_exposure_ns, astro::posix_ns_from_iso8601("2021-06-01T10:00:00.75Z", "t"));
  EXPECT_FALSE(source->next_frame(1s));
  EXPECT_EQ(source->health().state, CameraState::kFinished);

  // A suffix pattern; and a times file must cover every selected frame.
  const std::unique_ptr<FrameSource> png = make("pattern: .png\n");
  const auto d = png->next_frame(1s);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->origin, "d.png");
  EXPECT_FALSE(png->next_frame(1s));
  const std::string missing =
      error_of("folder: frames\npattern: '*.fits'\ntimes_file: times.txt\n");
  EXPECT_NE(missing.find("source.replay.times_file"), std::string::npos) << missing;
  EXPECT_NE(missing.find("c_bad.fits"), std::string::npos) << missing;
  dir_.write("bad_times.txt", "a.fits noon\n");
  const std::string malformed = error_of("folder: frames\ntimes_file: bad_times.txt\n");
  EXPECT_NE(malformed.find("bad_times.txt:1"), std::string::npos) << malformed;
  EXPECT_NE(malformed.find("noon"), std::string::npos) << malformed;
}

TEST_F(ReplaySourceTest, LoopsAndPaces) {
  const std::unique_ptr<FrameSource> source =
      make("pattern: '?.fits'\nloop: true\nframe_rate_hz: 20\n");
  std::vector<std::chrono::steady_clock::time_point> arrivals;
  for (std::uint64_t k = 0; k < 6; ++k) {
    const auto frame = source->next_frame(1s);
    ASSERT_TRUE(frame) << k;
    arrivals.push_back(std::chrono::steady_clock::now());
    EXPECT_EQ(frame->source_sequence, k);
    EXPECT_EQ(frame->origin, k % 2 == 0 ? "a.fits" : "b.fits");
  }
  // 5 periods of 50 ms; wake-up jitter of a loaded machine: a few ms; 30 ms is wide.
  EXPECT_NEAR(std::chrono::duration<double>(arrivals.back() - arrivals.front()).count(), 0.25,
              0.03);
  EXPECT_EQ(source->health().state, CameraState::kStreaming);
  EXPECT_EQ(source->health().other.at("passes"), 3u);
}

// Each file is decoded once and served from memory on the later passes (the cache), so a
// file overwritten after the first pass still replays as it was; with cache_mb: 0 every
// pass decodes the file again. Pixels and header values come back identical either way.
TEST_F(ReplaySourceTest, LaterPassesAreServedFromMemory) {
  const std::vector<adapters::FitsKeyword> exposure{{"EXPTIME", 0.1, ""}};
  for (const bool cached : {true, false}) {
    SCOPED_TRACE(cached ? "cached" : "cache_mb: 0");
    adapters::write_fits(frames_ / "a.fits", startrack::image::view_of(test_image(100)), exposure);
    const std::unique_ptr<FrameSource> source =
        make(std::string("pattern: 'a.fits'\nloop: true\n") + (cached ? "" : "cache_mb: 0\n"));
    const auto first = source->next_frame(1s);
    ASSERT_TRUE(first);
    EXPECT_EQ(first->pixels.at<std::uint16_t>(3, 4), 100);
    EXPECT_EQ(source->health().other.at("cached_files"), cached ? 1u : 0u);
    adapters::write_fits(frames_ / "a.fits", startrack::image::view_of(test_image(555)), exposure);
    const auto second = source->next_frame(1s);
    ASSERT_TRUE(second);
    EXPECT_EQ(second->source_sequence, 1u);
    EXPECT_EQ(second->pixels.at<std::uint16_t>(3, 4), cached ? 100 : 555);
    EXPECT_DOUBLE_EQ(second->exposure_s, 0.1);
    EXPECT_EQ(second->origin, "a.fits");
  }
}

// preload: the files are in memory before the first frame, so a file overwritten after the
// source started (and before its turn) still replays as it was; an unreadable file is
// counted at its turn, not during the preload; next_frame() returns at its timeout while
// preloading, one file decoded per call at least (zero timeouts: the 4 files of the folder
// take at most 4 calls).
TEST_F(ReplaySourceTest, PreloadDecodesEveryFileBeforeTheFirstFrame) {
  const std::vector<adapters::FitsKeyword> exposure{{"EXPTIME", 0.1, ""}};
  const std::unique_ptr<FrameSource> source = make("preload: true\n");
  std::optional<Frame> first;
  int calls = 0;
  while (!first && calls < 4) {
    first = source->next_frame(0ms);
    ++calls;
  }
  ASSERT_TRUE(first) << "no frame after " << calls << " calls";
  EXPECT_EQ(first->origin, "a.fits");
  EXPECT_EQ(source->health().other.at("cached_files"), 3u);  // a, b, d (c is unreadable)
  EXPECT_EQ(source->health().dropped_other, 0u);
  adapters::write_fits(frames_ / "b.fits", startrack::image::view_of(test_image(555)), exposure);
  const auto second = source->next_frame(1s);
  ASSERT_TRUE(second);
  EXPECT_EQ(second->origin, "b.fits");
  EXPECT_EQ(second->pixels.at<std::uint16_t>(3, 4), 200);  // as preloaded
  const auto third = source->next_frame(1s);               // c_bad.fits skipped at its turn: d.png
  ASSERT_TRUE(third);
  EXPECT_EQ(third->origin, "d.png");
  EXPECT_EQ(source->health().dropped_other, 1u);
}

TEST_F(ReplaySourceTest, StopUnblocks) {
  const std::unique_ptr<FrameSource> source = make("frame_rate_hz: 0.2\n");
  ASSERT_TRUE(source->next_frame(1s));
  EXPECT_FALSE(source->next_frame(20ms));  // the next is due in 5 s
  std::thread stopper([&] {
    std::this_thread::sleep_for(100ms);
    source->stop();
  });
  const auto before = std::chrono::steady_clock::now();
  EXPECT_FALSE(source->next_frame(10s));
  EXPECT_LT(std::chrono::steady_clock::now() - before, 1s);
  stopper.join();
  EXPECT_FALSE(source->next_frame(10s));
}

// Frames written by `startrack simulate` (adapters/sim_output: DATE-OBS = start, DATE-AVG =
// mid-exposure, 3 decimals) replay with the truth's mid-exposure time and the same pixels.
TEST_F(ReplaySourceTest, ReplaysSimulatedFitsAtTheirTruthTime) {
  sim::SequenceSpec spec;
  spec.motion.ra_rad = 1.0;
  spec.motion.dec_rad = 0.5;
  const sim::SensorDescription sensor = testing::small_sensor();
  const sim::SkySequence sequence(sensor, sim::synthetic_sky({20.0, 3.0, 10.5, 1}), spec);
  const std::filesystem::path folder = dir_.path() / "simulated";
  std::filesystem::create_directories(folder);
  std::vector<sim::SequenceFrame> written;
  for (std::uint64_t i = 0; i < 2; ++i) {
    written.push_back(sequence.render(
        i, testing::seed_utc_ns() + 250'000'000 + static_cast<std::int64_t>(i) * 500'000'000, 0.2));
    const std::string name = "frame_000" + std::to_string(i);
    sim_output::write_sim_fits(folder / (name + ".fits"), written.back().pixels, sensor,
                               written.back().scene, name + ".truth.json");
  }
  const std::unique_ptr<FrameSource> source =
      make_replay_source(YAML::Load("folder: simulated\n"), context_);
  for (const sim::SequenceFrame& truth : written) {
    const auto frame = source->next_frame(1s);
    ASSERT_TRUE(frame);
    EXPECT_EQ(frame->utc_mid_exposure_ns, truth.utc_mid_exposure_ns);  // ms in the file
    EXPECT_EQ(frame->time_source, FrameTimeSource::kFile);
    EXPECT_EQ(frame->exposure_s, 0.2);
    EXPECT_EQ(cv::norm(startrack::image::to_mat(frame->pixels),
                       startrack::image::to_mat(truth.pixels), cv::NORM_INF),
              0.0);
  }
}

TEST_F(ReplaySourceTest, ErrorsNameTheKeyPathAndTheValue) {
  const auto expect_error = [&](const std::string& yaml, const std::vector<std::string>& parts) {
    const std::string message = error_of(yaml);
    for (const std::string& part : parts) {
      EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
    }
  };
  expect_error("pattern: '*.fits'\n", {"source.replay.folder", "required"});
  expect_error("folder: nowhere\n", {"source.replay.folder", "nowhere"});
  expect_error("folder: frames\nfrme_rate_hz: 2\n", {"source.replay.frme_rate_hz", "unknown"});
  expect_error("folder: frames\nframe_rate_hz: -2\n", {"source.replay.frame_rate_hz", "-2"});
  expect_error("folder: frames\nloop: sometimes\n", {"source.replay.loop", "'sometimes'"});
  expect_error("folder: frames\npattern: '*.raw'\n", {"source.replay.pattern", "*.raw"});
  expect_error("folder: frames\nstart_time: soon\n", {"source.replay.start_time", "'soon'"});
  expect_error("folder: frames\ntimes_file: none.txt\n", {"source.replay.times_file", "none.txt"});
}

// Errors carry the configuration file and the line, and an unknown key names the known ones.
TEST_F(ReplaySourceTest, ErrorsNameTheFileAndLineAndTheKnownKeys) {
  context_.source_name = "startrackd.yaml";
  const std::string unknown = error_of("folder: frames\nfrme_rate_hz: 2\n");
  for (const char* part : {"'source.replay.frme_rate_hz' (from startrackd.yaml line 2)", "unknown",
                           "frame_rate_hz", "times_file"}) {
    EXPECT_NE(unknown.find(part), std::string::npos) << part << " not in: " << unknown;
  }
  const std::string rate = error_of("folder: frames\nloop: false\nframe_rate_hz: 2000\n");
  EXPECT_NE(rate.find("source.replay.frame_rate_hz '2000' (from startrackd.yaml line 3) is outside "
                      "[0, 1000] Hz"),
            std::string::npos)
      << rate;
}

}  // namespace
}  // namespace startrack::plugins
