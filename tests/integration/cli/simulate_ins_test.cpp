// `startrack simulate --motion ship` writes the INS of its motion beside the frames (ins.jsonl,
// the INS file of adapters/ins_file): at the INS rate over the frames' span, with the bias,
// latency and noise asked for, on the same motion as the frames (each frame's truth yaw, pitch
// and roll is the INS truth at that instant), through a turn.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "adapters/ins_file/ins_file.hpp"
#include "core/attitude/frames.hpp"
#include "core/common/units.hpp"
#include "tests/integration/support/child_process.hpp"

namespace startrack {
namespace {

using namespace std::chrono_literals;
using testing::ChildProcess;
namespace fs = std::filesystem;

TEST(SimulateIns, ShipMotionWritesItsInsFile) {
  const fs::path dir =
      fs::temp_directory_path() / ("startrack-simulate-ins-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  ChildProcess sim({STARTRACK_BIN,
                    "simulate",
                    "--sensor",
                    std::string(STARTRACK_SOURCE_DIR) + "/config/sensors/wide-10deg.yaml",
                    "--out",
                    dir.string(),
                    "--zenith",
                    "--lon",
                    "121.3944",
                    "--lat",
                    "38.5222",
                    "--time",
                    "2026-12-13T20:00:00Z",
                    "--yaw",
                    "30",
                    "--motion",
                    "ship",
                    "--count",
                    "3",
                    "--interval",
                    "2",
                    "--turn",
                    "1,2,90",
                    "--synthetic-sky",
                    "2",
                    "--no-png",
                    "--ins-rate",
                    "50",
                    "--ins-heading-noise",
                    "0",
                    "--ins-roll-pitch-noise",
                    "0",
                    "--ins-heading-bias",
                    "0.1",
                    "--ins-latency",
                    "20"},
                   {}, dir / "simulate");
  ASSERT_EQ(sim.wait(120s).value_or(-1), 0) << sim.stderr_text();
  const auto samples = ins_file::read_ins_file(dir / "ins.jsonl");
  // 1 s before frame 0 to 1 s after frame 2 (4 s later) at 50 Hz, both ends: 301 samples.
  ASSERT_EQ(samples.size(), 301u);
  EXPECT_EQ(samples[1].utc_ns - samples[0].utc_ns, 20'000'000);
  EXPECT_NEAR(samples[0].sigma_rad.z(), 0.0, 1e-15);  // noise 0: the INS states sigma 0
  // Each frame's truth against the INS at the frame's instant: the sample stamped t + latency
  // describes the ship at t, so it is the frame's truth plus the 0.1 deg heading bias (no
  // noise; the frames are at whole 20 ms steps from the first sample).
  std::ifstream lines(dir / "ins.jsonl");
  std::vector<nlohmann::json> records;
  for (std::string line; std::getline(lines, line);) records.push_back(nlohmann::json::parse(line));
  for (int i = 0; i < 3; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04d.truth.json", i);
    std::ifstream in(dir / name);
    const nlohmann::json truth = nlohmann::json::parse(in);
    const auto& p = truth.at("pointing");
    const std::int64_t frame_ns = samples[0].utc_ns + 1'000'000'000 + i * 2'000'000'000LL;
    const std::size_t k = static_cast<std::size_t>((frame_ns + 20'000'000 - samples[0].utc_ns) /
                                                   20'000'000);  // stamped at frame + latency
    ASSERT_LT(k, samples.size());
    ASSERT_EQ(samples[k].utc_ns, frame_ns + 20'000'000);
    const frames::BaseAngles measured =
        frames::base_angles_of(samples[k].q_ned_from_base.toRotationMatrix());
    EXPECT_NEAR(
        std::remainder(rad_to_deg(measured.yaw_rad) - p.at("yaw_deg").get<double>() - 0.1, 360.0),
        0.0, 1e-6)
        << "frame " << i;
    EXPECT_NEAR(rad_to_deg(measured.pitch_rad), p.at("pitch_deg").get<double>(), 1e-6);
    EXPECT_NEAR(rad_to_deg(measured.roll_rad), p.at("roll_base_deg").get<double>(), 1e-6);
  }
  // The turn: 90 deg between 1 and 3 s after the epoch, so frame 2 (4 s) heads about 120 deg.
  std::ifstream last(dir / "frame_0002.truth.json");
  const double yaw2 = nlohmann::json::parse(last).at("pointing").at("yaw_deg").get<double>();
  EXPECT_NEAR(yaw2, 120.0, 2.5);  // the 2 deg yaw oscillation on top
  fs::remove_all(dir);
}

}  // namespace
}  // namespace startrack
