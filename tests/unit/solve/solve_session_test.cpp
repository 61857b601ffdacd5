// core/solve/solve_session: the tracking prior (previous identification only), its body-rate
// propagation, the order of frames, and the one model slot, on rendered frames (core/sim).
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "core/attitude/wahba.hpp"
#include "core/common/units.hpp"
#include "core/image/image_view.hpp"
#include "core/image/opencv_interop.hpp"
#include "core/solve/solve_session.hpp"
#include "tests/unit/solve/solve_test_support.hpp"

namespace startrack::solve {
namespace {

using testing::database;
using testing::render;
using testing::RenderedFrame;
using testing::wide_sensor;

constexpr std::int64_t kSecondNs = 1'000'000'000;

double angle_arcsec(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return rad_to_arcsec(attitude::attitude_error_rad(a, b).norm());
}

ModelInUse true_model() {
  return {std::make_shared<const calib::SensorModel>(wide_sensor().true_model()), "truth"};
}

// Three frames 1 s apart, the boresight moving 0.2 deg/s along the equator at a fixed roll:
// a constant rotation about the ICRS pole, so a constant body rate.
struct Sweep {
  RenderedFrame frames[3] = {render(60.0, 0.0, 30.0, 11), render(60.2, 0.0, 30.0, 12),
                             render(60.4, 0.0, 30.0, 13)};
};

TEST(SolveSession, PriorIsPropagatedAtTheBodyRateOfTheLastTwoFrames) {
  const Sweep sweep;
  SolveSession session(database(), {}, true_model());
  const SessionResult a = session.solve(image::view_of(sweep.frames[0].pixels), 16, 0, 0, {});
  const SessionResult b =
      session.solve(image::view_of(sweep.frames[1].pixels), 16, 1, kSecondNs, {});
  ASSERT_TRUE(has_attitude(a.solution) && has_attitude(b.solution));
  EXPECT_EQ(b.solution.mode, SolveMode::kTracking);  // from a's prior, 0.2 deg (20 px) away
  EXPECT_FALSE(b.propagated);                        // one earlier frame: no rate yet

  // The prior for t = 2 s, propagated, against frame 2's own solution: the step is 720";
  // the propagation error is the attitude noise of two frames (a few arcsec) doubled.
  bool propagated = false;
  const std::optional<TrackingPrior> prior = session.prior_for(2 * kSecondNs, &propagated);
  ASSERT_TRUE(prior);
  EXPECT_TRUE(propagated);
  const SolveSession fresh(database(), {}, true_model());
  const FrameSolution c = fresh.solver().solve(image::view_of(sweep.frames[2].pixels), 16,
                                               true_model().model.get(), {});
  ASSERT_TRUE(has_attitude(c));
  const double step = angle_arcsec(a.solution.identification.sensor_from_icrs,
                                   b.solution.identification.sensor_from_icrs);
  EXPECT_NEAR(step, 720.0, 15.0);
  EXPECT_LT(angle_arcsec(prior->sensor_from_icrs, c.identification.sensor_from_icrs), 20.0);
  // Not propagated, the prior is b's attitude: one step behind.
  const std::optional<TrackingPrior> still = session.prior_for(std::nullopt);
  ASSERT_TRUE(still);
  EXPECT_LT(angle_arcsec(still->sensor_from_icrs, b.solution.identification.sensor_from_icrs),
            1e-6);
  // Beyond kMaxRateAge_s ahead: not propagated.
  EXPECT_TRUE(session.prior_for(10 * kSecondNs, &propagated));
  EXPECT_FALSE(propagated);

  const SessionResult r =
      session.solve(image::view_of(sweep.frames[2].pixels), 16, 2, 2 * kSecondNs, {});
  ASSERT_TRUE(has_attitude(r.solution));
  EXPECT_TRUE(r.propagated);
  EXPECT_EQ(r.solution.mode, SolveMode::kTracking);
  EXPECT_EQ(r.model.calibration_id, "truth");
}

TEST(SolveSession, AnOlderFrameFinishingLateDoesNotReplaceTheNewerPrior) {
  const Sweep sweep;
  SolveSession session(database(), {}, true_model());
  ASSERT_TRUE(has_attitude(
      session.solve(image::view_of(sweep.frames[2].pixels), 16, 5, std::nullopt, {}).solution));
  const SessionResult late =
      session.solve(image::view_of(sweep.frames[0].pixels), 16, 4, std::nullopt, {});
  ASSERT_TRUE(has_attitude(late.solution));
  const std::optional<TrackingPrior> prior = session.prior_for(std::nullopt);
  ASSERT_TRUE(prior);
  // Still frame 2's attitude (0.4 deg from frame 0's).
  EXPECT_GT(angle_arcsec(prior->sensor_from_icrs, late.solution.identification.sensor_from_icrs),
            1000.0);
}

TEST(SolveSession, NoPriorUntilAFrameSolvesAndTheModelSlotSwaps) {
  SolveSession session(database(), {}, true_model());
  EXPECT_FALSE(session.prior_for(std::nullopt));
  const cv::Mat dark(1024, 1024, CV_16UC1, cv::Scalar(200));
  const SessionResult r = session.solve(image::view_of(dark), 16, 0, std::nullopt, {});
  EXPECT_EQ(r.solution.status, SolveStatus::kNoStars);
  EXPECT_FALSE(session.prior_for(std::nullopt));
  session.set_model({nullptr, ""});  // uncalibrated
  EXPECT_EQ(session.model().model, nullptr);
  const RenderedFrame f = render(200.0, -30.0, 10.0, 21);
  const SessionResult u = session.solve(image::view_of(f.pixels), 16, 1, std::nullopt, {});
  ASSERT_TRUE(has_attitude(u.solution)) << u.solution.reason;
  EXPECT_FALSE(u.solution.calibrated);
  EXPECT_EQ(u.model.model, nullptr);
}

}  // namespace
}  // namespace startrack::solve
