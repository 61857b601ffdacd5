// `startrack solve --calibration FILE --time T --wcs-dir DIR` end to end: a rendered frame of
// the wide-10deg sensor (its physical lens, k1 = -0.05: 0.55 px at the corners), solved
// through a calibration holding the simulator's true model, with the time (so the solver's
// attitude is the true one and the WCS must be refitted to catalog places). astropy maps the
// rendered stars' CATALOG (J2000) places through the written TAN-SIP header back to their
// true pixels. Expected error: the attitude's own (~0.01 px), proper motion since J2000
// (median star ~1" = 0.03 px), the SIP fit (<= 0.01 px); aberration (20" = 0.6 px here) would
// show if the WCS were fitted to the true attitude, and the lens at the corners if it were
// TAN only. Bounds: median 0.1 px, 90th percentile 0.2 px.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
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

TEST(SolveWcsCli, CalibratedTanSipMapsCatalogPlacesToTheirPixels) {
  const fs::path dir =
      fs::temp_directory_path() / ("startrack-solve-wcs-cli-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string utc = "2026-12-13T20:00:00Z";
  ChildProcess sim(
      {STARTRACK_BIN, "simulate", "--sensor",
       std::string(STARTRACK_SOURCE_DIR) + "/config/sensors/wide-10deg.yaml", "--out",
       (dir / "frames").string(), "--ra", "83.8", "--dec", "-5.4", "--roll", "30", "--time", utc,
       "--seed", "7", "--catalog", std::string(STARTRACK_STATE_DIR) + "/catalog.stcat", "--no-png"},
      {}, dir / "simulate");
  ASSERT_EQ(sim.wait(60s).value_or(-1), 0) << sim.stderr_text();
  nlohmann::json truth;
  std::ifstream(dir / "frames" / "frame_0000.truth.json") >> truth;

  // A calibration holding the true model.
  const nlohmann::json& m = truth["sensor_model"];
  calib::CalibrationRecord record;
  record.created_utc = "2026-12-13T19:00:00.000Z";
  record.software_version = "test";
  record.mode = "optical";
  record.model = calib::SensorModel(
      calib::sensor_model_type_from_string(m["type"].get<std::string>(), "truth"),
      {m["width_px"].get<int>(), m["height_px"].get<int>(), m["focal_length_px"].get<double>()},
      m["param_vector"].get<std::vector<double>>(), "truth");
  const int n = calib::num_params(record.model.type());
  record.param_free.assign(static_cast<std::size_t>(n), false);
  record.covariance = Eigen::MatrixXd::Zero(n, n);
  calib::finalize_record(record);
  calib::write_calibration_file(record, dir / "true-model.json");

  ChildProcess solve({STARTRACK_BIN, "solve", (dir / "frames" / "frame_0000.fits").string(), "--db",
                      std::string(STARTRACK_STATE_DIR) + "/wide-10deg.stpdb", "--calibration",
                      (dir / "true-model.json").string(), "--time", utc, "--wcs-dir",
                      (dir / "wcs").string(), "--json"},
                     {}, dir / "solve");
  ASSERT_EQ(solve.wait(60s).value_or(-1), 0) << solve.stderr_text();
  const nlohmann::json j = nlohmann::json::parse(solve.stdout_text());
  ASSERT_TRUE(j.value("solved", false)) << j.dump();
  ASSERT_TRUE(j.contains("wcs")) << j.dump();
  EXPECT_EQ(j.value("wcs_type", ""), "TAN-SIP");
  EXPECT_LE(j.value("wcs_max_error_px", 1.0), 0.01);

  if (std::system("/usr/bin/python3 -c 'import astropy.wcs' >/dev/null 2>&1") != 0) {
    fs::remove_all(dir);
    GTEST_SKIP() << "python3-astropy is not installed: the WCS was written but not read back";
  }
  std::vector<std::array<double, 2>> pixels;
  {
    std::ofstream table(dir / "stars.txt");
    table.precision(17);
    for (const auto& s : truth["stars"]) {
      if (!s["on_detector"].get<bool>() || !s["rendered"].get<bool>()) continue;
      table << s["x_px"].get<double>() << ' ' << s["y_px"].get<double>() << ' '
            << s["catalog_ra_deg"].get<double>() << ' ' << s["catalog_dec_deg"].get<double>()
            << '\n';
      pixels.push_back({s["x_px"].get<double>(), s["y_px"].get<double>()});
    }
  }
  ASSERT_GT(pixels.size(), 30u);
  ChildProcess py(
      {"/usr/bin/python3",
       std::string(STARTRACK_SOURCE_DIR) + "/tests/integration/solve/check_wcs_astropy.py",
       j["wcs"].get<std::string>(), (dir / "stars.txt").string()},
      {}, dir / "astropy");
  ASSERT_EQ(py.wait(60s).value_or(-1), 0) << py.stderr_text();
  const nlohmann::json a = nlohmann::json::parse(py.stdout_text());
  EXPECT_TRUE(a["sip"].get<bool>());
  std::vector<double> errors;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    errors.push_back(std::hypot(a["x_px"][i].get<double>() - pixels[i][0],
                                a["y_px"][i].get<double>() - pixels[i][1]));
  }
  std::sort(errors.begin(), errors.end());
  const double median = errors[errors.size() / 2];
  const double p90 = errors[errors.size() * 9 / 10];
  std::printf(
      "%zu stars: catalog place -> pixel through the written WCS: median %.3f px, "
      "90%% %.3f px, max %.3f px\n",
      errors.size(), median, p90, errors.back());
  EXPECT_LT(median, 0.1);
  EXPECT_LT(p90, 0.2);

  // Uncalibrated (the pinhole: TAN) with --wcs-dir, on the same field through a stronger lens
  // (k1 = -0.6: 6.6 px at the corners, 23" RMS left in the TAN): SIP fitted to the matched
  // stars takes it out. The JSON states the order chosen and why, with the RMS before (TAN)
  // and after; astropy maps the catalog places through the written header to the true pixels
  // within the centroid noise, where the TAN leaves 0.66 px RMS.
  {
    std::ifstream in(std::string(STARTRACK_SOURCE_DIR) + "/config/sensors/wide-10deg.yaml");
    std::string yaml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto at = yaml.find("k1: -0.05");
    ASSERT_NE(at, std::string::npos);
    yaml.replace(at, 9, "k1: -0.6");
    std::ofstream(dir / "strong-lens.yaml") << yaml;
  }
  ChildProcess sim2(
      {STARTRACK_BIN, "simulate", "--sensor", (dir / "strong-lens.yaml").string(), "--out",
       (dir / "strong").string(), "--ra", "83.8", "--dec", "-5.4", "--roll", "30", "--time", utc,
       "--seed", "7", "--catalog", std::string(STARTRACK_STATE_DIR) + "/catalog.stcat", "--no-png"},
      {}, dir / "simulate-strong");
  ASSERT_EQ(sim2.wait(60s).value_or(-1), 0) << sim2.stderr_text();
  ChildProcess uncal({STARTRACK_BIN, "solve", (dir / "strong" / "frame_0000.fits").string(), "--db",
                      std::string(STARTRACK_STATE_DIR) + "/wide-10deg.stpdb", "--wcs-dir",
                      (dir / "wcs-uncalibrated").string(), "--json"},
                     {}, dir / "solve-uncalibrated");
  ASSERT_EQ(uncal.wait(60s).value_or(-1), 0) << uncal.stderr_text();
  const nlohmann::json u = nlohmann::json::parse(uncal.stdout_text());
  ASSERT_TRUE(u.value("solved", false)) << u.dump();
  ASSERT_TRUE(u.contains("wcs_sip")) << u.dump();
  const nlohmann::json& sip = u["wcs_sip"];
  std::printf("uncalibrated, k1 = -0.6: wcs_sip %s\n", sip.dump().c_str());
  ASSERT_TRUE(sip["order"].is_number_integer()) << sip.dump();
  EXPECT_EQ(u.value("wcs_type", ""), "TAN-SIP");
  EXPECT_FALSE(u.contains("wcs_max_error_px"));  // no model to compare with
  EXPECT_EQ(sip["stars"].get<int>(), u["matched"].get<int>());
  // Before: the TAN is the pinhole the solution was fitted with.
  EXPECT_NEAR(sip["tan_rms_arcsec"].get<double>(), u["residual_rms_arcsec"].get<double>(),
              0.05 * u["residual_rms_arcsec"].get<double>());
  EXPECT_LT(sip["held_out_rms_arcsec"].get<double>(), 0.95 * sip["tan_rms_arcsec"].get<double>());
  EXPECT_LE(sip["rms_arcsec"].get<double>(), sip["held_out_rms_arcsec"].get<double>());
  EXPECT_NE(sip["reason"].get<std::string>().find("sip order"), std::string::npos);
  nlohmann::json strong;
  std::ifstream(dir / "strong" / "frame_0000.truth.json") >> strong;
  std::vector<std::array<double, 2>> strong_px;
  {
    std::ofstream table(dir / "strong-stars.txt");
    table.precision(17);
    for (const auto& s : strong["stars"]) {
      if (!s["on_detector"].get<bool>() || !s["rendered"].get<bool>()) continue;
      table << s["x_px"].get<double>() << ' ' << s["y_px"].get<double>() << ' '
            << s["catalog_ra_deg"].get<double>() << ' ' << s["catalog_dec_deg"].get<double>()
            << '\n';
      strong_px.push_back({s["x_px"].get<double>(), s["y_px"].get<double>()});
    }
  }
  ChildProcess upy(
      {"/usr/bin/python3",
       std::string(STARTRACK_SOURCE_DIR) + "/tests/integration/solve/check_wcs_astropy.py",
       u["wcs"].get<std::string>(), (dir / "strong-stars.txt").string()},
      {}, dir / "astropy-uncalibrated");
  ASSERT_EQ(upy.wait(60s).value_or(-1), 0) << upy.stderr_text();
  const nlohmann::json ua = nlohmann::json::parse(upy.stdout_text());
  EXPECT_TRUE(ua["sip"].get<bool>());
  std::vector<double> uerrors;
  for (std::size_t i = 0; i < strong_px.size(); ++i) {
    uerrors.push_back(std::hypot(ua["x_px"][i].get<double>() - strong_px[i][0],
                                 ua["y_px"][i].get<double>() - strong_px[i][1]));
  }
  std::sort(uerrors.begin(), uerrors.end());
  const double umedian = uerrors[uerrors.size() / 2];
  // 35.2"/px: the TAN's RMS in px, and what the star fit's held-out RMS allows.
  const double px_arcsec = 10.0 * 3600.0 / 1024.0;
  std::printf(
      "uncalibrated TAN-SIP, %zu stars: catalog place -> pixel median %.3f px, 90%% %.3f px "
      "(TAN rms %.3f px)\n",
      uerrors.size(), umedian, uerrors[uerrors.size() * 9 / 10],
      sip["tan_rms_arcsec"].get<double>() / px_arcsec);
  EXPECT_LT(umedian, 2.0 * sip["held_out_rms_arcsec"].get<double>() / px_arcsec);
  EXPECT_LT(umedian, 0.25 * sip["tan_rms_arcsec"].get<double>() / px_arcsec);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace startrack
