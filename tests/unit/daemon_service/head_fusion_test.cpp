// daemon/service/head_fusion: the fused sample of two heads (issue 16 items 2 and 5): its
// yaw/pitch/roll (the sensor's local level, as a single head's), and the time alignment at
// the INS's body rate when the frames carry a base reference (no fused track needed).
// Noise-free synthetic frames (sigma 1e-6 rad per star): every tolerance below is the
// first-order error of the model it checks, stated where it is used.
#include "daemon/service/head_fusion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "adapters/dds/bounded_string.hpp"
#include "core/astro/posix_time.hpp"
#include "core/astro/time_scales.hpp"
#include "core/attitude/frames.hpp"
#include "core/attitude/fusion.hpp"
#include "core/attitude/wahba.hpp"
#include "core/common/units.hpp"

namespace startrack::daemon {
namespace {

// The seed's site and an epoch (method.md): E 121 23'40", N 38 31'20".
const astro::Site kSite{deg_to_rad(121.0 + 23.0 / 60 + 40.0 / 3600),
                        deg_to_rad(38.0 + 31.0 / 60 + 20.0 / 3600), 50.0};
const std::int64_t kT0_ns =
    astro::posix_ns_from_utc(astro::parse_utc_iso8601("2026-06-01T14:00:00Z", "test"));

// Two heads: "zenith" (identity mounting: boresight base -z) and "side" (boresight base +y).
Settings two_heads() {
  Settings s;
  s.heads.resize(2);
  s.heads[0].id = "zenith";
  s.heads[1].id = "side";
  s.fusion.max_age_s = 0.5;
  return s;
}

astro::TimeScales time_at(std::int64_t utc_ns) {
  return astro::time_scales_from_utc(astro::utc_from_posix_ns(utc_ns), 0.0, "test");
}

// A head's solved frame at `utc_ns` of a base whose attitude is `base_from_ned`: 12 stars
// within 1 deg of `boresight_base`, exact directions (base frame, as the daemon's solver
// gives them), its local level = exp(-[offset x]) base_from_ned (offset: what refraction
// and diurnal aberration add to a head's observed-place solution), its conditions with the
// time and site, and the INS's reference when `base` is given.
ProcessedFrame head_frame(std::uint64_t sequence, std::int64_t utc_ns,
                          const Eigen::Matrix3d& base_from_ned,
                          const Eigen::Vector3d& boresight_base, const Eigen::Vector3d& offset_rad,
                          const std::optional<attitude::BaseReference>& base, unsigned seed) {
  ProcessedFrame f;
  f.sequence = sequence;
  f.info.utc_mid_exposure_ns = utc_ns;
  solve::FrameConditions c;
  c.time = time_at(utc_ns);
  c.site = kSite;
  c.base_reference = base;
  f.conditions = c;
  const Eigen::Matrix3d base_from_icrs =
      base_from_ned * frames::ned_from_icrs(*c.time, kSite, c.eop);
  solve::FrameSolution& s = f.solution;
  s.status = solve::SolveStatus::kValid;
  s.mode = solve::SolveMode::kTracking;
  s.true_attitude = true;
  s.calibrated = true;
  s.focal_px = 1000.0;
  s.base_from_icrs = base_from_icrs;
  s.covariance_rad2 = Eigen::Matrix3d::Identity() * 1e-12;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.017, 0.017);
  const Eigen::Vector3d a = boresight_base.unitOrthogonal();
  const Eigen::Vector3d b = boresight_base.cross(a);
  for (int i = 0; i < 12; ++i) {
    solve::SolvedStar star;
    star.measured_unit = (boresight_base + u(rng) * a + u(rng) * b).normalized();
    star.reference_unit = base_from_icrs.transpose() * star.measured_unit;
    star.sigma_px = 1e-3;  // 1e-6 rad through the 1000 px focal length
    s.matched.push_back(star);
  }
  s.local_level.base_from_ned = attitude::base_motion(offset_rad, 1.0) * base_from_ned;
  s.local_level.covariance_rad2 = s.covariance_rad2;
  s.base_angles = frames::base_angles_of(s.local_level.base_from_ned.transpose());
  return f;
}

Eigen::Matrix3d level_truth() {
  return frames::ned_from_base_of({deg_to_rad(30.0), deg_to_rad(1.0), deg_to_rad(-2.0)})
      .transpose();
}

TEST(HeadFusion, FusedSampleHasTheLocalLevelOfTheBase) {
  HeadFusion fusion(two_heads());
  const Eigen::Matrix3d base_from_ned = level_truth();
  // One offset common to both heads passes through unchanged (whatever the weights).
  const Eigen::Vector3d common(arcsec_to_rad(3.0), arcsec_to_rad(-5.0), arcsec_to_rad(2.0));
  (void)fusion.on_frame(
      0, head_frame(1, kT0_ns, base_from_ned, -Eigen::Vector3d::UnitZ(), common, {}, 1));
  const HeadFusion::Result r = fusion.on_frame(
      1, head_frame(1, kT0_ns, base_from_ned, Eigen::Vector3d::UnitY(), common, {}, 2));
  ASSERT_TRUE(r.fused.valid) << r.fused.reason;
  ASSERT_EQ(r.fused.heads_used, 2);
  const solve::FrameSolution& s = r.frame.solution;
  ASSERT_TRUE(s.base_angles.has_value());
  const Eigen::Matrix3d expected = attitude::base_motion(common, 1.0) * base_from_ned;
  // Noise-free stars: the fused attitude is exact to the Wahba solver's rounding (1e-9 rad).
  EXPECT_LT(attitude::attitude_error_rad(s.local_level.base_from_ned, expected).norm(), 1e-9);
  const frames::BaseAngles want = frames::base_angles_of(expected.transpose());
  EXPECT_NEAR(s.base_angles->yaw_rad, want.yaw_rad, 1e-9);
  EXPECT_NEAR(s.base_angles->pitch_rad, want.pitch_rad, 1e-9);
  EXPECT_NEAR(s.base_angles->roll_rad, want.roll_rad, 1e-9);
  EXPECT_GT(s.base_angles_sigma_rad.minCoeff(), 0.0);
  // The Attitude made from it carries the same yaw/pitch/roll, head "" and both heads.
  const dds::Attitude a = fused_attitude_message(r, r.frame, "s", 2);
  EXPECT_TRUE(a.local_level_valid);
  EXPECT_NEAR(a.yaw_rad, want.yaw_rad, 1e-9);
  EXPECT_NEAR(a.roll_rad, want.roll_rad, 1e-9);
  EXPECT_EQ(dds::to_string(a.heads_used), "zenith,side");
  EXPECT_EQ(a.stars_matched, 24u);
}

TEST(HeadFusion, HeadOffsetsJoinWeightedByEachHeadsInformation) {
  HeadFusion fusion(two_heads());
  const Eigen::Matrix3d base_from_ned = level_truth();
  // Refraction of the side head's field (boresight at the horizon): its own local level
  // tilted 30" about the base x axis; the zenith head's none.
  const Eigen::Vector3d side_offset(arcsec_to_rad(30.0), 0.0, 0.0);
  (void)fusion.on_frame(0, head_frame(1, kT0_ns, base_from_ned, -Eigen::Vector3d::UnitZ(),
                                      Eigen::Vector3d::Zero(), {}, 3));
  const HeadFusion::Result r = fusion.on_frame(
      1, head_frame(1, kT0_ns, base_from_ned, Eigen::Vector3d::UnitY(), side_offset, {}, 4));
  ASSERT_EQ(r.fused.heads_used, 2);
  const Eigen::Matrix3d w0 = r.fused.heads[0].covariance_rad2.inverse();
  const Eigen::Matrix3d w1 = r.fused.heads[1].covariance_rad2.inverse();
  const Eigen::Vector3d e = (w0 + w1).ldlt().solve(w1 * side_offset);
  // A share of the offset strictly between none and all of it on that axis.
  EXPECT_GT(e.x(), 0.0);
  EXPECT_LT(e.x(), side_offset.x());
  const Eigen::Matrix3d expected = attitude::base_motion(e, 1.0) * base_from_ned;
  EXPECT_LT(
      attitude::attitude_error_rad(r.frame.solution.local_level.base_from_ned, expected).norm(),
      1e-9);
}

// The INS's rate (relative to NED) plus the Earth's is the inertial rate the heads' frames are
// turned by: against the truth of a ship turning at 2 deg/s about its down axis, the mean
// angular velocity of base_from_icrs over 20 ms. First order in the rotation over the
// interval: |r| |omega_e| dt / 2 = 3e-8 rad/s.
TEST(HeadFusion, BaseReferenceRateIsTheInertialRate) {
  const Eigen::Vector3d r(0.0, 0.0, deg_to_rad(2.0));
  const Eigen::Matrix3d ned_from_base_0 = level_truth().transpose();
  const double dt_s = 0.02;
  const Eigen::Matrix3d ned_from_base_1 = ned_from_base_0 * attitude::base_motion(-r, dt_s);
  const std::int64_t t1 = kT0_ns + static_cast<std::int64_t>(dt_s * 1e9);
  const Eigen::Matrix3d b0 =
      ned_from_base_0.transpose() * frames::ned_from_icrs(time_at(kT0_ns), kSite);
  const Eigen::Matrix3d b1 =
      ned_from_base_1.transpose() * frames::ned_from_icrs(time_at(t1), kSite);
  const frames::AngularVelocity truth = frames::mean_angular_velocity(
      b0, Eigen::Matrix3d::Identity(), b1, Eigen::Matrix3d::Identity(), dt_s);
  attitude::BaseReference base;
  base.ned_from_base = ned_from_base_0;
  base.rate_base_rad_s = r;
  const frames::AngularVelocity w = base_reference_rate(base, kSite, b0, 1e-6);
  EXPECT_LT((w.base_rad_s - truth.base_rad_s).norm(), 1e-7);
  // Without the Earth's part it would be 7.3e-5 rad/s off: the test sees it.
  EXPECT_GT((r - truth.base_rad_s).norm(), 5e-5);
  // Without a site: the Earth's axis as ICRS z (0.4 deg off the CIP): 5e-7 rad/s.
  EXPECT_LT(
      (base_reference_rate(base, std::nullopt, b0, 1e-6).base_rad_s - truth.base_rad_s).norm(),
      1e-6);
  EXPECT_DOUBLE_EQ(w.covariance_rad2_s2(1, 1), 1e-12);
}

// Frames 20 ms apart on a turning ship, with the INS on the frames: the fused attitude is the
// base's at the newest frame's time from the first fusion on (no track yet), both heads used.
// Without the INS the older head has no rate and drops out.
TEST(HeadFusion, FramesApartAreAlignedAtTheInsRate) {
  const Eigen::Vector3d r(0.0, 0.0, deg_to_rad(2.0));
  const Eigen::Matrix3d ned_from_base_0 = level_truth().transpose();
  const double dt_s = 0.02;
  const std::int64_t t1 = kT0_ns + static_cast<std::int64_t>(dt_s * 1e9);
  const Eigen::Matrix3d ned_from_base_1 = ned_from_base_0 * attitude::base_motion(-r, dt_s);
  attitude::BaseReference base0, base1;
  base0.ned_from_base = ned_from_base_0;
  base1.ned_from_base = ned_from_base_1;
  base0.rate_base_rad_s = base1.rate_base_rad_s = r;
  for (const bool with_ins : {true, false}) {
    HeadFusion fusion(two_heads());
    (void)fusion.on_frame(
        1, head_frame(1, kT0_ns, ned_from_base_0.transpose(), Eigen::Vector3d::UnitY(),
                      Eigen::Vector3d::Zero(), with_ins ? std::optional(base0) : std::nullopt, 5));
    const HeadFusion::Result res = fusion.on_frame(
        0, head_frame(1, t1, ned_from_base_1.transpose(), -Eigen::Vector3d::UnitZ(),
                      Eigen::Vector3d::Zero(), with_ins ? std::optional(base1) : std::nullopt, 6));
    ASSERT_TRUE(res.fused.valid);
    if (!with_ins) {
      EXPECT_EQ(res.fused.heads_used, 1);
      EXPECT_EQ(res.fused.heads[1].outcome, attitude::HeadOutcome::kNoRate);
      EXPECT_EQ(res.rate_source, HeadFusion::RateSource::kNone);
      continue;
    }
    EXPECT_EQ(res.rate_source, HeadFusion::RateSource::kBaseReference);
    EXPECT_EQ(res.fused.heads_used, 2) << res.fused.reason;
    EXPECT_EQ(res.fused.utc_ns, t1);
    const Eigen::Matrix3d truth =
        ned_from_base_1.transpose() * frames::ned_from_icrs(time_at(t1), kSite);
    // The rate's first-order error over 20 ms (above): 3e-8 rad/s x 0.02 s, far below 1e-8 rad.
    EXPECT_LT(attitude::attitude_error_rad(res.fused.base_from_icrs, truth).norm(), 1e-8);
    // Its 1 "/s sigma x 20 ms enters the covariance: the side head's roll share is above
    // the stars' alone.
    EXPECT_GT(res.fused.covariance_rad2.trace(), res.fused.star_covariance_rad2.trace());
  }
}

}  // namespace
}  // namespace startrack::daemon
