// Accuracy test of the calibration (issue 5's targets) on the seed's simulated experiment:
// core/sim truth positions of a synthetic sky + 0.1 px Gaussian centroid noise, leading mode,
// physical model, frames through the night of 2013-12-14 at E 121 23'40" N 38 31'20".
// (bench/calib/seed_experiment prints the full report; this test holds the targets.)
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "core/calib/multi_frame_fit.hpp"
#include "core/calib/single_frame_fit.hpp"
#include "core/calib/validation.hpp"
#include "core/common/units.hpp"
#include "core/sim/synthetic_sky.hpp"
#include "tests/accuracy/calib/seed_scenario.hpp"

namespace startrack::calib {
namespace {

constexpr double kSigmaPx = 0.1;

struct Experiment {
  sim::StarSource stars = sim::synthetic_sky({});
  astro::Site site = seed::seed_site();
  astro::Weather weather{1013.0, 0.0, 0.6, 0.55};
  std::mt19937_64 rng{7};
};

// ~20 stars per frame on the synthetic sky (uniform V from 4).
sim::SensorDescription seed_sensor(double design_tilt_rad) {
  return seed::seed_sensor(design_tilt_rad, 4.7);
}

CalibrationFrame make_frame(Experiment& e, const sim::SensorDescription& sensor, double hours,
                            const astro::Weather& fit_weather) {
  return seed::leading_frame(
      e.stars, sensor, {e.site, seed::seed_utc(hours), e.weather, fit_weather, kSigmaPx}, e.rng);
}

struct Outcome {
  MultiFrameResult fit;
  Table1Statistics oos;
  ModelError model_error;
  InstallationAngles install_error;
  Eigen::Matrix3d install_cov;
};

Outcome run(Experiment& e, double tilt_deg, bool refraction_in_fit, int frames) {
  const sim::SensorDescription sensor = seed_sensor(deg_to_rad(tilt_deg));
  const astro::Weather off{0.0, 0.0, 0.6, 0.55};
  std::vector<CalibrationFrame> train, test;
  for (int k = 0; k < frames; ++k) {
    auto f = make_frame(e, sensor, -3.0 + 12.0 * k / frames, refraction_in_fit ? e.weather : off);
    (k % 4 == 3 ? test : train).push_back(std::move(f));
  }
  MultiFrameOptions o;
  o.initial = seed::design_model(sensor, deg_to_rad(tilt_deg));
  Outcome r{fit_multi_frame(train, o), {}, {}, {}, Eigen::Matrix3d::Zero()};
  std::vector<StarComparison> c;
  for (const auto& f : test) {
    const auto cf = compare_frame(f, r.fit.model, Eigen::Matrix3d::Identity());
    c.insert(c.end(), cf.begin(), cf.end());
  }
  r.oos = table1_statistics(c);
  r.model_error = model_error_over_field(r.fit.model, sensor.true_model());
  r.install_error = installation_difference(r.fit.model, sensor.true_model());
  r.install_cov = installation_covariance(r.fit.model, r.fit.covariance);
  std::printf(
      "tilt %.0f deg, refraction in fit %d, %d frames: held-out total %.4f\" (%d stars), model "
      "error %.4f\" rms, installation error %+.4f\" %+.4f\" roll %+.4f\" (sigma %.4f\")\n",
      tilt_deg, refraction_in_fit ? 1 : 0, frames, r.oos.total_true_rms_arcsec, r.oos.count,
      r.model_error.rms_arcsec, rad_to_arcsec(r.install_error.tilt_x_rad),
      rad_to_arcsec(r.install_error.tilt_y_rad), rad_to_arcsec(r.install_error.roll_rad),
      rad_to_arcsec(std::sqrt(r.install_cov(2, 2))));
  return r;
}

// Noise floor per axis: 0.1 px x 7.03"/px; total over two axes sqrt(2) times that.
const double kFloorTotalArcsec = std::sqrt(2.0) * kSigmaPx * 206264.806 / 29332.6;

TEST(SeedExperiment, MultiFrameLeadingMeetsTheTargets) {
  Experiment e;
  const Outcome r = run(e, 0.0, true, 96);  // 72 fitted, 24 held out
  EXPECT_TRUE(r.fit.covariance_ok);
  // Out-of-sample total RMS within 10 % of the noise floor (issue 5 target).
  EXPECT_LT(r.oos.total_true_rms_arcsec, 1.10 * kFloorTotalArcsec);
  EXPECT_GT(r.oos.count, 200);
  // Model error <= 0.2" RMS over the field (target).
  EXPECT_LT(r.model_error.rms_arcsec, 0.2);
  // Installation tilts within 1" (target); roll within 3 sigma of its reported sigma.
  EXPECT_LT(std::fabs(rad_to_arcsec(r.install_error.tilt_x_rad)), 1.0);
  EXPECT_LT(std::fabs(rad_to_arcsec(r.install_error.tilt_y_rad)), 1.0);
  EXPECT_LT(std::fabs(r.install_error.roll_rad), 3.0 * std::sqrt(r.install_cov(2, 2)));
}

TEST(SeedExperiment, RefractionLeftOutOfTheFitShowsInTheInstallationOffZenith) {
  // At 30 deg zenith distance the mean refraction is ~ 58" tan 30 = 33" (1013 hPa, 0 C:
  // ~ 36"): a fit without it carries that into the tilt; with it, the tilt is within 1".
  Experiment e;
  const Outcome off = run(e, 30.0, false, 32);
  const Outcome on = run(e, 30.0, true, 32);
  const double tilt_off =
      rad_to_arcsec(std::hypot(off.install_error.tilt_x_rad, off.install_error.tilt_y_rad));
  const double tilt_on =
      rad_to_arcsec(std::hypot(on.install_error.tilt_x_rad, on.install_error.tilt_y_rad));
  EXPECT_GT(tilt_off, 25.0);
  EXPECT_LT(tilt_off, 45.0);
  EXPECT_LT(tilt_on, 1.0);
  EXPECT_LT(on.model_error.rms_arcsec, 0.2);
}

TEST(SeedExperiment, SingleFramePoly14InSampleUnderstatesTheError) {
  // The seed's path: one frame, poly14 leading fit; in-sample (14 parameters on ~20 stars)
  // must score better than leave-one-out on the same stars.
  Experiment e;
  const sim::SensorDescription sensor = seed_sensor(0.0);
  const CalibrationFrame f = make_frame(e, sensor, 0.0, e.weather);
  ASSERT_GE(f.stars.size(), 12u);
  const auto fit = leading_single_frame_fit(f, sensor.nominal_geometry(), SensorModelType::kPoly14);
  const auto in = table1_statistics(compare_frame(f, fit.model, Eigen::Matrix3d::Identity()));
  std::vector<StarComparison> loo;
  for (std::size_t h = 0; h < f.stars.size(); ++h) {
    std::vector<std::size_t> use;
    for (std::size_t k = 0; k < f.stars.size(); ++k) {
      if (k != h) use.push_back(k);
    }
    const auto fh =
        leading_single_frame_fit(f, sensor.nominal_geometry(), SensorModelType::kPoly14, use);
    const std::vector<std::size_t> one = {h};
    const auto c = compare_frame(f, fh.model, Eigen::Matrix3d::Identity(), one);
    loo.insert(loo.end(), c.begin(), c.end());
  }
  EXPECT_LT(in.total_true_rms_arcsec, table1_statistics(loo).total_true_rms_arcsec);
}

}  // namespace
}  // namespace startrack::calib
