// Tests of the local-level outputs of core/attitude/frames: the native q_base_from_ned, the
// ROS 2 (REP-103/REP-145) orientation of FLU in ENU with its covariance about the FLU axes,
// the one covariance turn both use, and the mean angular velocity from two attitudes.
// Expected values come from geometry stated here (which way a leveled ship points, vectors
// mapped by hand) and from sampling, not from the functions' own formulas.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/attitude/frames.hpp"
#include "core/attitude/wahba.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::frames {
namespace {

// exp([v x]) as a matrix.
Eigen::Matrix3d rotation_of(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}

// A correlated covariance (rad^2): sigmas 2", 3", 9" with correlations 0.6, -0.4, 0.3.
Eigen::Matrix3d correlated_covariance() {
  const Eigen::Vector3d s(arcsec_to_rad(2.0), arcsec_to_rad(3.0), arcsec_to_rad(9.0));
  Eigen::Matrix3d rho;
  rho << 1.0, 0.6, -0.4, 0.6, 1.0, 0.3, -0.4, 0.3, 1.0;
  return s.asDiagonal() * rho * s.asDiagonal();
}

TEST(RosFrames, LeveledBaseHeadingNorthIsYawPlus90InEnu) {
  // base x = north, y = east, z = down: FLU x = north, y = west, z = up. In ENU that is the
  // identity turned +90 deg about up (REP-103: yaw 0 faces east, counter-clockwise positive).
  const OrientationWithCovariance o = ros_enu_from_flu({Eigen::Matrix3d::Identity(), {}});
  EXPECT_NEAR(o.q.w(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(o.q.x(), 0.0, 1e-15);
  EXPECT_NEAR(o.q.y(), 0.0, 1e-15);
  EXPECT_NEAR(o.q.z(), std::sqrt(0.5), 1e-15);
}

TEST(RosFrames, LeveledBaseHeadingEastIsIdentityInEnu) {
  const Eigen::Matrix3d base_from_ned = ned_from_base_of({deg_to_rad(90.0), 0.0, 0.0}).transpose();
  const OrientationWithCovariance o = ros_enu_from_flu({base_from_ned, {}});
  EXPECT_NEAR(o.q.w(), 1.0, 1e-15);
  EXPECT_NEAR(o.q.vec().norm(), 0.0, 1e-15);
}

TEST(RosFrames, BodyAxesMapToTheirNedDirectionsInEnu) {
  // Forward, left and up of a tilted, turned base, in ENU: through the base axes by hand.
  const Eigen::Matrix3d ned_from_base =
      ned_from_base_of({deg_to_rad(237.0), deg_to_rad(4.5), deg_to_rad(-11.0)});
  const OrientationWithCovariance o = ros_enu_from_flu({ned_from_base.transpose(), {}});
  const Eigen::Vector3d forward = ned_from_base.col(0), starboard = ned_from_base.col(1),
                        down = ned_from_base.col(2);
  EXPECT_NEAR((o.q * Eigen::Vector3d::UnitX() - enu_from_ned(forward)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((o.q * Eigen::Vector3d::UnitY() - enu_from_ned(-starboard)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((o.q * Eigen::Vector3d::UnitZ() - enu_from_ned(-down)).norm(), 0.0, 1e-15);
  EXPECT_GE(o.q.w(), 0.0);
}

// docs/ros2.md's Euler angles: ROS yaw = 90 deg - yaw, ROS pitch = -pitch, ROS roll = roll,
// read from enu_from_flu = Rz(yaw) Ry(pitch) Rx(roll) by hand.
TEST(RosFrames, RosEulerAnglesOfTheLocalLevelAngles) {
  const BaseAngles a{deg_to_rad(20.0), deg_to_rad(3.0), deg_to_rad(-7.0)};
  const OrientationWithCovariance o = ros_enu_from_flu({ned_from_base_of(a).transpose(), {}});
  const Eigen::Matrix3d r = o.q.toRotationMatrix();
  EXPECT_NEAR(std::atan2(r(1, 0), r(0, 0)), deg_to_rad(70.0), 1e-14);
  EXPECT_NEAR(-std::asin(r(2, 0)), -a.pitch_rad, 1e-14);
  EXPECT_NEAR(std::atan2(r(2, 1), r(2, 2)), a.roll_rad, 1e-14);
}

TEST(RosFrames, NativeQuaternionRotatesNedIntoBase) {
  const Eigen::Matrix3d ned_from_base =
      ned_from_base_of({deg_to_rad(37.0), deg_to_rad(-2.0), deg_to_rad(8.0)});
  const Eigen::Matrix3d c = correlated_covariance();
  const OrientationWithCovariance o = native_base_from_ned({ned_from_base.transpose(), c});
  const Eigen::Vector3d north_in_base = ned_from_base.transpose() * Eigen::Vector3d::UnitX();
  EXPECT_NEAR((o.q * Eigen::Vector3d::UnitX() - north_in_base).norm(), 0.0, 1e-15);
  EXPECT_GE(o.q.w(), 0.0);
  // The base frame as is (to rounding: the turn also makes it exactly symmetric).
  EXPECT_NEAR((o.covariance_rad2 - c).cwiseAbs().maxCoeff(), 0.0, 1e-15 * c.cwiseAbs().maxCoeff());
}

TEST(RosFrames, CovarianceInFrameTurnsTheErrorVector) {
  // An error only about base x, turned 90 deg about z: now only about y.
  Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
  c(0, 0) = 4.0;
  const Eigen::Matrix3d b_from_a = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()).matrix();
  const Eigen::Matrix3d turned = covariance_in_frame(b_from_a, c);
  EXPECT_NEAR(turned(1, 1), 4.0, 1e-15);
  EXPECT_NEAR(turned(0, 0), 0.0, 1e-15);
  EXPECT_NEAR(turned(2, 2), 0.0, 1e-15);
}

// The ROS covariance by sampling: errors drawn from a non-diagonal base-frame covariance
// perturb base_from_ned in the wahba.hpp convention; each perturbed attitude goes through the
// ROS conversion, and the small rotation between true and perturbed ENU-from-FLU, measured
// about the body's own axes (R_true^T R_est), has the sample covariance the conversion
// states. 40,000 samples: each element within 5 standard errors of its estimate.
TEST(RosFrames, RosCovarianceMatchesSampledOrientationErrors) {
  const Eigen::Matrix3d base_from_ned =
      ned_from_base_of({deg_to_rad(123.0), deg_to_rad(6.0), deg_to_rad(-14.0)}).transpose();
  const Eigen::Matrix3d c = correlated_covariance();
  const OrientationWithCovariance stated = ros_enu_from_flu({base_from_ned, c});
  const Eigen::Matrix3d r_true = stated.q.toRotationMatrix();
  const Eigen::Matrix3d l = c.llt().matrixL();
  std::mt19937_64 rng(17);
  std::normal_distribution<double> n01;
  constexpr int kSamples = 40000;
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (int i = 0; i < kSamples; ++i) {
    const Eigen::Vector3d dtheta = l * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    const Eigen::Matrix3d estimated = rotation_of(-dtheta) * base_from_ned;  // exp(-[dtheta x])
    // The convention check: wahba.hpp's own error function gives dtheta back.
    if (i == 0) {
      EXPECT_NEAR((attitude::attitude_error_rad(estimated, base_from_ned) - dtheta).norm(), 0.0,
                  1e-12);
    }
    const OrientationWithCovariance e = ros_enu_from_flu({estimated, c});
    const Eigen::AngleAxisd delta(r_true.transpose() * e.q.toRotationMatrix());
    const Eigen::Vector3d d = delta.angle() * delta.axis();
    sum += d * d.transpose();
  }
  const Eigen::Matrix3d sampled = sum / kSamples;
  const Eigen::Matrix3d& p = stated.covariance_rad2;
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) {
      const double standard_error = std::sqrt((p(r, r) * p(k, k) + p(r, k) * p(r, k)) / kSamples);
      EXPECT_NEAR(sampled(r, k), p(r, k), 5.0 * standard_error) << "element " << r << "," << k;
    }
  }
  // FLU = FSD turned about x: the x-y and x-z correlations change sign, y-z keeps it.
  EXPECT_LT(p(0, 1) * c(0, 1), 0.0);
  EXPECT_LT(p(0, 2) * c(0, 2), 0.0);
  EXPECT_GT(p(1, 2) * c(1, 2), 0.0);
}

TEST(RosFrames, MeanAngularVelocityOfAConstantTurn) {
  // 2 deg/s about an axis of the base: the attitude after 0.25 s, base_from_icrs_1 =
  // exp(-[omega dt x]) base_from_icrs_0 (the sky turns the other way in the base frame).
  const Eigen::Vector3d omega = deg_to_rad(2.0) * Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  const Eigen::Matrix3d b0 = base_from_icrs_of({1.0, 0.4, 2.0});
  const double dt_s = 0.25;
  const Eigen::Matrix3d b1 = rotation_of(-omega * dt_s) * b0;
  const Eigen::Matrix3d c = correlated_covariance();
  const AngularVelocity w = mean_angular_velocity(b0, c, b1, 2.0 * c, dt_s);
  EXPECT_NEAR((w.base_rad_s - omega).norm(), 0.0, 1e-12);
  EXPECT_NEAR((w.covariance_rad2_s2 - 3.0 * c / (dt_s * dt_s)).cwiseAbs().maxCoeff(), 0.0, 1e-20);
  EXPECT_THROW(mean_angular_velocity(b0, c, b1, c, 0.0), InputError);
}

}  // namespace
}  // namespace startrack::frames
