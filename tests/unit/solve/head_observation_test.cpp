// core/solve/head_observation: a head's FrameSolution as the fusion's input, and the fusion
// of one head reproducing that head's own attitude and covariance in the base frame.
#include "core/solve/head_observation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "core/attitude/frames.hpp"
#include "core/attitude/fusion.hpp"
#include "core/attitude/wahba.hpp"
#include "core/common/units.hpp"

namespace startrack::solve {
namespace {

// A solved frame of `count` stars, built the way FrameSolver fills it (head-frame measured
// directions, reference directions, one centroid sigma, the focal length, Wahba's solution
// scaled by max(1, chi2 / dof)).
FrameSolution solved_frame(std::mt19937_64& rng, const Eigen::Matrix3d& head_from_icrs, int count) {
  const double focal_px = 29332.6, sigma_px = 0.2;
  std::uniform_real_distribution<double> u(-512.0, 512.0);
  std::normal_distribution<double> noise(0.0, sigma_px);
  FrameSolution s;
  s.status = SolveStatus::kValid;
  s.true_attitude = true;
  s.calibrated = true;
  s.focal_px = focal_px;
  s.centroid_sigma_px = sigma_px;
  std::vector<attitude::VectorObservation> obs;
  for (int i = 0; i < count; ++i) {
    const double x = u(rng), y = u(rng);
    const Eigen::Vector3d truth = Eigen::Vector3d(y, x, -focal_px).normalized();
    const Eigen::Vector3d measured =
        Eigen::Vector3d(y + noise(rng), x + noise(rng), -focal_px).normalized();
    SolvedStar star;
    star.catalog_id = static_cast<std::uint32_t>(1000 + i);
    star.sigma_px = sigma_px;
    star.measured_unit = measured;
    star.reference_unit = head_from_icrs.transpose() * truth;
    s.matched.push_back(star);
    obs.push_back({measured, star.reference_unit, sigma_px / focal_px});
  }
  const attitude::AttitudeSolution w = attitude::solve_wahba(obs);
  s.base_from_icrs = w.sensor_from_reference;
  s.covariance_rad2 = w.covariance_rad2 * std::max(1.0, w.chi_square / (2.0 * count - 3.0));
  return s;
}

TEST(HeadObservation, StarsSigmasAndInstallationFromTheSolution) {
  std::mt19937_64 rng(5);
  const Eigen::Matrix3d head_from_icrs =
      Eigen::AngleAxisd(1.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const FrameSolution s = solved_frame(rng, head_from_icrs, 14);
  const Eigen::Matrix3d mount =
      Eigen::AngleAxisd(deg_to_rad(45.0), Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d q = Eigen::Matrix3d::Identity() * 1e-12;
  const attitude::HeadObservation h = head_observation_of(s, "zenith", mount, 123456789, q);
  EXPECT_EQ(h.head, "zenith");
  EXPECT_EQ(h.utc_mid_exposure_ns, 123456789);
  EXPECT_TRUE(h.apparent_references);
  EXPECT_TRUE(h.unavailable.empty());
  EXPECT_EQ(h.base_from_head, mount);
  EXPECT_EQ(h.installation_covariance_rad2, q);
  ASSERT_EQ(h.stars.size(), 14u);
  EXPECT_EQ(h.stars[3].body, s.matched[3].measured_unit);
  EXPECT_EQ(h.stars[3].reference, s.matched[3].reference_unit);
  EXPECT_DOUBLE_EQ(h.stars[3].sigma_rad, 0.2 / 29332.6);

  // Fused alone (installation exact): the head's own attitude and covariance, turned into
  // the base frame by the installation.
  attitude::HeadObservation exact = h;
  exact.installation_covariance_rad2.setZero();
  const attitude::FusedAttitude f =
      attitude::fuse_heads(std::vector{exact}, exact.utc_mid_exposure_ns, std::nullopt);
  ASSERT_TRUE(f.valid);
  EXPECT_LT(attitude::attitude_error_rad(f.base_from_icrs, mount * s.base_from_icrs).norm(), 1e-12);
  const Eigen::Matrix3d expected = frames::covariance_in_frame(mount, s.covariance_rad2);
  EXPECT_LT((f.covariance_rad2 - expected).norm(), 1e-9 * expected.norm());
}

TEST(HeadObservation, FrameWithoutAttitudeIsUnavailableWithItsReason) {
  FrameSolution s;
  s.status = SolveStatus::kNotIdentified;
  s.reason = "5 point sources, no pattern matched";
  const attitude::HeadObservation h =
      head_observation_of(s, "side", Eigen::Matrix3d::Identity(), 0);
  EXPECT_EQ(h.unavailable, "not_identified: 5 point sources, no pattern matched");
  EXPECT_TRUE(h.stars.empty());
  const attitude::FusedAttitude f = attitude::fuse_heads(std::vector{h}, 0, std::nullopt);
  EXPECT_FALSE(f.valid);
  EXPECT_EQ(f.heads[0].outcome, attitude::HeadOutcome::kUnavailable);
  EXPECT_NE(f.reason.find("no pattern matched"), std::string::npos) << f.reason;
}

}  // namespace
}  // namespace startrack::solve
