// Remote leading calibration of a head on a ship underway against its INS (issue 15), real
// processes on loopback DDS (domain 51, this helper's own): startrackd on its sim source as a
// ship rolling +-10 deg (9 s) and pitching +-3 deg (7 s) with two 90 deg turns
// (source.sim motion.turns), the 10 deg head mounted at boresight elevation 60, azimuth 135,
// rotated 37 deg about the boresight (its sensor file's `mounting` renders it, the daemon's
// `mounting` configures it) with the sensor file's installation error on top; `startrack
// navsim` publishes the INS on startrack/BaseAttitude (it reads the daemon's source.sim
// section: the same motion and epoch) at 50 Hz with the noise (0.01 deg roll/pitch,
// 0.05 deg heading); `startrack calibrate --remote --mode leading` collects kFrames frames
// over DDS. The daemon smooths each collected frame's INS samples (base_attitude.
// calibration_half_window_s, 0.25 s) and fits; the applied installation is checked against
// the truth.
//
// Bounds, from the noise: a frame's smoothed reference keeps ~1.5 / sqrt(26) = 0.3 of a
// sample's noise: 11" roll/pitch, 54" heading. The heading's part projects on a 60-deg-
// elevation head as cos 60 = 0.5 of tilt (27") and sin 60 = 0.87 of rotation about the
// boresight (47"), the roll/pitch part adds ~11" to each; the stars (~30 a frame at 35"/px)
// pin a frame to ~1" of tilt, ~10" of rotation. Over the 30 fitted frames of kFrames = 40
// (every 4th is held out): ~29 / sqrt(30) = 5.3" per tilt axis and ~49 / sqrt(30) = 9" of
// rotation. The fit's reported sigma must lie within [0.4, 2] of
// that (it includes the INS's noise; an interpolated reference would be 3x), the error within
// 4 reported sigma (+ 0.5" for the model's other free parameters).
// The INS is 20 ms late (navsim --latency-ms 20) and the request asks for the time offset
// (`--time-offset`, CalibrationRequest estimate_time_offset). Its sigma, from the noise: a
// frame's reference error of ~50" (above) against the base's rate (roll +-10 deg in 9 s: up
// to 7 deg/s; the turns up to 22 deg/s; ~10 deg/s typical) is ~1.4 ms a frame, ~0.3 ms over
// the 30 fitted frames; the reported sigma must lie below 1 ms (the 2 ms with margin)
// and the latency within 4 of it (+ 0.2 ms for the first-order rate model).
// Acceptance is the daemon's default: the held-out frames are judged against the INS's stated
// spread (chi-square), the 5" bound applies to their stars alone (docs/calibration.md).
#include <signal.h>

#include <cstdio>
#include <fstream>

#include "adapters/sim_output/sensor_file.hpp"
#include "core/calib/calibration_file.hpp"
#include "core/calib/validation.hpp"
#include "tests/integration/daemon/daemon_test_support.hpp"

namespace startrack::testing {
namespace {

using namespace std::chrono_literals;

constexpr int kDomain = 51;
constexpr int kFrames = 40;

// The wide-10deg sensor (the wide_database fixture identifies it), mounted as the head.
std::filesystem::path write_mounted_sensor(const std::filesystem::path& dir) {
  std::ifstream in(std::filesystem::path(STARTRACK_SOURCE_DIR) / "config/sensors/wide-10deg.yaml");
  std::ofstream out(dir / "sensor.yaml");
  out << in.rdbuf()
      << "\nmounting:\n  boresight_elevation_deg: 60\n  boresight_azimuth_deg: 135\n"
         "  rotation_deg: 37\n";
  return dir / "sensor.yaml";
}

TEST(DaemonRemoteShipCalibration, InstallationUnderwayAgainstANoisyIns) {
  const auto dir = scratch_dir("remote-ship");
  DaemonConfig config;
  config.sensor_id = "it-remote-ship";
  config.sensor_file = write_mounted_sensor(dir).string();
  // The motion (the profile's flow map carries the ship's parameters and turns).
  config.profile =
      "ship, heading_deg: 30.0, roll_amplitude_deg: 10.0, roll_period_s: 9.0, "
      "pitch_amplitude_deg: 3.0, pitch_period_s: 7.0, turns: [{start_s: 4.0, duration_s: 8.0, "
      "heading_change_deg: 90.0}, {start_s: 14.0, duration_s: 8.0, heading_change_deg: 90.0}]";
  config.model_params = "{}";  // the nominal model: the installation error is to be found
  config.extra = "dds: {domain_id: " + std::to_string(kDomain) +
                 "}\n"
                 "base_attitude: {from_dds: true, max_span_s: 30.0}\n"
                 "mounting: {boresight_elevation_deg: 60, boresight_azimuth_deg: 135, "
                 "rotation_deg: 37}\n";
  const auto config_file = write_config(dir, config);

  ChildProcess navsim(
      {NAVSIM_BIN, "navsim", "--config", config_file.string(), "--domain", std::to_string(kDomain),
       "--rate-hz", "50", "--roll-pitch-noise-deg", "0.01", "--heading-noise-deg", "0.05",
       "--latency-ms", "20", "--lead-s", "0.3", "--seed", "5"},
      loopback_env(), dir / "navsim");
  ChildProcess daemon(daemon_argv(config_file), loopback_env(), dir / "startrackd");
  ChildProcess remote({STARTRACK_BIN,     "calibrate",
                       "--remote",        "--sensor-id",
                       config.sensor_id,  "--mode",
                       "leading",         "--model",
                       "physical",        "--time-offset",
                       "--frames",        std::to_string(kFrames),
                       "--requester",     "integration-test",
                       "--domain",        std::to_string(kDomain),
                       "--match-timeout", "30",
                       "--timeout",       "50"},
                      loopback_env(), dir / "calibrate-remote");
  const auto remote_code = remote.wait(55s);
  ASSERT_TRUE(remote_code.has_value()) << "calibrate --remote did not finish";
  EXPECT_EQ(*remote_code, 0) << remote.stdout_text() << remote.stderr_text()
                             << daemon.stderr_text();
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(10s).value_or(-1), 0) << daemon.stderr_text();
  navsim.signal(SIGTERM);

  const auto current = dir / "calibrations" / "current.json";
  ASSERT_TRUE(std::filesystem::exists(current)) << "no calibration applied\n"
                                                << daemon.stderr_text();
  const calib::CalibrationRecord record = calib::read_calibration_file(current);
  const sim::SensorDescription sensor = sim_output::load_sensor_description(dir / "sensor.yaml");
  const calib::InstallationAngles d =
      calib::installation_difference(record.model, sensor.true_model());
  const Eigen::Matrix3d cov = calib::installation_covariance(record.model, record.covariance);
  const double error_arcsec[3] = {rad_to_arcsec(d.tilt_x_rad), rad_to_arcsec(d.tilt_y_rad),
                                  rad_to_arcsec(d.roll_rad)};
  const double expected_sigma_arcsec[3] = {5.3, 5.3, 9.0};
  const char* names[3] = {"tilt_x", "tilt_y", "roll"};
  for (int k = 0; k < 3; ++k) {
    const double sigma_arcsec = rad_to_arcsec(std::sqrt(cov(k, k)));
    std::printf("installation %s: %.3f\" from the truth, sigma %.3f\" (%.1f sigma)\n", names[k],
                error_arcsec[k], sigma_arcsec, error_arcsec[k] / sigma_arcsec);
    EXPECT_LE(std::abs(error_arcsec[k]), 4.0 * sigma_arcsec + 0.5) << names[k];
    EXPECT_GE(sigma_arcsec, 0.4 * expected_sigma_arcsec[k]) << names[k];
    EXPECT_LE(sigma_arcsec, 2.0 * expected_sigma_arcsec[k]) << names[k];
  }
  ASSERT_TRUE(record.statistics.contains("time_offset_ms")) << record.statistics.dump();
  const double dt_ms = record.statistics.at("time_offset_ms").at("value").get<double>();
  const double dt_sigma_ms = record.statistics.at("time_offset_ms").at("sigma").get<double>();
  std::printf("time offset %.3f ms +- %.3f ms (truth 20 ms)\n", dt_ms, dt_sigma_ms);
  EXPECT_GT(dt_sigma_ms, 0.0);
  EXPECT_LE(dt_sigma_ms, 1.0);
  EXPECT_LE(std::abs(dt_ms - 20.0), 4.0 * dt_sigma_ms + 0.2);
  EXPECT_TRUE(record.provenance.at("estimate_time_offset").get<bool>());
  // Accepted with the default bounds: the consistency with the INS and the stars' own RMS.
  const nlohmann::json& c = record.statistics.at("out_of_sample_consistency");
  std::printf(
      "held out: chi-square %.1f / %d dof (bound %.1f); RMS through the INS %.2f\", "
      "own stars %.2f\"\n",
      c.at("chi_square").get<double>(), c.at("degrees_of_freedom").get<int>(),
      c.at("chi_square_bound").get<double>(),
      record.statistics.at("out_of_sample").at("total_true_rms_arcsec").get<double>(),
      record.statistics.at("out_of_sample_lens").at("total_true_rms_arcsec").get<double>());
  EXPECT_LE(c.at("chi_square").get<double>(), c.at("chi_square_bound").get<double>());
  EXPECT_GE(record.provenance.at("frames").size(), static_cast<std::size_t>(kFrames));
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
}

}  // namespace
}  // namespace startrack::testing
