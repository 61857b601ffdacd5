// `startrack solve --calibration` on a FITS frame whose time, site and weather come only from
// its keywords (what `startrack simulate` writes): a base pitched 30 deg in 1013 hPa of air.
// The stars are refracted about 34" towards the zenith (58" tan z x pressure/temperature
// factor). With the keywords' weather, yaw/pitch/roll must be the simulator's truth within
// 4 sigma of the reported base-angle sigmas; with --pressure 0 (refraction off) the pitch
// must be off by the refraction, 28-40".
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/calib/calibration_file.hpp"
#include "tests/integration/support/child_process.hpp"

namespace startrack {
namespace {

using namespace std::chrono_literals;
using testing::ChildProcess;
namespace fs = std::filesystem;

nlohmann::json solve_frame(const fs::path& dir, const std::string& name,
                           const std::vector<std::string>& extra) {
  std::vector<std::string> args = {STARTRACK_BIN,
                                   "solve",
                                   (dir / "frames" / "frame_0000.fits").string(),
                                   "--db",
                                   std::string(STARTRACK_STATE_DIR) + "/wide-10deg.stpdb",
                                   "--calibration",
                                   (dir / "true-model.json").string(),
                                   "--json"};
  args.insert(args.end(), extra.begin(), extra.end());
  ChildProcess solve(args, {}, dir / name);
  EXPECT_EQ(solve.wait(60s).value_or(-1), 0) << solve.stderr_text();
  return nlohmann::json::parse(solve.stdout_text());
}

TEST(SolveRefractionCli, KeywordWeatherRemovesRefractionFromYawPitchRoll) {
  const fs::path dir =
      fs::temp_directory_path() / ("startrack-solve-refraction-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const double yaw_deg = 40.0, pitch_deg = 30.0, roll_deg = -2.0;
  ChildProcess sim({STARTRACK_BIN,
                    "simulate",
                    "--sensor",
                    std::string(STARTRACK_SOURCE_DIR) + "/config/sensors/wide-10deg.yaml",
                    "--out",
                    (dir / "frames").string(),
                    "--zenith",
                    "--lon",
                    "121.3944",
                    "--lat",
                    "38.5222",
                    "--time",
                    "2026-12-13T14:00:00Z",
                    "--yaw",
                    std::to_string(yaw_deg),
                    "--pitch",
                    std::to_string(pitch_deg),
                    "--roll-base",
                    std::to_string(roll_deg),
                    "--pressure",
                    "1013",
                    "--temperature",
                    "5",
                    "--humidity",
                    "0.6",
                    "--seed",
                    "3",
                    "--catalog",
                    std::string(STARTRACK_STATE_DIR) + "/catalog.stcat",
                    "--no-png"},
                   {}, dir / "simulate");
  ASSERT_EQ(sim.wait(60s).value_or(-1), 0) << sim.stderr_text();
  nlohmann::json truth;
  std::ifstream(dir / "frames" / "frame_0000.truth.json") >> truth;

  // A calibration holding the simulator's true model (mounting and lens).
  const nlohmann::json& m = truth["sensor_model"];
  calib::CalibrationRecord record;
  record.created_utc = "2026-12-13T13:00:00.000Z";
  record.software_version = "test";
  record.mode = "leading";
  record.model = calib::SensorModel(
      calib::sensor_model_type_from_string(m["type"].get<std::string>(), "truth"),
      {m["width_px"].get<int>(), m["height_px"].get<int>(), m["focal_length_px"].get<double>()},
      m["param_vector"].get<std::vector<double>>(), "truth");
  const int n = calib::num_params(record.model.type());
  record.param_free.assign(static_cast<std::size_t>(n), false);
  record.covariance = Eigen::MatrixXd::Zero(n, n);
  calib::finalize_record(record);
  calib::write_calibration_file(record, dir / "true-model.json");

  const nlohmann::json with = solve_frame(dir, "solve-keywords", {});
  ASSERT_TRUE(with.value("solved", false)) << with.dump();
  EXPECT_NE(with.value("time_source", "").find("DATE-AVG"), std::string::npos) << with.dump();
  EXPECT_NE(with.value("site_source", "").find("OBSGEO"), std::string::npos) << with.dump();
  EXPECT_NE(with.value("weather_source", "").find("PRESSURE"), std::string::npos) << with.dump();
  ASSERT_TRUE(with.value("refraction", false)) << with.dump();
  const auto error_arcsec = [](const nlohmann::json& j, const char* key, double truth_deg) {
    return std::remainder(j.at(key).get<double>() - truth_deg, 360.0) * 3600.0;
  };
  const nlohmann::json& sigma = with.at("base_angles_sigma_arcsec");
  EXPECT_LT(std::abs(error_arcsec(with, "yaw_deg", yaw_deg)), 4.0 * sigma.at("yaw").get<double>())
      << with.dump();
  EXPECT_LT(std::abs(error_arcsec(with, "pitch_deg", pitch_deg)),
            4.0 * sigma.at("pitch").get<double>())
      << with.dump();
  EXPECT_LT(std::abs(error_arcsec(with, "roll_base_deg", roll_deg)),
            4.0 * sigma.at("roll").get<double>())
      << with.dump();
  // A 10 deg field with tens of stars: the pitch is known to about an arcsecond, far below
  // the refraction the other run leaves in.
  EXPECT_LT(sigma.at("pitch").get<double>(), 3.0);

  const nlohmann::json without = solve_frame(dir, "solve-vacuum", {"--pressure", "0"});
  ASSERT_TRUE(without.value("solved", false)) << without.dump();
  EXPECT_FALSE(without.value("refraction", true));
  const double pitch_error = error_arcsec(without, "pitch_deg", pitch_deg);
  std::printf("pitch error: keywords' weather %.2f\" (sigma %.2f\"), refraction off %.2f\"\n",
              error_arcsec(with, "pitch_deg", pitch_deg), sigma.at("pitch").get<double>(),
              pitch_error);
  EXPECT_GT(std::abs(pitch_error), 28.0);
  EXPECT_LT(std::abs(pitch_error), 40.0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace startrack
