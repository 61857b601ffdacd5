// Unit tests of the calibration run (core/calib/calibration_run): the split, the record's
// one set of statistics keys, the creation-time format, and calibration files written with
// either former key set (the CLI's and the daemon's) still read.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "core/calib/calibration_file.hpp"
#include "core/calib/calibration_run.hpp"
#include "core/calib/validation.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/sim/synthetic_sky.hpp"
#include "tests/accuracy/calib/seed_scenario.hpp"
#include "tests/accuracy/calib/ship_scenario.hpp"

namespace startrack::calib {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("startrack_calrun_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(CalibrationRun, HoldOutEveryNth) {
  EXPECT_FALSE(is_held_out(0, 0));
  EXPECT_FALSE(is_held_out(5, 1));
  EXPECT_FALSE(is_held_out(2, 4));
  EXPECT_TRUE(is_held_out(3, 4));
  EXPECT_TRUE(is_held_out(7, 4));
  EXPECT_TRUE(is_held_out(1, 2));
}

TEST(CalibrationRun, CreatedTimeHasOneFormat) {
  // 2026-12-21T23:14:05.123Z = 1797894845.123 s after the POSIX epoch.
  const std::chrono::system_clock::time_point t{std::chrono::milliseconds(1797894845123LL)};
  EXPECT_EQ(format_created_utc(t), "2026-12-21T23:14:05.123Z");
  const std::chrono::system_clock::time_point whole{std::chrono::seconds(1797894845LL)};
  EXPECT_EQ(format_created_utc(whole), "2026-12-21T23:14:05.000Z");
}

// A leading run on the seed's simulated frames: the record carries the one key set, and the
// split, in- and out-of-sample statistics are the run's.
TEST(CalibrationRun, LeadingRunRecordsOneKeySet) {
  const sim::SensorDescription sensor = seed::seed_sensor(0.0, 4.7);
  const sim::StarSource stars = sim::synthetic_sky({});
  std::mt19937_64 rng(3);
  std::vector<CalibrationFrame> frames;
  for (int k = 0; k < 12; ++k) {
    seed::LeadingFrameSpec spec;
    spec.site = seed::seed_site();
    spec.utc = seed::seed_utc(-3.0 + 0.1 * k);
    spec.sigma_px = 0.05;
    spec.name = "frame " + std::to_string(k);
    frames.push_back(seed::leading_frame(stars, sensor, spec, rng));
  }
  CalibrationRunOptions o;
  o.fit.mode = CalibrationMode::kLeading;
  o.fit.initial = seed::design_model(sensor, 0.0);
  o.holdout_every = 4;
  o.before = o.fit.initial;
  const CalibrationRun run = run_calibration(frames, o);
  EXPECT_EQ(run.fitted, (std::vector<std::size_t>{0, 1, 2, 4, 5, 6, 8, 9, 10}));
  EXPECT_EQ(run.held_out, (std::vector<std::size_t>{3, 7, 11}));
  ASSERT_TRUE(run.out_of_sample && run.before_out_of_sample && run.installation_change &&
              run.installation_vs_nominal);
  // The held-out total RMS sits at the noise floor (sqrt 2 x 0.05 px x plate scale) within
  // 25 %, the design model's far above it.
  const double floor_arcsec = std::sqrt(2.0) * 0.05 * rad_to_arcsec(1.0 / sensor.focal_length_px());
  EXPECT_NEAR(run.out_of_sample->total_true_rms_arcsec, floor_arcsec, 0.25 * floor_arcsec);
  EXPECT_GT(run.before_out_of_sample->total_true_rms_arcsec, 10.0 * floor_arcsec);
  EXPECT_EQ(run.in_sample.count, run.fit.stars_used);

  const CalibrationRecord r =
      calibration_record(run, CalibrationMode::kLeading,
                         std::chrono::system_clock::time_point{std::chrono::seconds(0)}, "test");
  EXPECT_EQ(r.created_utc, "1970-01-01T00:00:00.000Z");
  EXPECT_EQ(r.mode, "leading");
  for (const char* key : {"in_sample", "out_of_sample", "before_out_of_sample"}) {
    const nlohmann::json& t = r.statistics.at(key);
    for (const char* k : {"label", "count", "ra", "dec", "ra_cosdec", "angle", "total_sigma_arcsec",
                          "total_true_rms_arcsec"}) {
      EXPECT_TRUE(t.contains(k)) << key << "." << k;
    }
    EXPECT_TRUE(t.at("ra").contains("largest_abs_arcsec")) << key;
    EXPECT_FALSE(t.contains("stars")) << key;
    EXPECT_FALSE(t.contains("total_sigma_arcsec_eq10")) << key;
  }
  for (const char* key :
       {"installation_change_arcsec", "installation_vs_nominal_arcsec", "rms_px", "stars_used",
        "outliers_rejected", "chi_square", "degrees_of_freedom", "covariance_ok"}) {
    EXPECT_TRUE(r.statistics.contains(key)) << key;
  }
  const Table1Statistics back =
      table1_statistics_from_json(r.statistics.at("out_of_sample"), "the record");
  EXPECT_EQ(back.count, run.out_of_sample->count);
  EXPECT_EQ(back.total_true_rms_arcsec, run.out_of_sample->total_true_rms_arcsec);
  EXPECT_EQ(back.angle.rms_arcsec, run.out_of_sample->angle.rms_arcsec);
}

// A calibration file as each writer wrote it before the key sets were unified.
CalibrationRecord record_with(const nlohmann::json& out_of_sample) {
  const NominalGeometry g{1024, 1024, 2933.0};
  CalibrationRecord r;
  r.created_utc = "2026-12-01T10:00:00Z";
  r.software_version = "0.9";
  r.mode = "leading";
  r.model = SensorModel::nominal(SensorModelType::kPhysical, g);
  r.param_free.assign(r.model.params().size(), true);
  r.covariance = Eigen::MatrixXd::Identity(static_cast<Eigen::Index>(r.model.params().size()),
                                           static_cast<Eigen::Index>(r.model.params().size())) *
                 1e-8;
  r.statistics = {{"out_of_sample", out_of_sample}, {"rms_px", 0.05}};
  finalize_record(r);
  return r;
}

// The ship scenario's leading calibration as the daemon asks it: from the design lens at the
// scenario's mounting, the INS time offset fitted, two rounds of outlier rejection.
CalibrationRunOptions ship_leading_options(const seed::ShipScenario& ship) {
  CalibrationRunOptions o;
  o.fit.mode = CalibrationMode::kLeading;
  o.fit.initial = seed::design_model(ship.sensor, 0.0);
  o.fit.base_from_head = ship.mounting;
  o.fit.estimate_time_offset = true;
  o.fit.max_rejection_rounds = 2;
  return o;
}

// The ship scenario (tests/accuracy/calib/ship_scenario.hpp: the motion, INS noise and
// 20 ms latency, a head mounted 60/135/37 deg) through the one calibration path with the time
// offset fitted, short (300 frames at 5 Hz): the latency and the installation within 3 sigma
// of their own covariance. With the base references interpolated between the two nearest
// samples (half window 0) the rate is the difference of two noisy samples, correlated with the
// frame's own attitude error: the fitted offset came out 0.55 ms short at sigma ~0.1 ms here
// (5 sigma; 16 sigma with 3000 frames), so this test fails with the interpolated references.
TEST(CalibrationRun, ShipUnderwayTimeOffsetAndInstallationWithinTheirSigma) {
  seed::ShipSpec spec;
  spec.frames = 300;
  spec.seed = 4;
  const seed::ShipScenario ship = seed::ship_scenario(spec);
  CalibrationRunOptions o = ship_leading_options(ship);
  const CalibrationRun run = run_calibration(ship.frames, o);
  ASSERT_TRUE(run.fit.time_offset_s);
  ASSERT_TRUE(run.installation_vs_nominal);
  const double dt_error_s = *run.fit.time_offset_s - spec.latency_s;
  std::printf("time offset %.3f ms +- %.3f ms (truth 20 ms)\n", 1e3 * *run.fit.time_offset_s,
              1e3 * run.fit.time_offset_sigma_s);
  EXPECT_LT(std::abs(dt_error_s), 3.0 * run.fit.time_offset_sigma_s);
  const InstallationAngles e = installation_difference(run.fit.model, ship.sensor.true_model());
  const double error_rad[3] = {e.tilt_x_rad, e.tilt_y_rad, e.roll_rad};
  for (int k = 0; k < 3; ++k) {
    const double sigma = run.installation_vs_nominal->sigma_rad(k);
    std::printf("installation %d: error %.3f\" sigma %.3f\"\n", k, rad_to_arcsec(error_rad[k]),
                rad_to_arcsec(sigma));
    EXPECT_LT(std::abs(error_rad[k]), 3.0 * sigma) << k;
  }
}

// Held-out frames of the ship scenario scored through the INS: their RMS is the INS's noise
// (0.01 deg roll/pitch, 0.05 deg heading: tens of arcseconds), far above the daemon's
// default 5" bound, so that bound applies to what the stars alone measure (each held-out
// frame's attitude from its own stars: 0.05 px centroids at ~7"/px, ~0.5" total) and the
// INS's part to the chi-square against the predicted spread (false refusal 1e-3 by
// construction). A wrong installation (5' about the head's x: ~10 INS roll/pitch sigmas on
// every frame: refused by the chi-square) and a wrong lens (focal length +0.2 %: ~1 px = 7"
// at the field edge, >10 star sigmas: refused by the 5" bound on the stars alone).
TEST(CalibrationRun, HeldOutThroughANoisyInsJudgedAgainstItsSpread) {
  seed::ShipSpec spec;
  spec.frames = 300;
  spec.seed = 4;
  const seed::ShipScenario ship = seed::ship_scenario(spec);
  CalibrationRunOptions o = ship_leading_options(ship);
  o.holdout_every = 5;
  const CalibrationRun run = run_calibration(ship.frames, o);
  ASSERT_TRUE(run.out_of_sample);
  ASSERT_TRUE(run.out_of_sample_lens);
  ASSERT_TRUE(run.out_of_sample_consistency);
  const HeldOutConsistency& good = *run.out_of_sample_consistency;
  std::printf(
      "held out: %d frames, %d stars; through the INS %.2f\", own stars %.3f\"; "
      "chi-square %.1f / %d dof (bound %.1f), normalised RMS %.3f\n",
      good.frames, good.stars, run.out_of_sample->total_true_rms_arcsec,
      run.out_of_sample_lens->total_true_rms_arcsec, good.chi_square, good.degrees_of_freedom,
      good.chi_square_bound, good.normalised_rms);
  EXPECT_EQ(good.frames, static_cast<int>(run.held_out.size()));
  EXPECT_GT(run.out_of_sample->total_true_rms_arcsec, 5.0);  // the INS's noise
  EXPECT_LT(run.out_of_sample_lens->total_true_rms_arcsec, 1.5);
  EXPECT_TRUE(good.consistent());
  // The predicted spread is the spread: over ~3000 dof the normalised RMS of a right model is
  // 1 within ~1/sqrt(2 dof) = 0.013 (0.999 measured); +-0.1 leaves room for the fit's own part.
  EXPECT_NEAR(good.normalised_rms, 1.0, 0.1);
  // The 0.999 quantile of chi-square(100) is 149.45.
  EXPECT_NEAR(chi_square_quantile(100, 1e-3), 149.45, 0.5);

  std::vector<CalibrationFrame> held;
  for (std::size_t k : run.held_out) held.push_back(ship.frames[k]);
  held =
      frames_with_time_offset(frames_in_head(held, run.fit.base_from_head), *run.fit.time_offset_s);
  const SensorModel& m = run.fit.model;
  std::vector<double> p(m.params().begin(), m.params().end());
  p[9] += arcsec_to_rad(300.0);
  const SensorModel wrong_installation(m.type(), m.geometry(), p, "installation off 5'");
  const auto bad_i =
      held_out_consistency(held, wrong_installation, installation_rotation_covariance(run.fit));
  ASSERT_TRUE(bad_i);
  std::printf("installation 5' off: chi-square %.1f (bound %.1f)\n", bad_i->chi_square,
              bad_i->chi_square_bound);
  EXPECT_FALSE(bad_i->consistent());
  p.assign(m.params().begin(), m.params().end());
  p[0] *= 1.002;
  p[1] *= 1.002;
  const SensorModel wrong_lens(m.type(), m.geometry(), p, "focal length +0.2 %");
  const auto bad_l =
      held_out_consistency(held, wrong_lens, installation_rotation_covariance(run.fit));
  ASSERT_TRUE(bad_l);
  const double lens_rms = held_out_lens_statistics(held, wrong_lens).total_true_rms_arcsec;
  std::printf("lens +0.2 %%: chi-square %.1f (bound %.1f), own stars %.3f\"\n", bad_l->chi_square,
              bad_l->chi_square_bound, lens_rms);
  // The stars' own scatter absorbs the lens's error in the chi-square (star_noise_scale):
  // the arcsecond bound on the stars alone refuses it, above the daemon's default 5".
  EXPECT_GT(lens_rms, 5.0);
}

TEST(CalibrationRun, FilesOfBothFormerKeySetsAreRead) {
  const fs::path d = temp_dir("oldkeys");
  // `startrack calibrate` before: stars, largest_arcsec, total_sigma_arcsec_eq10, no angle.
  const nlohmann::json cli = {
      {"label", "out-of-sample (held-out frames)"},
      {"stars", 140},
      {"ra", {{"largest_arcsec", 2.5}, {"mean_abs_arcsec", 0.8}, {"rms_arcsec", 1.0}}},
      {"dec", {{"largest_arcsec", 2.0}, {"mean_abs_arcsec", 0.6}, {"rms_arcsec", 0.75}}},
      {"ra_cosdec", {{"largest_arcsec", 2.1}, {"mean_abs_arcsec", 0.7}, {"rms_arcsec", 0.8}}},
      {"total_sigma_arcsec_eq10", 1.25},
      {"total_true_rms_arcsec", 1.1}};
  // startrackd before: count, largest_abs_arcsec, angle, total_sigma_arcsec.
  const nlohmann::json daemon = {
      {"label", "out-of-sample (held-out frames)"},
      {"count", 96},
      {"ra", {{"largest_abs_arcsec", 1.5}, {"mean_abs_arcsec", 0.4}, {"rms_arcsec", 0.5}}},
      {"dec", {{"largest_abs_arcsec", 1.2}, {"mean_abs_arcsec", 0.3}, {"rms_arcsec", 0.4}}},
      {"ra_cosdec", {{"largest_abs_arcsec", 1.3}, {"mean_abs_arcsec", 0.35}, {"rms_arcsec", 0.45}}},
      {"angle", {{"largest_abs_arcsec", 1.9}, {"mean_abs_arcsec", 0.5}, {"rms_arcsec", 0.6}}},
      {"total_sigma_arcsec", 0.64},
      {"total_true_rms_arcsec", 0.6}};
  write_calibration_file(record_with(cli), d / "cli.json");
  write_calibration_file(record_with(daemon), d / "daemon.json");

  const CalibrationRecord rc = read_calibration_file(d / "cli.json");
  const Table1Statistics c = table1_statistics_from_json(rc.statistics.at("out_of_sample"), "cli");
  EXPECT_EQ(c.count, 140);
  EXPECT_EQ(c.ra.largest_abs_arcsec, 2.5);
  EXPECT_EQ(c.dec.rms_arcsec, 0.75);
  EXPECT_EQ(c.ra_cosdec.mean_abs_arcsec, 0.7);
  EXPECT_EQ(c.angle.rms_arcsec, 0.0);  // not in that key set
  EXPECT_EQ(c.total_sigma_arcsec, 1.25);
  EXPECT_EQ(c.total_true_rms_arcsec, 1.1);

  const CalibrationRecord rd = read_calibration_file(d / "daemon.json");
  const Table1Statistics m =
      table1_statistics_from_json(rd.statistics.at("out_of_sample"), "daemon");
  EXPECT_EQ(m.count, 96);
  EXPECT_EQ(m.ra.largest_abs_arcsec, 1.5);
  EXPECT_EQ(m.angle.largest_abs_arcsec, 1.9);
  EXPECT_EQ(m.total_sigma_arcsec, 0.64);
  EXPECT_EQ(m.total_true_rms_arcsec, 0.6);

  nlohmann::json broken = daemon;
  broken.erase("total_true_rms_arcsec");
  try {
    (void)table1_statistics_from_json(broken, "broken.json out_of_sample");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("total_true_rms_arcsec"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("broken.json"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

}  // namespace
}  // namespace startrack::calib
