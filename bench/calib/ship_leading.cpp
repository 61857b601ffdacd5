// ship_leading: the leading calibration of a head on a ship underway against its INS (issue 15,
// docs/calibration.md "Leading mode").
//
//   ship   at the seed's site, heading 30 deg, roll +-10 deg (9 s), pitch +-3 deg (7 s), two
//          turns of 90 deg (60 s each, raised-cosine rate) at 1/3 and 2/3 of the run
//          (core/sim/sky_sequence ship profile);
//   INS    50 Hz, 0.01 deg roll/pitch and 0.05 deg heading white noise, 20 ms latency (its
//          stamps are late by 20 ms), no bias (core/sim/ins_stream), smoothed to each frame's
//          mid-exposure over +-0.25 s on the rotation group (the calibration's base reference,
//          core/attitude/base_attitude_series smoothed_at; --smooth-s 0: interpolated);
//   head   the seed's 2 deg sensor (~20 stars at V 4.7 on the synthetic sky, 0.05 px centroid
//          noise, distortion) mounted at boresight elevation 60, azimuth 135, rotated 37 deg
//          about the boresight (configured), plus an unknown installation error of
//          (6', -5', 8') about the head's x, y, z (the true model's rx, ry, rz).
//
// MEASURED STARS = the simulator's exact truth positions plus Gaussian centroid noise (no
// rendering or identification: `integration_calibrate_ship_images` covers those). The frames'
// base attitudes are the INS's; the fit is the one leading calibration path
// (calib::run_calibration) with the mounting bootstrap and, by default, the time offset.
//
// Reported: the boresight (tilt) error and the rotation about the boresight against the
// truth, with the fit's 1-sigma (frame-clustered when the INS noise dominates), and the
// fitted latency.
//
// Usage: ship_leading [--frames N] [--rate HZ] [--seed S] [--no-time-offset]
//                     [--noise-scale X (times the INS noise above)] [--latency-ms MS]
//                     [--smooth-s S (the base reference's half window, s; 0 = interpolated)]
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "core/astro/posix_time.hpp"
#include "core/attitude/base_attitude_series.hpp"
#include "core/attitude/frames.hpp"
#include "core/attitude/mounting.hpp"
#include "core/calib/calibration_run.hpp"
#include "core/calib/multi_frame_fit.hpp"
#include "core/calib/validation.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/sim/ins_stream.hpp"
#include "core/sim/sky_sequence.hpp"
#include "core/sim/synthetic_sky.hpp"
#include "tests/accuracy/calib/seed_scenario.hpp"
#include "tests/accuracy/calib/ship_scenario.hpp"

using namespace startrack;

namespace {

struct Args {
  int frames = 3000;
  double rate_hz = 5.0;
  std::uint64_t seed = 1;
  bool time_offset = true;
  double noise_scale = 1.0;  // times the INS noise of the issue (0.01/0.05 deg)
  double latency_s = 0.020;
  double half_window_s = attitude::kCalibrationHalfWindowS;  // 0 = plain interpolation
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    const auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw InputError(k + " needs a value");
      return argv[++i];
    };
    if (k == "--frames") {
      a.frames = std::stoi(next());
    } else if (k == "--rate") {
      a.rate_hz = std::stod(next());
    } else if (k == "--seed") {
      a.seed = std::stoull(next());
    } else if (k == "--noise-scale") {
      a.noise_scale = std::stod(next());
    } else if (k == "--latency-ms") {
      a.latency_s = 1e-3 * std::stod(next());
    } else if (k == "--smooth-s") {
      a.half_window_s = std::stod(next());
    } else if (k == "--no-time-offset") {
      a.time_offset = false;
    } else {
      throw InputError(
          "unknown option " + k +
          " (--frames N, --rate HZ, --seed S, --no-time-offset, --noise-scale X, --latency-ms MS, "
          "--smooth-s S)");
    }
  }
  if (a.frames < 20 || !(a.rate_hz > 0.0 && a.rate_hz <= 50.0)) {
    throw InputError("--frames must be >= 20 and --rate in (0, 50] Hz");
  }
  return a;
}

}  // namespace

int main(int argc, char** argv) try {
  const Args args = parse(argc, argv);
  const double duration_s = args.frames / args.rate_hz;

  calib::seed::ShipSpec ship;
  ship.frames = args.frames;
  ship.rate_hz = args.rate_hz;
  ship.seed = args.seed;
  ship.noise_scale = args.noise_scale;
  ship.latency_s = args.latency_s;
  ship.half_window_s = args.half_window_s;
  const calib::seed::ShipScenario scenario = calib::seed::ship_scenario(ship);
  const sim::SensorDescription& sensor = scenario.sensor;
  const Eigen::Matrix3d& mounting = scenario.mounting;
  const std::vector<calib::CalibrationFrame>& frames = scenario.frames;
  const double largest_rate = scenario.largest_rate_rad_s;

  calib::CalibrationRunOptions o;
  o.fit.mode = calib::CalibrationMode::kLeading;
  o.fit.initial = calib::seed::design_model(sensor, 0.0);
  o.fit.base_from_head = mounting;
  o.fit.estimate_time_offset = args.time_offset;
  o.fit.max_rejection_rounds = 2;
  const calib::CalibrationRun run = calib::run_calibration(frames, o);
  const calib::MultiFrameResult& fit = run.fit;

  // The truth against the fit: the gauge-free installation angles (validation.hpp, the
  // definition the fit's 1-sigma below is propagated for): the centre ray's displacement
  // (tilt) and the detector +x axis AT the centre ray turned about it (rotation about the
  // boresight). Both models map into the head frame of the one configured mounting (kept:
  // checked). The rotation must not be read from a point off the centre against the TRUE
  // boresight: a tilt t then shows as a rotation t / rho (rho = the point's angle from the
  // centre; 400 px = 0.78 deg here: x73), which made a 2.7" tilt read as a 191" rotation.
  const calib::SensorModel truth = sensor.true_model();
  if (fit.mounting_replaced) throw InputError("the configured (true) mounting was replaced");
  const calib::InstallationAngles error = calib::installation_difference(fit.model, truth);
  const double tilt_arcsec = rad_to_arcsec(std::hypot(error.tilt_x_rad, error.tilt_y_rad));
  const double roll_arcsec = rad_to_arcsec(error.roll_rad);
  // The installation's 1-sigma (gauge-free centre-ray angles, calibration_run).
  double sigma_tilt_x = 0.0, sigma_tilt_y = 0.0, sigma_roll = 0.0;
  if (run.installation_vs_nominal) {
    sigma_tilt_x = rad_to_arcsec(run.installation_vs_nominal->sigma_rad(0));
    sigma_tilt_y = rad_to_arcsec(run.installation_vs_nominal->sigma_rad(1));
    sigma_roll = rad_to_arcsec(run.installation_vs_nominal->sigma_rad(2));
  }
  std::printf(
      "ship_leading: %zu frames (%.1f Hz, %.0f s), %d stars used, %d outliers, rms %.4f px\n",
      frames.size(), args.rate_hz, duration_s, fit.stars_used, fit.outliers_rejected, fit.rms_px);
  std::printf(
      "  INS 50 Hz, noise %.4f/%.4f/%.4f deg, latency %.1f ms; base reference %s %.2f s; largest "
      "base rate %.2f deg/s\n",
      0.01 * args.noise_scale, 0.01 * args.noise_scale, 0.05 * args.noise_scale,
      1e3 * args.latency_s, args.half_window_s > 0 ? "smoothed over +-" : "interpolated, window",
      args.half_window_s, rad_to_deg(largest_rate));
  std::printf("  mounting: configured kept: %s; frames imply %.4f deg from it\n",
              fit.mounting_replaced ? "no" : "yes", rad_to_deg(fit.mounting_discrepancy_rad));
  std::printf(
      "  tilt (boresight) error %.3f\" (x %.3f\", y %.3f\"; 1-sigma %.3f\", %.3f\"; target <= "
      "1\")\n",
      tilt_arcsec, rad_to_arcsec(error.tilt_x_rad), rad_to_arcsec(error.tilt_y_rad), sigma_tilt_x,
      sigma_tilt_y);
  std::printf(
      "  rotation about the boresight error %.3f\" (1-sigma %.3f\": %.2f sigma; target <= 3)\n",
      roll_arcsec, sigma_roll, sigma_roll > 0 ? std::fabs(roll_arcsec) / sigma_roll : 0.0);
  std::printf("  covariance: %s\n", fit.frame_clustered_covariance
                                        ? "frame-clustered (the INS noise dominates)"
                                        : "from the stars' sigmas");
  if (fit.time_offset_s) {
    std::printf("  time offset %.3f ms +- %.3f ms (truth %.1f ms; target within 2 ms)\n",
                1e3 * *fit.time_offset_s, 1e3 * fit.time_offset_sigma_s, 1e3 * args.latency_s);
  }
  std::printf("  solver: %d iterations, %s\n", fit.solver_iterations,
              fit.converged ? "converged" : "NOT converged");
  for (const std::string& w : fit.warnings) std::printf("  warning: %s\n", w.c_str());
  const bool ok = tilt_arcsec <= 1.0 &&
                  (sigma_roll <= 0 || std::fabs(roll_arcsec) <= 3 * sigma_roll) &&
                  (!fit.time_offset_s || std::fabs(*fit.time_offset_s - args.latency_s) <= 0.002);
  std::printf("  %s\n", ok ? "PASS" : "FAIL");
  return ok ? 0 : 1;
} catch (const std::exception& e) {
  std::fprintf(stderr, "ship_leading: %s\n", e.what());
  return 2;
}
