// core/solve: a rendered frame (core/sim, exact truth) through extraction, identification and
// the attitude through the sensor model. Tolerances come from the solver's own covariance
// (the noise floor): the error against truth must be a plausible draw from it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include "core/astro/places.hpp"
#include "core/astro/time_scales.hpp"
#include "core/attitude/mounting.hpp"
#include "core/attitude/wahba.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/image/image_view.hpp"
#include "core/sim/sky_scene.hpp"
#include "core/sim/synthetic_sky.hpp"
#include "core/solve/frame_solver.hpp"

#include "core/image/opencv_interop.hpp"
#include "tests/unit/solve/solve_test_support.hpp"

namespace startrack::solve {
namespace {

using testing::database;
using testing::render;
using testing::RenderedFrame;
using testing::wide_sensor;

FrameConditions conditions_of(const sim::SceneTruth& truth) {
  FrameConditions c;
  c.time = astro::time_scales_from_utc(*truth.utc, truth.dut1_s, "test");
  return c;
}

// Mahalanobis distance squared of the attitude error under the published covariance.
double error_chi_square(const FrameSolution& s, const Eigen::Matrix3d& truth_base_from_icrs) {
  const Eigen::Vector3d e = attitude::attitude_error_rad(s.base_from_icrs, truth_base_from_icrs);
  return e.dot(s.covariance_rad2.inverse() * e);
}

TEST(FrameSolver, TrueModelGivesTheTrueAttitudeWithinItsCovariance) {
  const sim::SensorDescription sensor = wide_sensor();
  const calib::SensorModel model = sensor.true_model();
  FrameSolver solver(database(), {});
  int checked = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const RenderedFrame f =
        render(37.0 * static_cast<double>(seed), -60.0 + 20.0 * static_cast<double>(seed),
               15.0 * static_cast<double>(seed), seed);
    const FrameSolution s =
        solver.solve(image::view_of(f.pixels), 16, model, conditions_of(f.truth));
    ASSERT_EQ(s.status, SolveStatus::kValid) << "seed " << seed << ": " << s.reason;
    EXPECT_TRUE(s.true_attitude);
    EXPECT_GE(s.matched.size(), 8u);
    // Chi-square with 3 degrees of freedom: 16.3 is its 99.9% point.
    EXPECT_LT(error_chi_square(s, f.truth.base_from_icrs), 16.3) << "seed " << seed;
    // The noise floor of a 35"/px sensor with ~0.05-0.1 px centroids and tens of stars.
    EXPECT_LT(rad_to_arcsec(s.sigma_cross_boresight_rad), 3.0);
    EXPECT_GT(rad_to_arcsec(s.sigma_cross_boresight_rad), 0.05);
    EXPECT_LT(frames::angle_between_rad(s.base_from_icrs.row(2).transpose(),
                                        f.truth.base_from_icrs.row(2).transpose()),
              arcsec_to_rad(5.0));
    ++checked;
  }
  EXPECT_EQ(checked, 6);
}

// A head mounted at boresight elevation 60, azimuth 135, rotated 37 deg about the boresight:
// the model gives head directions, the configured mounting turns them into the base, so the
// solved attitude is the BASE's (within its covariance); without it, the head's.
TEST(FrameSolver, MountedHeadGivesTheBaseAttitudeThroughItsMounting) {
  sim::SensorDescription sensor = wide_sensor();
  sensor.base_from_head = frames::base_from_head_of(
      {deg_to_rad(60.0), deg_to_rad(135.0), deg_to_rad(37.0)}, "test mounting");
  const calib::SensorModel model = sensor.true_model();
  sim::SceneSpec spec;
  sim::IcrsPointing pointing;
  pointing.sky = {deg_to_rad(80.0), deg_to_rad(-20.0), deg_to_rad(10.0)};
  pointing.utc = astro::utc_from_calendar(2026, 12, 13, 20, 0, 0.0, "test");
  spec.pointing = pointing;
  spec.seed = 5;
  const sim::SceneTruth truth = sim::compute_scene(sensor, spec, testing::sky());
  const image::Image pixels = sim::render_scene(sensor, truth);
  SolverOptions options;
  options.base_from_head = sensor.base_from_head;
  const FrameSolution s = FrameSolver(database(), options)
                              .solve(image::view_of(pixels), 16, model, conditions_of(truth));
  ASSERT_EQ(s.status, SolveStatus::kValid) << s.reason;
  EXPECT_LT(error_chi_square(s, truth.base_from_icrs), 16.3);  // 99.9% of chi-square(3)
  const FrameSolution head =
      FrameSolver(database(), {}).solve(image::view_of(pixels), 16, model, conditions_of(truth));
  ASSERT_EQ(head.status, SolveStatus::kValid) << head.reason;
  EXPECT_LT(error_chi_square(head, sensor.base_from_head.transpose() * truth.base_from_icrs), 16.3);
}

TEST(FrameSolver, NominalModelOfADistortedTiltedLensIsBiasedAndDegraded) {
  const sim::SensorDescription sensor = wide_sensor();
  const calib::SensorModel nominal =
      calib::SensorModel::nominal(calib::SensorModelType::kPhysical, sensor.nominal_geometry());
  FrameSolver solver(database(), {});
  const RenderedFrame f = render(120.0, 30.0, 40.0, 11);
  const FrameSolution s =
      solver.solve(image::view_of(f.pixels), 16, nominal, conditions_of(f.truth));
  ASSERT_TRUE(s.status == SolveStatus::kDegraded || s.status == SolveStatus::kValid) << s.reason;
  // The 60"/30" mounting tilts and the 1.5/2.5 px principal-point offset (together tens of
  // arcsec, partly cancelling) are invisible to the residuals but bias the attitude far
  // beyond its noise floor (< 3").
  const Eigen::Vector3d e = attitude::attitude_error_rad(s.base_from_icrs, f.truth.base_from_icrs);
  EXPECT_GT(rad_to_arcsec(std::hypot(e.x(), e.y())), 20.0);
  // k1 = -0.05 moves corner stars by ~0.6 px against ~0.05 px centroids.
  EXPECT_EQ(s.status, SolveStatus::kDegraded) << "residual " << s.residual_rms_arcsec << "\"";
  EXPECT_FALSE(s.reason.empty());
}

TEST(FrameSolver, TrackingFromThePreviousFrame) {
  const calib::SensorModel model = wide_sensor().true_model();
  FrameSolver solver(database(), {});
  const RenderedFrame a = render(200.0, 10.0, 0.0, 21);
  const RenderedFrame b = render(200.05, 10.03, 0.02, 22);
  const FrameSolution sa =
      solver.solve(image::view_of(a.pixels), 16, model, conditions_of(a.truth));
  ASSERT_EQ(sa.status, SolveStatus::kValid) << sa.reason;
  EXPECT_EQ(sa.mode, SolveMode::kLostInSpace);
  const FrameSolution sb =
      solver.solve(image::view_of(b.pixels), 16, model, conditions_of(b.truth), &sa);
  ASSERT_EQ(sb.status, SolveStatus::kValid) << sb.reason;
  EXPECT_EQ(sb.mode, SolveMode::kTracking);
  EXPECT_LT(error_chi_square(sb, b.truth.base_from_icrs), 16.3);
}

// A base pitched 30 deg at a site, imaged through 1013 hPa of air: the stars sit about 33"
// (refraction, A tan z) nearer the zenith than in vacuum. Given the weather, the solver's
// yaw/pitch/roll (against observed places) are the truth within their sigma; without it, the
// pitch is off by the refraction, far beyond the sigma.
TEST(FrameSolver, BaseAnglesRemoveRefractionWhenTheWeatherIsGiven) {
  const sim::SensorDescription sensor = wide_sensor();
  const calib::SensorModel model = sensor.true_model();
  sim::SitePointing pointing;
  pointing.site = astro::make_site_deg(121.3944, 38.5222, 50.0, "test");
  pointing.utc = astro::utc_from_calendar(2026, 12, 13, 14, 0, 0.0, "test");
  pointing.weather.pressure_hpa = 1013.0;
  pointing.weather.temperature_c = 5.0;
  pointing.weather.relative_humidity = 0.6;
  pointing.base = {deg_to_rad(40.0), deg_to_rad(30.0), deg_to_rad(-2.0)};
  sim::SceneSpec spec;
  spec.pointing = pointing;
  spec.seed = 5;
  const sim::SceneTruth truth = sim::compute_scene(sensor, spec, testing::sky());
  const cv::Mat pixels = startrack::image::to_mat(sim::render_scene(sensor, truth));

  FrameSolver solver(database(), {});
  FrameConditions c;
  c.time = astro::time_scales_from_utc(pointing.utc, 0.0, "test");
  c.site = pointing.site;
  c.weather = pointing.weather;
  const FrameSolution with = solver.solve(image::view_of(pixels), 16, model, c);
  ASSERT_EQ(with.status, SolveStatus::kValid) << with.reason;
  ASSERT_TRUE(with.base_angles.has_value());
  EXPECT_TRUE(with.refraction_applied);
  const double truth_angles[3] = {pointing.base.yaw_rad, pointing.base.pitch_rad,
                                  pointing.base.roll_rad};
  const double solved[3] = {with.base_angles->yaw_rad, with.base_angles->pitch_rad,
                            with.base_angles->roll_rad};
  for (int k = 0; k < 3; ++k) {
    const double error_rad = std::remainder(solved[k] - truth_angles[k], 2.0 * kPi);
    EXPECT_LT(std::abs(error_rad), 4.0 * with.base_angles_sigma_rad[k])
        << "angle " << k << ": error " << rad_to_arcsec(error_rad) << "\", sigma "
        << rad_to_arcsec(with.base_angles_sigma_rad[k]) << "\"";
  }
  EXPECT_LT(rad_to_arcsec(with.base_angles_sigma_rad[1]), 3.0);

  c.weather.reset();
  const FrameSolution without = solver.solve(image::view_of(pixels), 16, model, c);
  ASSERT_EQ(without.status, SolveStatus::kValid) << without.reason;
  EXPECT_FALSE(without.refraction_applied);
  const double pitch_error_arcsec = rad_to_arcsec(
      std::remainder(without.base_angles->pitch_rad - pointing.base.pitch_rad, 2.0 * kPi));
  std::printf("pitch error with the weather %.2f\" (sigma %.2f\"), without %.2f\"\n",
              rad_to_arcsec(
                  std::remainder(with.base_angles->pitch_rad - pointing.base.pitch_rad, 2.0 * kPi)),
              rad_to_arcsec(with.base_angles_sigma_rad[1]), pitch_error_arcsec);
  // 58" x tan 30 deg x (1013/1010) x (283/278) = 34"; the field's mean zenith distance
  // varies a little around 30 deg.
  EXPECT_GT(std::abs(pitch_error_arcsec), 28.0);
  EXPECT_LT(std::abs(pitch_error_arcsec), 40.0);
  // The geocentric (true ICRS) attitude is the same in both: refraction is local.
  EXPECT_LT(rad_to_arcsec(frames::angle_between_rad(with.base_from_icrs.row(2).transpose(),
                                                    without.base_from_icrs.row(2).transpose())),
            1e-6);
}

TEST(FrameSolver, DarkAndNoiseFramesAreReportedNotThrown) {
  const calib::SensorModel model = wide_sensor().true_model();
  FrameSolver solver(database(), {});
  cv::Mat flat(1024, 1024, CV_16UC1, cv::Scalar(200));
  const FrameSolution s = solver.solve(image::view_of(flat), 16, model, {});
  EXPECT_EQ(s.status, SolveStatus::kNoStars);
  EXPECT_FALSE(s.reason.empty());
  cv::Mat noise(1024, 1024, CV_16UC1);
  cv::randn(noise, 1000.0, 30.0);
  const FrameSolution n = solver.solve(image::view_of(noise), 16, model, {});
  EXPECT_NE(n.status, SolveStatus::kValid);
  EXPECT_NE(n.status, SolveStatus::kDegraded);
}

TEST(FrameSolver, ImageOfTheWrongSizeNamesBothSizes) {
  const calib::SensorModel model = wide_sensor().true_model();
  FrameSolver solver(database(), {});
  cv::Mat small(480, 640, CV_16UC1, cv::Scalar(0));
  try {
    (void)solver.solve(image::view_of(small), 16, model, {});
    FAIL() << "no error for a 640 x 480 frame and a 1024 x 1024 model";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("640 x 480"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1024 x 1024"), std::string::npos) << e.what();
  }
}

// Extended bright blobs (lit foliage, as in tree.jpg) over the lower third of a rendered
// frame: Gaussians of sigma 2.5-8 px, brighter than most stars and more numerous, so they own
// the median FWHM, pass the first point-source cut and take the brightest pattern slots.
cv::Mat with_foliage(const cv::Mat& frame, std::uint64_t seed) {
  cv::Mat out = frame.clone();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> x_of(20.0, out.cols - 20.0);
  std::uniform_real_distribution<double> y_of(0.66 * out.rows, out.rows - 20.0);
  std::uniform_real_distribution<double> log_sigma_of(std::log(2.5), std::log(8.0));
  std::uniform_real_distribution<double> peak_of(3000.0, 20000.0);
  for (int k = 0; k < 220; ++k) {
    const double x0 = x_of(rng), y0 = y_of(rng), sigma = std::exp(log_sigma_of(rng));
    const double peak = peak_of(rng);
    const int r = static_cast<int>(std::ceil(4.0 * sigma));
    for (int y = std::max(0, static_cast<int>(y0) - r);
         y <= std::min(out.rows - 1, static_cast<int>(y0) + r); ++y) {
      for (int x = std::max(0, static_cast<int>(x0) - r);
           x <= std::min(out.cols - 1, static_cast<int>(x0) + r); ++x) {
        const double d2 = (x - x0) * (x - x0) + (y - y0) * (y - y0);
        const double v = out.at<std::uint16_t>(y, x) + peak * std::exp(-0.5 * d2 / (sigma * sigma));
        out.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(std::min(v, 65535.0));
      }
    }
  }
  return out;
}

TEST(FrameSolver, FoliageOwningTheMedianWidthSolvesOnTheCompactRetry) {
  const sim::SensorDescription sensor = wide_sensor();
  const calib::SensorModel model = sensor.true_model();
  const RenderedFrame f = render(120.0, 25.0, 40.0, 77);
  const cv::Mat foliage = with_foliage(image::to_mat(f.pixels), 5);
  FrameSolver solver(database(), {});
  // Calibrated (the daemon's path): the retry solves, and the attitude is as good as on the
  // clean frame: a plausible draw from its own covariance (chi-square 3 dof, 99.9 %: 16.3).
  const FrameSolution s = solver.solve(image::view_of(foliage), 16, model, conditions_of(f.truth));
  ASSERT_TRUE(has_attitude(s)) << s.reason;
  EXPECT_TRUE(s.compact_retry);
  EXPECT_GT(s.rejected_wide + static_cast<int>(s.matched.size()), 0);
  EXPECT_GT(s.compact_fwhm_px, 1.5);  // the stars' width (sigma 1 px: FWHM 2.35 px)
  EXPECT_LT(s.compact_fwhm_px, 3.5);
  EXPECT_EQ(s.mode, SolveMode::kLostInSpace);
  EXPECT_LT(error_chi_square(s, f.truth.base_from_icrs), 16.3);
  // Uncalibrated (`startrack solve` without --calibration): the same retry, through the
  // fitted pinhole and the nominal mounting. Its error against the truth is the mounting
  // (60", 30", -90") and the principal point offset (1.5 px, ~50"): bound 300".
  const FrameSolution u =
      solver.solve(image::view_of(foliage), 16, nullptr, conditions_of(f.truth));
  ASSERT_TRUE(has_attitude(u)) << u.reason;
  EXPECT_TRUE(u.compact_retry);
  EXPECT_FALSE(u.calibrated);
  EXPECT_NEAR(u.focal_px, sensor.focal_length_px(), 0.01 * sensor.focal_length_px());
  EXPECT_LT(
      rad_to_arcsec(attitude::attitude_error_rad(u.base_from_icrs, f.truth.base_from_icrs).norm()),
      300.0);
  // The clean frame needs no retry.
  const FrameSolution clean =
      solver.solve(image::view_of(f.pixels), 16, model, conditions_of(f.truth));
  ASSERT_TRUE(has_attitude(clean)) << clean.reason;
  EXPECT_FALSE(clean.compact_retry);
}

TEST(FrameSolver, CatalogFrameAttitudeDiffersFromTheTrueOneByTheAberration) {
  const calib::SensorModel model = wide_sensor().true_model();
  const RenderedFrame f = render(80.0, 10.0, 0.0, 78);
  FrameSolver solver(database(), {});
  const FrameSolution with_time =
      solver.solve(image::view_of(f.pixels), 16, model, conditions_of(f.truth));
  const FrameSolution without_time = solver.solve(image::view_of(f.pixels), 16, model, {});
  ASSERT_TRUE(has_attitude(with_time) && has_attitude(without_time));
  // The catalog-frame attitude of the timed solution is the untimed one (same stars, same
  // measured directions), while the true attitude differs by the annual aberration (<= 20.5").
  const double same = rad_to_arcsec(
      attitude::attitude_error_rad(catalog_base_from_icrs(with_time), without_time.base_from_icrs)
          .norm());
  EXPECT_LT(same, 1e-6);
  const double aberration = rad_to_arcsec(
      attitude::attitude_error_rad(with_time.base_from_icrs, without_time.base_from_icrs).norm());
  EXPECT_GT(aberration, 1.0);
  EXPECT_LT(aberration, 21.0);
}

// solve_centroids is the image path without the extraction: the extractor's own stars given
// as centroids reproduce the image solution exactly (same stars, same noise estimate).
TEST(FrameSolver, CentroidsOfTheExtractionGiveTheImageSolution) {
  const calib::SensorModel model = wide_sensor().true_model();
  FrameSolver solver(database(), {});
  const RenderedFrame f = render(75.0, 20.0, 30.0, 31);
  const FrameSolution from_image =
      solver.solve(image::view_of(f.pixels), 16, model, conditions_of(f.truth));
  ASSERT_EQ(from_image.status, SolveStatus::kValid) << from_image.reason;
  image::ExtractOptions extract = solver.options().extract;
  extract.bit_depth = 16;
  extract.max_stars = std::max(4 * solver.options().points.max_stars, 300);
  const image::ExtractionResult extracted = image::extract_stars(image::view_of(f.pixels), extract);
  std::vector<Centroid> centroids;
  for (const image::Star& s : extracted.stars) {
    centroids.push_back({s.x_px, s.y_px, s.flux_adu, s.snr, s.fwhm_px,
                         std::sqrt(0.5 * (s.x_err_px * s.x_err_px + s.y_err_px * s.y_err_px))});
  }
  // Reversed: the solver orders by flux itself.
  std::reverse(centroids.begin(), centroids.end());
  const FrameSolution from_centroids =
      solver.solve_centroids(centroids, 1024, 1024, &model, conditions_of(f.truth));
  ASSERT_EQ(from_centroids.status, SolveStatus::kValid) << from_centroids.reason;
  EXPECT_EQ(from_centroids.matched.size(), from_image.matched.size());
  EXPECT_LT(rad_to_arcsec(attitude::attitude_error_rad(from_centroids.base_from_icrs,
                                                       from_image.base_from_icrs)
                              .norm()),
            1e-3);
  EXPECT_EQ(from_centroids.t_extract_ms, 0.0);
}

// Truth positions with 0.1 px Gaussian noise, no flux (input order = brightest first), no
// model (the fitted pinhole): the attitude is the truth within the solver's covariance,
// scaled to the residuals (the true lens is distorted: k1 = -0.05, so uncalibrated
// residuals exceed 0.1 px and the covariance is scaled up to match).
TEST(FrameSolver, NoisyTruthCentroidsWithoutFluxSolveUncalibrated) {
  FrameSolver solver(database(), {});
  const RenderedFrame f = render(300.0, -40.0, 100.0, 32);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.1);
  std::vector<Centroid> centroids;
  for (const sim::TruthStar& t : f.truth.stars) {  // bright to faint
    if (!t.on_detector || !t.rendered) continue;
    centroids.push_back({t.x_px + noise(rng), t.y_px + noise(rng), 0.0, 0.0, 0.0, 0.1});
    if (centroids.size() == 40) break;
  }
  ASSERT_GE(centroids.size(), 20u);
  const FrameSolution s =
      solver.solve_centroids(centroids, 1024, 1024, nullptr, conditions_of(f.truth));
  ASSERT_TRUE(has_attitude(s)) << s.reason;
  EXPECT_FALSE(s.calibrated);
  EXPECT_NEAR(s.centroid_sigma_px, 0.1, 1e-12);
  EXPECT_GE(s.matched.size(), 15u);
  // The boresight within the distortion-limited accuracy of a pinhole fit: the 60"/30"
  // tilts and the 1.5/2.5 px principal-point offset of the true lens (about 90" together)
  // are not in a pinhole at the centre; 5' bounds them with margin and excludes a wrong
  // match (a neighbouring pattern is degrees away).
  EXPECT_LT(rad_to_arcsec(frames::angle_between_rad(s.base_from_icrs.row(2).transpose(),
                                                    f.truth.base_from_icrs.row(2).transpose())),
            300.0);
  for (const SolvedStar& m : s.matched) {
    bool found = false;
    for (const sim::TruthStar& t : f.truth.stars) {
      if (t.id == m.catalog_id) {
        found = std::hypot(t.x_px - m.x_px, t.y_px - m.y_px) < 1.0;
        break;
      }
    }
    EXPECT_TRUE(found) << "catalog id " << m.catalog_id << " at " << m.x_px << ", " << m.y_px;
  }
}

TEST(FrameSolver, TooFewOrNonFiniteCentroids) {
  FrameSolver solver(database(), {});
  const std::vector<Centroid> three = {
      {10, 10, 5, 0, 0, 0}, {500, 20, 4, 0, 0, 0}, {300, 900, 3, 0, 0, 0}};
  const FrameSolution s = solver.solve_centroids(three, 1024, 1024, nullptr, {});
  EXPECT_EQ(s.status, SolveStatus::kNoStars);
  EXPECT_NE(s.reason.find("3 usable stars"), std::string::npos) << s.reason;
  EXPECT_EQ(solver.solve_centroids({}, 1024, 1024, nullptr, {}).status, SolveStatus::kNoStars);
  std::vector<Centroid> bad = three;
  bad[1].y_px = std::nan("");
  EXPECT_THROW((void)solver.solve_centroids(bad, 1024, 1024, nullptr, {}), InputError);
  EXPECT_THROW((void)solver.solve_centroids(three, 0, 1024, nullptr, {}), InputError);
  const calib::SensorModel model = wide_sensor().true_model();
  EXPECT_THROW((void)solver.solve_centroids(three, 640, 480, &model, {}), InputError);
}

}  // namespace
}  // namespace startrack::solve
