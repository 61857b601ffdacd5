// Tests of core/attitude/mounting: the geometry each angle promises, the round trip, and the
// refusal of a matrix that is not a rotation.
#include "core/attitude/mounting.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::frames {
namespace {

constexpr double kHalfPi = kTwoPi / 4.0;

TEST(Mounting, NominalIsTheIdentity) {
  EXPECT_NEAR((base_from_head_of({}, "test") - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-15);
}

// The boresight points where its elevation and azimuth say: 60 deg up, 135 deg from the bow
// through starboard = aft and to starboard, above the deck (z down, so z < 0).
TEST(Mounting, BoresightGoesWhereTheAnglesSay) {
  const MountingAngles a{deg_to_rad(60.0), deg_to_rad(135.0), deg_to_rad(37.0)};
  const Eigen::Vector3d b = boresight_in_base(base_from_head_of(a, "test"));
  const double c = std::cos(deg_to_rad(60.0));
  EXPECT_NEAR(b.x(), c * std::cos(deg_to_rad(135.0)), 1e-15);
  EXPECT_NEAR(b.y(), c * std::sin(deg_to_rad(135.0)), 1e-15);
  EXPECT_NEAR(b.z(), -std::sin(deg_to_rad(60.0)), 1e-15);
  // The rotation about the boresight leaves the boresight where it is.
  const MountingAngles unrotated{a.boresight_elevation_rad, a.boresight_azimuth_rad, 0.0};
  EXPECT_NEAR((boresight_in_base(base_from_head_of(unrotated, "test")) - b).norm(), 0.0, 1e-15);
}

// Rotation: a right-handed turn about head +z. At the zenith mounting the head frame is the
// base frame; +z is down, so a turn of +90 deg takes head +x (the bow) to base +y (starboard),
// counterclockwise for one standing below the head looking up along its boresight.
TEST(Mounting, RotationIsRightHandedAboutHeadZ) {
  const Eigen::Matrix3d r = base_from_head_of({kHalfPi, 0.0, kHalfPi}, "test");
  EXPECT_NEAR((r * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-15);
}

TEST(Mounting, AnglesRoundTrip) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    const MountingAngles a{std::asin(0.999 * (2.0 * u(rng) - 1.0)), kTwoPi * u(rng),
                           kTwoPi * u(rng)};
    const Eigen::Matrix3d r = base_from_head_of(a, "test");
    const MountingAngles back = mounting_angles_of(r);
    EXPECT_NEAR(back.boresight_elevation_rad, a.boresight_elevation_rad, 1e-12);
    EXPECT_NEAR(std::remainder(back.boresight_azimuth_rad - a.boresight_azimuth_rad, kTwoPi), 0.0,
                1e-12);
    EXPECT_NEAR(std::remainder(back.rotation_rad - a.rotation_rad, kTwoPi), 0.0, 1e-12);
    EXPECT_NEAR((base_from_head_of(back, "test") - r).norm(), 0.0, 1e-13);
  }
  // The degenerate zenith: only the sum of azimuth and rotation survives.
  const Eigen::Matrix3d z = base_from_head_of({kHalfPi, 0.3, 0.2}, "test");
  const MountingAngles back = mounting_angles_of(z);
  EXPECT_EQ(back.boresight_azimuth_rad, 0.0);
  EXPECT_NEAR(back.rotation_rad, 0.5, 1e-12);
}

TEST(Mounting, BadAnglesAndMatricesAreRefused) {
  EXPECT_THROW(base_from_head_of({deg_to_rad(91.0), 0.0, 0.0}, "test"), InputError);
  EXPECT_THROW(base_from_head_of({std::nan(""), 0.0, 0.0}, "test"), InputError);
  Eigen::Matrix3d reflection = Eigen::Matrix3d::Identity();
  reflection(2, 2) = -1.0;
  try {
    checked_rotation(reflection, "heads[1].base_from_head");
    FAIL() << "a reflection was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("heads[1].base_from_head"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("reflection"), std::string::npos);
  }
  Eigen::Matrix3d scaled = 1.01 * Eigen::Matrix3d::Identity();
  EXPECT_THROW(checked_rotation(scaled, "test"), InputError);
  // Within the tolerance: accepted and made exactly orthonormal.
  Eigen::Matrix3d rounded = base_from_head_of({0.5, 1.0, 2.0}, "test");
  rounded(0, 1) += 1e-8;
  const Eigen::Matrix3d fixed = checked_rotation(rounded, "test");
  // Orthonormal to rounding: a few ulp per entry of the product (2.2e-16 each).
  EXPECT_NEAR((fixed.transpose() * fixed - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-14);
  EXPECT_NEAR((fixed - rounded).norm(), 0.0, 2e-8);
}

}  // namespace
}  // namespace startrack::frames
