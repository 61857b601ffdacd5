// core/solve: a rendered frame (core/sim, exact truth) through extraction, identification and
// the attitude through the sensor model. Tolerances come from the solver's own covariance
// (the noise floor): the error against truth must be a plausible draw from it.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/astro/places.hpp"
#include "core/astro/time_scales.hpp"
#include "core/attitude/wahba.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/sim/sky_scene.hpp"
#include "core/sim/synthetic_sky.hpp"
#include "core/solve/frame_solver.hpp"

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
  EXPECT_EQ(sa.mode, "lost-in-space");
  const FrameSolution sb =
      solver.solve(image::view_of(b.pixels), 16, model, conditions_of(b.truth), &sa);
  ASSERT_EQ(sb.status, SolveStatus::kValid) << sb.reason;
  EXPECT_EQ(sb.mode, "tracking");
  EXPECT_LT(error_chi_square(sb, b.truth.base_from_icrs), 16.3);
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

}  // namespace
}  // namespace startrack::solve
