// plugins/replay: binary PGM frames are replayed like the other formats (read through
// adapters::read_image), and every skipped file is reported once, with its reason, through
// the context's log sink.
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <vector>

#include "core/astro/posix_time.hpp"
#include "plugins/replay/replay_source.hpp"
#include "tests/unit/plugins/plugin_test_support.hpp"

namespace startrack::plugins {
namespace {

using namespace std::chrono_literals;
using testing::ScratchDir;

// A 12 x 8 binary PGM (P5), 16-bit (maxval 4095), every pixel `value`.
std::string pgm_16bit(int value) {
  std::string bytes = "P5\n12 8\n4095\n";
  for (int i = 0; i < 12 * 8; ++i) {
    bytes.push_back(static_cast<char>((value >> 8) & 0xff));
    bytes.push_back(static_cast<char>(value & 0xff));
  }
  return bytes;
}

class ReplaySkipsTest : public ::testing::Test {
 protected:
  ReplaySkipsTest() {
    std::filesystem::create_directories(dir_.path() / "frames");
    dir_.write("frames/a.pgm", pgm_16bit(300));
    dir_.write("frames/b_bad.pgm", "P5\n12 8\n4095\n");  // header only: truncated raster
    dir_.write("frames/c.PGM", pgm_16bit(400));
    context_.key_path = "source.replay";
    context_.config_dir = dir_.path().string();
  }

  std::unique_ptr<FrameSource> make(const std::string& extra) const {
    return make_replay_source(YAML::Load("folder: frames\n" + extra), context_);
  }

  ScratchDir dir_;
  SourceContext context_;
};

TEST_F(ReplaySkipsTest, PgmFramesAreReplayedLikeTheOtherFormats) {
  const std::unique_ptr<FrameSource> source = make("start_time: 2020-01-01T00:00:00Z\n");
  std::vector<Frame> frames;
  while (auto frame = source->next_frame(1s)) frames.push_back(std::move(*frame));
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].origin, "a.pgm");
  EXPECT_EQ(frames[1].origin, "c.PGM");  // the suffix matched ignoring case
  EXPECT_EQ(frames[0].bit_depth, 16);
  EXPECT_EQ(frames[1].source_sequence, 2u);  // 1 = b_bad.pgm, counted
  // No time in a PGM: start_time + k s (unpaced: one second per frame).
  EXPECT_EQ(frames[1].utc_mid_exposure_ns,
            astro::posix_ns_from_iso8601("2020-01-01T00:00:02Z", "test"));
  EXPECT_EQ(source->health().dropped_other, 1u);
  EXPECT_EQ(source->health().state, CameraState::kFinished);
}

TEST_F(ReplaySkipsTest, EachSkippedFileIsLoggedOnceWithItsReason) {
  dir_.write("frames/d_bad.fits", "SIMPLE  = T  this is not a FITS file");
  std::vector<std::string> lines;
  context_.log = [&](LogLevel level, const std::string& line) {
    EXPECT_EQ(level, LogLevel::kWarn);
    lines.push_back(line);
  };
  // Looping over a.pgm, b_bad.pgm, c.PGM, d_bad.fits until six frames came: the two bad
  // files skipped five times in all, each logged once, with its own reason.
  const std::unique_ptr<FrameSource> source = make("loop: true\n");
  int delivered = 0;
  while (delivered < 6) {
    ASSERT_TRUE(source->next_frame(1s));
    ++delivered;
  }
  EXPECT_EQ(source->health().dropped_other, 5u);  // b_bad 3x; d_bad 2x (the third pass ends at c)
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_NE(lines[0].find("b_bad.pgm skipped: "), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("truncated PGM"), std::string::npos) << lines[0];
  EXPECT_NE(lines[1].find("d_bad.fits skipped: "), std::string::npos) << lines[1];
}

}  // namespace
}  // namespace startrack::plugins
