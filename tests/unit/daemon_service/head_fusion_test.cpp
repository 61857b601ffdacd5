// daemon/service/head_fusion: the fused sample of two heads (issue 16 items 2 and 5): its
// yaw/pitch/roll (the sensor's local level, as a single head's), the time alignment at the
// INS's body rate when the frames carry a base reference, by interpolation through each
// head's own frames without one (the fused times, a head dropping out and rejoining).
// Noise-free synthetic frames (sigma 1e-6 rad per star): every tolerance below is the
// first-order error of the model it checks, stated where it is used.
#include "daemon/service/head_fusion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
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
  // Frames at one time: the second head's frame adds it to the sample at that time.
  const std::vector<HeadFusion::Result> rs = fusion.on_frame(
      1, head_frame(1, kT0_ns, base_from_ned, Eigen::Vector3d::UnitY(), common, {}, 2));
  ASSERT_EQ(rs.size(), 1u);
  const HeadFusion::Result& r = rs.back();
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
  const std::vector<HeadFusion::Result> rs = fusion.on_frame(
      1, head_frame(1, kT0_ns, base_from_ned, Eigen::Vector3d::UnitY(), side_offset, {}, 4));
  ASSERT_EQ(rs.size(), 1u);
  const HeadFusion::Result& r = rs.back();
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
// base's at the newest frame's time from the first fusion on, both heads used. Without the
// INS nothing is fused at the newest time (that would be extrapolating the older head): the
// interpolation waits for frames around it.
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
    const std::vector<HeadFusion::Result> rs = fusion.on_frame(
        0, head_frame(1, t1, ned_from_base_1.transpose(), -Eigen::Vector3d::UnitZ(),
                      Eigen::Vector3d::Zero(), with_ins ? std::optional(base1) : std::nullopt, 6));
    if (!with_ins) {
      EXPECT_TRUE(rs.empty());
      continue;
    }
    ASSERT_EQ(rs.size(), 1u);
    const HeadFusion::Result& res = rs.back();
    ASSERT_TRUE(res.fused.valid);
    EXPECT_EQ(res.alignment, HeadFusion::Alignment::kBaseReference);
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

// The ship turning at 2 deg/s about its down axis and 0.5 deg/s about its bow: base_from_icrs
// at t (s after kT0).
Eigen::Matrix3d turning_base_from_ned(double t_s) {
  const Eigen::Vector3d r(deg_to_rad(0.5), 0.0, deg_to_rad(2.0));
  return (level_truth().transpose() * attitude::base_motion(-r, t_s)).transpose();
}
std::int64_t at_s(double t_s) {
  return kT0_ns + static_cast<std::int64_t>(std::llround(t_s * 1e9));
}
Eigen::Matrix3d turning_truth(double t_s) {
  return turning_base_from_ned(t_s) * frames::ned_from_icrs(time_at(at_s(t_s)), kSite);
}

// One head's frame of the turning ship (no INS), or blinded (not identified, no stars).
ProcessedFrame turning_frame(std::size_t head, double t_s, bool blinded = false) {
  ProcessedFrame f = head_frame(
      static_cast<std::uint64_t>(std::llround(t_s * 100)), at_s(t_s), turning_base_from_ned(t_s),
      head == 0 ? Eigen::Vector3d(-Eigen::Vector3d::UnitZ())
                : Eigen::Vector3d(Eigen::Vector3d::UnitY()),
      Eigen::Vector3d::Zero(), std::nullopt,
      static_cast<unsigned>(std::llround(t_s * 100) + 7 * static_cast<long>(head)));
  if (blinded) {
    f.solution.status = solve::SolveStatus::kNotIdentified;
    f.solution.matched.clear();
  }
  return f;
}

// Noise-free frames of a turning ship (a constant turn in NED, the Earth's rotation beside
// it): through three frames the interpolation leaves the third-order term of the rotation,
// ~|w_e| |w|^2 dt^3 < 1e-12 rad here; the bound is the Wahba solver's rounding, 1e-9 rad
// (measured: ~1e-11). An extrapolation over 20 ms would miss 2 deg/s x 0.02 s = 7e-4 rad.
constexpr double kInterpolationTolerance_rad = 1e-9;

// Without an INS: zenith at 10 Hz, side at 5 Hz 20 ms later. The fusion interpolates (never
// extrapolates): each frame time is fused once both heads bracket it, in time order, the side
// head interpolated at the zenith frames' times and the zenith head at the side's; the
// sample is published one frame period after its time (the latency), on the truth.
TEST(HeadFusion, WithoutInsTheHeadsAreInterpolatedAtTheFrameTimes) {
  HeadFusion fusion(two_heads());
  struct In {
    std::size_t head;
    double t_s;
  };
  const std::vector<In> in = {{0, 0.0}, {1, 0.02}, {0, 0.1}, {0, 0.2}, {1, 0.22}, {0, 0.3},
                              {0, 0.4}, {1, 0.42}, {0, 0.5}, {0, 0.6}, {1, 0.62}, {0, 0.7}};
  std::vector<std::pair<double, HeadFusion::Result>> out;  // (arrival time of the trigger, sample)
  for (const In& i : in) {
    for (const HeadFusion::Result& r : fusion.on_frame(i.head, turning_frame(i.head, i.t_s)))
      out.emplace_back(i.t_s, r);
  }
  std::vector<std::int64_t> times;
  for (const auto& [arrival, r] : out) times.push_back(r.fused.utc_ns);
  // 0: the zenith head alone (no side frame yet); 0.1 and 0.2: the side head has two frames
  // only (0.02, 0.22): zenith alone; from 0.22 on every frame time with both heads.
  const std::vector<std::int64_t> want = {at_s(0.0),  at_s(0.02), at_s(0.1), at_s(0.2),
                                          at_s(0.22), at_s(0.3),  at_s(0.4), at_s(0.42),
                                          at_s(0.5),  at_s(0.6),  at_s(0.62)};
  ASSERT_EQ(times, want);
  for (const auto& [arrival, r] : out) {
    const double t_s = 1e-9 * static_cast<double>(r.fused.utc_ns - kT0_ns);
    ASSERT_TRUE(r.fused.valid) << t_s << ": " << r.fused.reason;
    EXPECT_EQ(r.alignment, HeadFusion::Alignment::kInterpolation);
    EXPECT_EQ(r.frame.info.utc_mid_exposure_ns, r.fused.utc_ns);
    EXPECT_LT(attitude::attitude_error_rad(r.fused.base_from_icrs, turning_truth(t_s)).norm(),
              kInterpolationTolerance_rad)
        << "at " << t_s << " s";
    // Published when the frame after it is in: at most one frame period of the slower head.
    EXPECT_LE(arrival - t_s, 0.2 + 1e-9) << t_s;
    if (t_s < 0.21) continue;
    EXPECT_EQ(r.fused.heads_used, 2) << t_s << ": " << r.fused.reason;
    // The head without a frame at this time is the interpolated one.
    const bool zenith_time = std::abs(std::remainder(t_s, 0.1)) < 1e-6;
    const attitude::HeadContribution& interpolated = r.fused.heads[zenith_time ? 1 : 0];
    EXPECT_EQ(interpolated.alignment, attitude::HeadAlignment::kInterpolated) << t_s;
    EXPECT_GT(interpolated.lead_s, 0.0);
  }
  // The Attitude's latency counts from the fusion time: 0.62 published at the 0.7 frame.
  const dds::Attitude a = fused_attitude_message(out.back().second, turning_frame(0, 0.7), "s", 2);
  EXPECT_NEAR(1e-9 * static_cast<double>(a.latency_ns), 0.08, 1e-6);
}

// A head lost (frames stop: a pulled cable) or blinded (frames not identified) drops out of
// the fusion, which goes on from the other head at every one of its frames, within one frame
// period of the head's frame (lost: the wait kLateFramePeriods for the head's frame;
// blinded: at once), and the head rejoins when its frames return (three frames to
// interpolate through).
TEST(HeadFusion, AHeadThatDropsOutDoesNotStopTheFusionAndRejoins) {
  for (const bool blinded : {false, true}) {
    SCOPED_TRACE(blinded ? "blinded" : "lost");
    HeadFusion fusion(two_heads());
    std::vector<std::pair<double, HeadFusion::Result>> out;
    // Both heads at 10 Hz, the side head 20 ms after the zenith; the side head out over
    // (1.05, 2.0).
    for (int k = 0; k <= 30; ++k) {
      const double tz = 0.1 * k;
      for (const HeadFusion::Result& r : fusion.on_frame(0, turning_frame(0, tz)))
        out.emplace_back(tz, r);
      const double ts = tz + 0.02;
      const bool out_of_it = ts > 1.05 && ts < 2.0;
      if (out_of_it && !blinded) continue;
      for (const HeadFusion::Result& r : fusion.on_frame(1, turning_frame(1, ts, out_of_it)))
        out.emplace_back(ts, r);
    }
    std::map<std::int64_t, std::pair<double, HeadFusion::Result>> by_time;
    std::int64_t previous = 0;
    for (const auto& e : out) {
      // Fusion times only go forward (a repeat adds a head to the last one).
      EXPECT_GE(e.second.fused.utc_ns, previous);
      previous = e.second.fused.utc_ns;
      by_time[e.second.fused.utc_ns] = e;
      ASSERT_TRUE(e.second.fused.valid) << e.second.fused.reason;
      const double t_s = 1e-9 * static_cast<double>(e.second.fused.utc_ns - kT0_ns);
      EXPECT_LT(
          attitude::attitude_error_rad(e.second.fused.base_from_icrs, turning_truth(t_s)).norm(),
          kInterpolationTolerance_rad)
          << t_s;
    }
    // Every zenith frame while the side head is out: a fused sample at its time, the zenith
    // head alone (the side head has no frame after it), flagged, within one frame period of
    // the frame's arrival (lost) or at it (blinded).
    for (int k = 11; k <= 19; ++k) {
      const double tz = 0.1 * k;
      const auto it = by_time.find(at_s(tz));
      ASSERT_NE(it, by_time.end()) << "no fused sample at " << tz;
      const HeadFusion::Result& r = it->second.second;
      EXPECT_EQ(r.fused.contributing(), std::vector<std::string>{"zenith"}) << tz;
      EXPECT_NE(r.fused.heads[1].outcome, attitude::HeadOutcome::kUsed);
      EXPECT_LE(it->second.first - tz, (blinded ? 0.02 : 0.1) + 1e-9) << tz;
      EXPECT_NE(fused_attitude_message(r, r.frame, "s", 2).reason[0], '\0');
    }
    // Back: both heads again from the side head's third frame on (2.02, 2.12, 2.22: the time
    // 2.2 is bracketed), and at every frame time after it.
    for (const auto& [t, e] : by_time) {
      const double t_s = 1e-9 * static_cast<double>(t - kT0_ns);
      if (t_s > 2.2 - 1e-6 && t_s < 2.92) {
        EXPECT_EQ(e.second.fused.heads_used, 2) << t_s << ": " << e.second.fused.reason;
      }
    }
    EXPECT_TRUE(by_time.count(at_s(2.2)) && by_time.count(at_s(2.22)) && by_time.count(at_s(2.9)));
  }
}

}  // namespace
}  // namespace startrack::daemon
