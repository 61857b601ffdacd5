// Tests of core/attitude/base_attitude_series: every refusal of a sample and of a lookup names
// its reason, the interpolation is on the rotation group (slerp) with the rate and the
// covariance it promises, and a burst of samples stays bounded.
#include "core/attitude/base_attitude_series.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>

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
