// Tests of core/attitude/base_attitude_series (and base_comparison, at the end): every refusal of a
// sample and of a lookup names its reason, the interpolation is on the rotation group (slerp) with
// the rate and the covariance it promises, and a burst of samples stays bounded.
#include "core/attitude/base_attitude_series.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <random>

#include "core/attitude/base_comparison.hpp"
#include "core/attitude/frames.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::attitude {
namespace {

constexpr std::int64_t kT0 = 1'766'380'800'000'000'000;  // 2025-12-22T05:20:00Z
constexpr std::int64_t kMs = 1'000'000;

BaseAttitudeSample sample_at(std::int64_t t_ns, const frames::BaseAngles& a,
                             double sigma_rad = deg_to_rad(0.01)) {
  BaseAttitudeSample s;
  s.utc_ns = t_ns;
  s.q_ned_from_base = Eigen::Quaterniond(frames::ned_from_base_of(a));
  s.sigma_rad = Eigen::Vector3d::Constant(sigma_rad);
  s.source = "ins-test";
  return s;
}

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return rotation_vector_of(Eigen::Quaterniond(a.transpose() * b)).norm();
}

TEST(BaseAttitudeSeries, InterpolatesOnTheRotationGroup) {
  // A ship turning at a constant rate about a tilted body axis: the exact attitude at any t is
  // R0 exp([w t x]); slerp between two samples reproduces it exactly (to rounding), while
  // averaging Euler angles would not (a roll of 10 deg couples heading and pitch).
  const Eigen::Matrix3d r0 =
      frames::ned_from_base_of({deg_to_rad(350.0), deg_to_rad(3.0), deg_to_rad(10.0)});
  const Eigen::Vector3d w(0.05, -0.02, 0.2);  // rad/s, base frame
  auto truth = [&](double t_s) {
    return Eigen::Matrix3d(r0 * Eigen::AngleAxisd(w.norm() * t_s, w.normalized()));
  };
  BaseAttitudeSeries series;
  for (int i = 0; i <= 10; ++i) {
    BaseAttitudeSample s;
    s.utc_ns = kT0 + i * 20 * kMs;
    s.q_ned_from_base = Eigen::Quaterniond(truth(i * 0.02));
    s.sigma_rad = Eigen::Vector3d(1e-4, 2e-4, 8e-4);
    s.source = "ins-test";
    ASSERT_EQ(series.add(s, s.utc_ns).refusal, SampleRefusal::kNone);
  }
  const LookupResult r = series.at(kT0 + 57 * kMs);  // between samples 2 (40 ms) and 3 (60 ms)
  ASSERT_TRUE(r.reference) << r.reason;
  EXPECT_LT(angle_between(r.reference->ned_from_base, truth(0.057)), 1e-12);
  EXPECT_LT((r.reference->rate_base_rad_s - w).norm(), 1e-10);
  EXPECT_EQ(r.reference->source, "ins-test");
  // The covariance: the samples' diag(sigma^2), turned by at most 4 mrad: the diagonal within
  // 1 % of the stated variances.
  EXPECT_NEAR(r.reference->covariance_rad2(0, 0), 1e-8, 1e-10);
  EXPECT_NEAR(r.reference->covariance_rad2(2, 2), 64e-8, 64e-10);
  // Crossing north (heading 350 -> 10 deg) takes the short way: halfway is 0, not 180.
  BaseAttitudeSeries across;
  across.add(sample_at(kT0, {deg_to_rad(350.0), 0.0, 0.0}), kT0);
  across.add(sample_at(kT0 + 100 * kMs, {deg_to_rad(10.0), 0.0, 0.0}), kT0);
  const LookupResult mid = across.at(kT0 + 50 * kMs);
  ASSERT_TRUE(mid.reference);
  EXPECT_LT(angle_between(mid.reference->ned_from_base, Eigen::Matrix3d::Identity()), 1e-12);
  // The rate: 20 deg in 0.1 s about base z (level) = +200 deg/s.
  EXPECT_NEAR(mid.reference->rate_base_rad_s.z(), deg_to_rad(200.0), 1e-9);
}

TEST(BaseAttitudeSeries, RefusesBadSamplesWithTheirReason) {
  BaseAttitudeSeries series;
  ASSERT_EQ(series.add(sample_at(kT0, {}), kT0).refusal, SampleRefusal::kNone);

  BaseAttitudeSample nan = sample_at(kT0 + 20 * kMs, {});
  nan.q_ned_from_base.x() = std::numeric_limits<double>::quiet_NaN();
  const SampleResult r_nan = series.add(nan, kT0);
  EXPECT_EQ(r_nan.refusal, SampleRefusal::kNonFinite);
  EXPECT_NE(r_nan.reason.find("non-finite"), std::string::npos) << r_nan.reason;
  EXPECT_NE(r_nan.reason.find("ins-test"), std::string::npos) << r_nan.reason;

  BaseAttitudeSample inf_sigma = sample_at(kT0 + 20 * kMs, {});
  inf_sigma.sigma_rad.y() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(series.add(inf_sigma, kT0).refusal, SampleRefusal::kNonFinite);

  BaseAttitudeSample big = sample_at(kT0 + 20 * kMs, {});
  big.q_ned_from_base.coeffs() *= 2.0;  // |q| = 2: no attitude
  const SampleResult r_big = series.add(big, kT0);
  EXPECT_EQ(r_big.refusal, SampleRefusal::kNotRotation);
  EXPECT_NE(r_big.reason.find("norm 2"), std::string::npos) << r_big.reason;
  BaseAttitudeSample zero = sample_at(kT0 + 20 * kMs, {});
  zero.q_ned_from_base.coeffs().setZero();
  EXPECT_EQ(series.add(zero, kT0).refusal, SampleRefusal::kNotRotation);

  EXPECT_EQ(series.add(sample_at(kT0 + 20 * kMs, {}, 0.0), kT0).refusal, SampleRefusal::kBadSigma);
  EXPECT_EQ(series.add(sample_at(kT0 + 20 * kMs, {}, -1e-4), kT0).refusal,
            SampleRefusal::kBadSigma);

  EXPECT_EQ(series.add(sample_at(kT0, {}), kT0).refusal, SampleRefusal::kOutOfOrder);  // duplicate
  EXPECT_EQ(series.add(sample_at(kT0 - kMs, {}), kT0).refusal, SampleRefusal::kOutOfOrder);

  // 1 s is allowed ahead of the receiver's clock; 1.5 s is not.
  const SampleResult r_future = series.add(sample_at(kT0 + 1500 * kMs, {}), kT0);
  EXPECT_EQ(r_future.refusal, SampleRefusal::kFuture);
  EXPECT_NE(r_future.reason.find("1.5 s ahead"), std::string::npos) << r_future.reason;

  EXPECT_EQ(series.size(), 1u);  // nothing refused was kept
  // A quaternion slightly off unit norm (rounding in the source) is taken, normalised.
  BaseAttitudeSample near = sample_at(kT0 + 20 * kMs, {});
  near.q_ned_from_base.coeffs() *= 1.0 + 1e-5;
  EXPECT_EQ(series.add(near, kT0).refusal, SampleRefusal::kNone);
}

TEST(BaseAttitudeSeries, RefusesLookupsItCannotAnswer) {
  BaseAttitudeSeries series;
  EXPECT_EQ(series.at(kT0).refusal, LookupRefusal::kNoSamples);
  EXPECT_FALSE(series.at(kT0).reference);
  series.add(sample_at(kT0, {}), kT0);
  series.add(sample_at(kT0 + 20 * kMs, {}), kT0);
  series.add(sample_at(kT0 + 620 * kMs, {}), kT0);  // a 0.6 s gap (allowed 0.25 s)

  const LookupResult gap = series.at(kT0 + 300 * kMs);
  EXPECT_EQ(gap.refusal, LookupRefusal::kGap);
  EXPECT_FALSE(gap.reference);
  EXPECT_NE(gap.reason.find("gap of 0.6 s"), std::string::npos) << gap.reason;

  EXPECT_EQ(series.at(kT0 - 10 * kMs).refusal, LookupRefusal::kBeforeOldest);
  // After the newest: held up to 50 ms, then refused, and stale beyond 1 s.
  EXPECT_TRUE(series.at(kT0 + 660 * kMs).reference);
  const LookupResult beyond = series.at(kT0 + 720 * kMs);
  EXPECT_EQ(beyond.refusal, LookupRefusal::kBeyondNewest);
  EXPECT_NE(beyond.reason.find("no extrapolation"), std::string::npos) << beyond.reason;
  const LookupResult stale = series.at(kT0 + 2620 * kMs);
  EXPECT_EQ(stale.refusal, LookupRefusal::kStale);
  EXPECT_NE(stale.reason.find("stale"), std::string::npos) << stale.reason;
  EXPECT_NE(stale.reason.find("2 s before the frame"), std::string::npos) << stale.reason;
}

TEST(BaseAttitudeSeries, HoldGrowsTheCovarianceByTheMotion) {
  BaseAttitudeSeries series;
  series.add(sample_at(kT0, {0.0, 0.0, 0.0}), kT0);
  series.add(sample_at(kT0 + 20 * kMs, {0.0, 0.0, deg_to_rad(0.2)}), kT0);  // 10 deg/s roll
  const LookupResult held = series.at(kT0 + 50 * kMs);                      // 30 ms hold
  ASSERT_TRUE(held.reference);
  const double moved = deg_to_rad(10.0) * 0.03;
  const double sigma = deg_to_rad(0.01);
  EXPECT_NEAR(held.reference->covariance_rad2(0, 0), sigma * sigma + moved * moved, 1e-12);
  EXPECT_NEAR(held.reference->rate_base_rad_s.x(), deg_to_rad(10.0), 1e-9);
}

// smoothed_at on a rolling, turning ship (roll 10 deg / 9 s, pitch 3 deg / 7 s, heading
// 2 deg/s): 50 Hz samples, white noise in base axes as the series' convention states it
// (sigma 0.01, 0.01, 0.05 deg). Frames every 0.5 s, so their +-0.25 s windows share no
// sample and the errors are independent.
frames::BaseAngles rolling_ship_at(double t_s) {
  return {deg_to_rad(30.0 + 2.0 * t_s), deg_to_rad(3.0) * std::sin(kTwoPi * t_s / 7.0),
          deg_to_rad(10.0) * std::sin(kTwoPi * t_s / 9.0)};
}

Eigen::Matrix3d rolling_ship(double t_s) {
  return frames::ned_from_base_of(rolling_ship_at(t_s));
}

// The true rate (base axes) from the exact attitudes 1 ms apart.
Eigen::Vector3d rolling_ship_rate(double t_s) {
  return rotation_vector_of(
             Eigen::Quaterniond(rolling_ship(t_s - 5e-4).transpose() * rolling_ship(t_s + 5e-4))) /
         1e-3;
}

BaseAttitudeSeries rolling_ship_series(double duration_s, const Eigen::Vector3d& sigma_rad,
                                       std::uint64_t seed) {
  BaseAttitudeLimits limits;
  limits.max_span_s = duration_s + 10.0;
  limits.max_samples = 100000;
  BaseAttitudeSeries series(limits);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int i = 0; i <= static_cast<int>(duration_s * 50.0); ++i) {
    const Eigen::Vector3d n(sigma_rad.x() * normal(rng), sigma_rad.y() * normal(rng),
                            sigma_rad.z() * normal(rng));
    BaseAttitudeSample s;
    s.utc_ns = kT0 + i * 20 * kMs;
    const Eigen::Matrix3d noise =
        n.norm() > 0.0 ? Eigen::AngleAxisd(n.norm(), n.normalized()).toRotationMatrix()
                       : Eigen::Matrix3d::Identity();
    s.q_ned_from_base = Eigen::Quaterniond(rolling_ship(i / 50.0) * noise);
    s.sigma_rad = sigma_rad.cwiseMax(1e-9);
    s.source = "ins-test";
    EXPECT_EQ(series.add(s, s.utc_ns).refusal, SampleRefusal::kNone);
  }
  return series;
}

// The error dtheta (base axes) of a reference: ned_from_base_reported = true exp([dtheta x]).
Eigen::Vector3d error_of(const BaseReference& r, double t_s) {
  return rotation_vector_of(Eigen::Quaterniond(rolling_ship(t_s).transpose() * r.ned_from_base));
}

TEST(BaseAttitudeSeries, SmoothingFollowsARollingShipExactly) {
  // Exact samples: only the local cubic's model error is left (w^4 |theta''''| / 280, 0.12"
  // here, for the attitude; ~1e-4 rad/s for the rate). A quadratic fails: 0.65" (the window
  // off its centre, above).
  const BaseAttitudeSeries series = rolling_ship_series(60.0, Eigen::Vector3d::Zero(), 1);
  double worst_arcsec = 0.0, worst_rate = 0.0;
  for (int k = 2; k < 118; ++k) {
    const double t_s = 0.5 * k + 0.009;  // between samples: a window 9 ms off its centre
    const LookupResult r = series.smoothed_at(kT0 + std::llround(t_s * 1e9), 0.25);
    ASSERT_TRUE(r.reference) << r.reason;
    worst_arcsec = std::max(worst_arcsec, rad_to_arcsec(error_of(*r.reference, t_s).norm()));
    worst_rate =
        std::max(worst_rate, (r.reference->rate_base_rad_s - rolling_ship_rate(t_s)).norm());
  }
  EXPECT_LT(worst_arcsec, 0.3);
  EXPECT_LT(worst_rate, 5e-4);
}

TEST(BaseAttitudeSeries, SmoothingReducesWhiteNoiseAndSaysSo) {
  const Eigen::Vector3d sigma(deg_to_rad(0.01), deg_to_rad(0.01), deg_to_rad(0.05));
  const BaseAttitudeSeries series = rolling_ship_series(201.0, sigma, 7);
  constexpr int kFrames = 400;
  Eigen::Vector3d sum2_smoothed = Eigen::Vector3d::Zero(), sum2_plain = Eigen::Vector3d::Zero(),
                  sum_normalised2 = Eigen::Vector3d::Zero();
  double sum2_rate_smoothed = 0.0, sum2_rate_plain = 0.0;
  for (int k = 1; k <= kFrames; ++k) {
    const double t_s = 0.5 * k;  // on a sample: the interpolation is that sample
    const std::int64_t t_ns = kT0 + std::llround(t_s * 1e9);
    const LookupResult smoothed = series.smoothed_at(t_ns, kCalibrationHalfWindowS);
    const LookupResult plain = series.at(t_ns);
    ASSERT_TRUE(smoothed.reference && plain.reference);
    const Eigen::Vector3d e = error_of(*smoothed.reference, t_s);
    sum2_smoothed += e.cwiseAbs2();
    sum2_plain += error_of(*plain.reference, t_s).cwiseAbs2();
    sum_normalised2 += e.cwiseAbs2().cwiseQuotient(smoothed.reference->covariance_rad2.diagonal());
    sum2_rate_smoothed +=
        (smoothed.reference->rate_base_rad_s - rolling_ship_rate(t_s)).squaredNorm();
    sum2_rate_plain += (plain.reference->rate_base_rad_s - rolling_ship_rate(t_s)).squaredNorm();
  }
  for (int a = 0; a < 3; ++a) {
    // 26 samples in +-0.25 s: the intercept of a quadratic fit has ~1.5 / sqrt(26) = 0.29 of
    // one sample's sigma. 400 independent frames know an RMS to sqrt(1/800) = 3.5 %: 0.4 is
    // far outside the test's noise, and far below 1 (the interpolation).
    EXPECT_LT(std::sqrt(sum2_smoothed(a) / sum2_plain(a)), 0.4) << "axis " << a;
    // Honest: the mean of e^2 / var is 1 with the stated sigmas; the chi-square scaling when
    // above 1 (26 - 3 degrees of freedom) brings its expectation to ~0.87; 400 frames: +-7 %
    // (1 sigma). A covariance of the interpolated sample (x12 too large) or of a window
    // assumed correlated fails the lower bound; one not scaled by the window fails the upper.
    const double mean_normalised = sum_normalised2(a) / kFrames;
    EXPECT_GT(mean_normalised, 0.65) << "axis " << a;
    EXPECT_LT(mean_normalised, 1.2) << "axis " << a;
  }
  // The rate: at() differences two samples (sqrt(2) sigma / 20 ms: 3.5 deg/s on the heading);
  // the fit's slope has ~sigma / sqrt(sum tau^2) = sigma / 0.74 s: ~1/50 of it.
  EXPECT_LT(std::sqrt(sum2_rate_smoothed / sum2_rate_plain), 0.1);
}

TEST(BaseAttitudeSeries, SmoothingFallsBackToTheInterpolationAtTheEnds) {
  const BaseAttitudeSeries series = rolling_ship_series(2.0, Eigen::Vector3d::Zero(), 1);
  for (const double t_s : {0.01, 1.99}) {  // 1 sample on one side of the frame
    const std::int64_t t_ns = kT0 + std::llround(t_s * 1e9);
    const LookupResult s = series.smoothed_at(t_ns, 0.25), p = series.at(t_ns);
    ASSERT_TRUE(s.reference && p.reference);
    EXPECT_TRUE(s.reference->ned_from_base.isApprox(p.reference->ned_from_base, 0.0));
    EXPECT_TRUE(s.reference->covariance_rad2.isApprox(p.reference->covariance_rad2, 0.0));
  }
  // Window 0: the interpolation; a refusal passes through.
  const std::int64_t mid = kT0 + 1'001 * kMs;
  EXPECT_TRUE(series.smoothed_at(mid, 0.0).reference->ned_from_base.isApprox(
      series.at(mid).reference->ned_from_base, 0.0));
  EXPECT_EQ(series.smoothed_at(kT0 - kMs, 0.25).refusal, LookupRefusal::kBeforeOldest);
}

// A burst of 10,000 samples at 10 kHz: the series keeps at most max_samples, each add is
// cheap (the whole burst well under a second even under a sanitizer on a loaded machine),
// and lookups still answer inside what is kept.
TEST(BaseAttitudeSeries, ABurstStaysBounded) {
  BaseAttitudeLimits limits;
  limits.max_samples = 512;
  BaseAttitudeSeries series(limits);
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 10'000; ++i) {
    const std::int64_t t = kT0 + i * 100'000;  // every 0.1 ms
    ASSERT_EQ(series.add(sample_at(t, {1e-4 * i, 0.0, 0.0}), t).refusal, SampleRefusal::kNone);
    ASSERT_LE(series.size(), 512u);
  }
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(elapsed_s, 2.0);
  EXPECT_EQ(series.size(), 512u);
  const std::int64_t newest = kT0 + 9'999 * 100'000;
  EXPECT_EQ(series.newest_ns(), newest);
  const LookupResult r = series.at(newest - 5'050'000);  // 50.5 samples back
  ASSERT_TRUE(r.reference) << r.reason;
  EXPECT_NEAR(frames::base_angles_of(r.reference->ned_from_base).yaw_rad, 1e-4 * (9'999 - 50.5),
              1e-9);
  EXPECT_EQ(series.at(kT0).refusal, LookupRefusal::kBeforeOldest);  // dropped
  // The span bound: samples older than max_span_s before the newest are dropped too.
  BaseAttitudeSeries spanned;
  for (int i = 0; i < 100; ++i)
    spanned.add(sample_at(kT0 + i * 200 * kMs, {}), kT0 + i * 200 * kMs);
  EXPECT_EQ(spanned.size(), 51u);  // 10 s at 5 Hz, both ends
}

TEST(BaseAttitudeSeries, RefusesBadLimits) {
  BaseAttitudeLimits limits;
  limits.max_gap_s = 0.0;
  EXPECT_THROW(BaseAttitudeSeries{limits}, InputError);
  limits = {};
  limits.max_samples = 1;
  EXPECT_THROW(BaseAttitudeSeries{limits}, InputError);
}

}  // namespace
}  // namespace startrack::attitude

// Tests of core/attitude/base_comparison: star minus INS per Euler angle.

namespace startrack::attitude {
namespace {

// An INS whose heading reads 0.1 deg too much, on a ship rolled 10 deg and pitched 3 deg:
// star minus INS is exactly -0.1 deg of yaw and nothing else (a rotation vector in the base
// frame would have shared it between z and y); its sigma is the two sigmas in quadrature.
TEST(StarMinusBase, AHeadingBiasIsAYawDifferenceAtAnyRoll) {
  const frames::BaseAngles truth{deg_to_rad(123.0), deg_to_rad(3.0), deg_to_rad(10.0)};
  frames::LocalLevelAttitude star;
  star.base_from_ned = frames::ned_from_base_of(truth).transpose();
  star.covariance_rad2 = Eigen::Vector3d::Constant(std::pow(arcsec_to_rad(10.0), 2)).asDiagonal();
  BaseReference ins;
  ins.ned_from_base =
      frames::ned_from_base_of({truth.yaw_rad + deg_to_rad(0.1), truth.pitch_rad, truth.roll_rad});
  ins.covariance_rad2 =
      Eigen::Vector3d(std::pow(deg_to_rad(0.01), 2), std::pow(deg_to_rad(0.01), 2),
                      std::pow(deg_to_rad(0.05), 2))
          .asDiagonal();
  const StarMinusBase d = star_minus_base(star, ins);
  EXPECT_NEAR(d.yaw_pitch_roll_rad.x(), -deg_to_rad(0.1), 1e-12);
  EXPECT_NEAR(d.yaw_pitch_roll_rad.y(), 0.0, 1e-12);
  EXPECT_NEAR(d.yaw_pitch_roll_rad.z(), 0.0, 1e-12);
  // Yaw's sigma: the INS heading sigma (about base z, ~ NED down at 10 deg roll: cos 10 deg
  // mixes in at most 2% of the others) with the stars' 10": 0.0504 deg, to 3%.
  EXPECT_NEAR(d.sigma_rad.x(), std::hypot(deg_to_rad(0.05), arcsec_to_rad(10.0)),
              0.03 * deg_to_rad(0.05));
  // Across north: 359.95 vs 0.05 deg is -0.1 deg, not 359.9.
  star.base_from_ned = frames::ned_from_base_of({deg_to_rad(359.95), 0.0, 0.0}).transpose();
  ins.ned_from_base = frames::ned_from_base_of({deg_to_rad(0.05), 0.0, 0.0});
  EXPECT_NEAR(star_minus_base(star, ins).yaw_pitch_roll_rad.x(), -deg_to_rad(0.1), 1e-12);
}

}  // namespace
}  // namespace startrack::attitude
