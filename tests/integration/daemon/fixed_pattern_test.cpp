// startrackd with a corrupt fixed-pattern map in its state directory (docs/operations.md,
// pixel_correction): the log names the file and what is wrong, the daemon learns a new map
// from the frames, writes it back (complete, checksummed) and keeps publishing attitudes and
// SensorHealth with its fixed_pattern_pixels.
#include <gtest/gtest.h>

#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/integration/daemon/daemon_test_support.hpp"

namespace startrack::testing {
namespace {

using namespace std::chrono_literals;

// The size of a valid map of the 1024 x 1024 px sensor (daemon/service/fixed_pattern_file.hpp:
// 24-byte header, 2 bytes per pixel, 8-byte checksum).
constexpr std::uintmax_t kMapBytes = 24 + 2ull * 1024 * 1024 + 8;

bool map_rewritten(const std::filesystem::path& file) {
  std::error_code ec;
  if (std::filesystem::file_size(file, ec) != kMapBytes || ec) return false;
  std::ifstream in(file, std::ios::binary);
  char magic[8] = {};
  in.read(magic, sizeof magic);
  return std::memcmp(magic, "STFPM1\n", 8) == 0;
}

TEST(DaemonFixedPattern, ACorruptMapIsLoggedRebuiltAndTheDaemonKeepsPublishing) {
  const auto dir = scratch_dir("fixed-pattern");
  const auto map_file = dir / "fixed_pattern.stfpm";
  {
    // The start of a real map's header, then garbage: a write cut short by hand.
    std::ofstream out(map_file, std::ios::binary);
    out.write("STFPM1\n\0", 8);
    out << "not the rest of a map";
  }
  DaemonConfig c;
  c.sensor_id = "it-dark-fpm";
  c.extra =
      "pixel_correction:\n  fixed_pattern: {learn: true, learn_every_frames: 1, min_motion_px: "
      "0, save_period_s: 1}\n";
  const auto config = write_config(dir, c);
  Subscriber sub(c.sensor_id);
  ChildProcess daemon(daemon_argv(config), loopback_env(), dir / "startrackd");

  // Keeps publishing: valid attitudes after the start (the ship profile moves the sky).
  const bool published = sub.wait_until(
      [](const Subscriber::Received& r) {
        int valid = 0;
        for (const auto& a : r.attitudes) valid += a.status == startrack_ATTITUDE_VALID ? 1 : 0;
        return valid >= 8 && r.health.size() >= 2;
      },
      60s);
  ASSERT_TRUE(published) << daemon.stderr_text();
  ASSERT_TRUE(daemon.running()) << daemon.stderr_text();

  const std::string log = daemon.stderr_text();
  EXPECT_NE(log.find("fixed-pattern map " + map_file.string() + ":"), std::string::npos) << log;
  EXPECT_NE(log.find("truncated"), std::string::npos) << log;
  EXPECT_NE(log.find("learning a new map from the frames"), std::string::npos) << log;

  // Rebuilt: the new map replaces the corrupt file within save_period_s (1 s) of health ticks.
  bool rewritten = false;
  const auto end = std::chrono::steady_clock::now() + 20s;
  while (!(rewritten = map_rewritten(map_file)) && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_TRUE(rewritten) << std::filesystem::file_size(map_file) << "\n" << daemon.stderr_text();

  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(10s).value_or(-1), 0) << daemon.stderr_text();
  const Subscriber::Received r = sub.snapshot();
  ASSERT_FALSE(r.health.empty());
  // The wide sensor renders no hot pixels: the map flags (almost) nothing; a star is never
  // on the same pixels for 11 fed frames under the ship's motion.
  EXPECT_LT(r.health.back().fixed_pattern_pixels, 50u);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace startrack::testing
