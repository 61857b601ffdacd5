#include "core/attitude/fusion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <random>
#include <vector>

#include <Eigen/Dense>

#include "core/attitude/frames.hpp"
#include "core/attitude/wahba.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

// Synthetic stars (no pixels) seen by heads of a 2 deg field on one base: head-frame
// directions within the field about head -z, references from the true attitude, isotropic
// Gaussian noise of the stated sigma perpendicular to each direction (the noise model of
// core/attitude/wahba.hpp). Chi-square bounds: over N trials the sum of e^T P^-1 e is
// chi-square with 3N dof (mean 3N, sd sqrt(6N)); 4.5 sd is a two-sided probability of 7e-6
// for a correct covariance, and the seeds are fixed, so the tests are deterministic.

namespace startrack::attitude {
namespace {

constexpr std::int64_t kT0_ns = 1'800'000'000'000'000'000;  // 2027-01-15, any instant will do

Eigen::Matrix3d random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  return Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng))
      .normalized()
      .toRotationMatrix();
}

Eigen::Vector3d perturb(const Eigen::Vector3d& b, double sigma_rad, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, sigma_rad);
  const Eigen::Vector3d e1 = b.unitOrthogonal();
  const Eigen::Vector3d e2 = b.cross(e1);
  return (b + normal(rng) * e1 + normal(rng) * e2).normalized();
}

Eigen::Matrix3d rot_x(double angle_rad) {
  return Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitX()).toRotationMatrix();
}

// A small rotation exp([v x]).
Eigen::Matrix3d small_turn(const Eigen::Vector3d& v) {
  return v.norm() == 0.0 ? Eigen::Matrix3d::Identity()
                         : Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix();
}

// A head of the seed's 2 deg field seeing `count` stars with noise `noise_rad` (stated sigma
// `stated_rad`, = noise by default) while the base's attitude is `base_from_icrs`.
// `true_base_from_head` is where it really sits; the observation states `base_from_head`.
HeadObservation observe(std::mt19937_64& rng, const std::string& id,
                        const Eigen::Matrix3d& base_from_head,
                        const Eigen::Matrix3d& base_from_icrs, int count, double noise_rad,
                        std::int64_t t_ns,
                        const std::optional<Eigen::Matrix3d>& true_base_from_head = std::nullopt,
                        double stated_rad = 0.0) {
  HeadObservation h;
  h.head = id;
  h.base_from_head = base_from_head;
  h.utc_mid_exposure_ns = t_ns;
  const Eigen::Matrix3d head_from_icrs =
      true_base_from_head.value_or(base_from_head).transpose() * base_from_icrs;
  std::uniform_real_distribution<double> u(-std::tan(deg_to_rad(1.0)), std::tan(deg_to_rad(1.0)));
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d d = Eigen::Vector3d(u(rng), u(rng), -1.0).normalized();
    h.stars.push_back({perturb(d, noise_rad, rng), head_from_icrs.transpose() * d,
                       stated_rad > 0.0 ? stated_rad : noise_rad});
  }
  return h;
}

const Eigen::Matrix3d kHeadUp = Eigen::Matrix3d::Identity();  // boresight base -z
const Eigen::Matrix3d kHeadSide = rot_x(deg_to_rad(90.0));    // boresight base +y: 90 deg away
const double kSigma = arcsec_to_rad(1.0);                     // ~0.15 px of the seed's 7"/px

double chi_square(const Eigen::Vector3d& e, const Eigen::Matrix3d& p) {
  return e.dot(p.inverse() * e);
}

// Two heads 90 deg apart: the fused covariance matches the scatter of the fused errors
// (chi-square over 2000 trials, and per axis), with per-star sigmas of mixed size.
TEST(Fusion, CovarianceConsistentWithScatterChiSquare) {
  std::mt19937_64 rng(16);
  FusionOptions options;
  options.scale_by_residuals = false;  // the stated sigmas are right: test them unscaled
  constexpr int kTrials = 2000;
  double sum = 0.0;
  Eigen::Vector3d per_axis = Eigen::Vector3d::Zero();
  for (int t = 0; t < kTrials; ++t) {
    const Eigen::Matrix3d truth = random_rotation(rng);
    std::vector<HeadObservation> heads = {
        observe(rng, "up", kHeadUp, truth, 12, kSigma, kT0_ns),
        observe(rng, "side", kHeadSide, truth, 8, 2.0 * kSigma, kT0_ns)};
    const FusedAttitude f = fuse_heads(heads, kT0_ns, std::nullopt, options);
    ASSERT_TRUE(f.valid) << f.reason;
    ASSERT_EQ(f.heads_used, 2);
    const Eigen::Vector3d e = attitude_error_rad(f.base_from_icrs, truth);
    sum += chi_square(e, f.covariance_rad2);
    for (int k = 0; k < 3; ++k) per_axis[k] += e[k] * e[k] / f.covariance_rad2(k, k);
  }
  const double dof = 3.0 * kTrials;
  EXPECT_NEAR(sum, dof, 4.5 * std::sqrt(2.0 * dof));
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(per_axis[k], kTrials, 4.5 * std::sqrt(2.0 * kTrials)) << "axis " << k;
  }
}

// One 2 deg head measures roll about its boresight ~75x worse than across it; a second head
// 90 deg away measures that roll across ITS boresight, so the fused roll about head 1's
// boresight (base z) is far better: predicted sigma at least 20x smaller than head 1 alone,
// the measured RMS error agrees with the predicted sigma (within 10 %: 1000 trials give the
// RMS to 2.2 %), and the cross axes are not worse than head 1's alone.
TEST(Fusion, RollAboutOneBoresightFarBetterThanOneHead) {
  std::mt19937_64 rng(17);
  constexpr int kTrials = 1000;
  double fused_z2 = 0.0, predicted_z2 = 0.0;
  for (int t = 0; t < kTrials; ++t) {
    const Eigen::Matrix3d truth = random_rotation(rng);
    std::vector<HeadObservation> heads = {
        observe(rng, "up", kHeadUp, truth, 12, kSigma, kT0_ns),
        observe(rng, "side", kHeadSide, truth, 12, kSigma, kT0_ns)};
    FusionOptions options;
    options.scale_by_residuals = false;
    const FusedAttitude both = fuse_heads(heads, kT0_ns, std::nullopt, options);
    const FusedAttitude alone = fuse_heads(std::span<const HeadObservation>(heads.data(), 1),
                                           kT0_ns, std::nullopt, options);
    ASSERT_TRUE(both.valid && alone.valid);
    EXPECT_LT(std::sqrt(both.covariance_rad2(2, 2)), std::sqrt(alone.covariance_rad2(2, 2)) / 20.0);
    EXPECT_LE(both.covariance_rad2(0, 0), alone.covariance_rad2(0, 0) * (1.0 + 1e-9));
    EXPECT_LE(both.covariance_rad2(1, 1), alone.covariance_rad2(1, 1) * (1.0 + 1e-9));
    const Eigen::Vector3d e = attitude_error_rad(both.base_from_icrs, truth);
    fused_z2 += e.z() * e.z();
    predicted_z2 += both.covariance_rad2(2, 2);
  }
  EXPECT_NEAR(std::sqrt(fused_z2 / predicted_z2), 1.0, 0.10);
}

// One head alone fuses to its own Wahba solution in the base frame, with FrameSolver's
// covariance rule (scaled by max(1, chi2 / dof)).
TEST(Fusion, OneHeadIsItsOwnSolutionInTheBaseFrame) {
  std::mt19937_64 rng(18);
  const Eigen::Matrix3d truth = random_rotation(rng);
  const Eigen::Matrix3d mount = kHeadSide * rot_x(0.3);
  // Noise 1.5x the stated sigma: the variance factor is ~2.25, so the scaling is exercised.
  const HeadObservation h =
      observe(rng, "a", mount, truth, 15, 1.5 * kSigma, kT0_ns, std::nullopt, kSigma);
  const FusedAttitude f = fuse_heads(std::span<const HeadObservation>(&h, 1), kT0_ns, std::nullopt);
  ASSERT_TRUE(f.valid);
  const AttitudeSolution head = solve_wahba(h.stars);  // head frame
  const double factor = std::max(1.0, head.chi_square / (2.0 * 15 - 3.0));
  EXPECT_GT(factor, 1.2);
  EXPECT_LT(attitude_error_rad(f.base_from_icrs, mount * head.sensor_from_reference).norm(), 1e-12);
  const Eigen::Matrix3d expected =
      frames::covariance_in_frame(mount, head.covariance_rad2 * factor);
  EXPECT_LT((f.covariance_rad2 - expected).norm(), 1e-9 * expected.norm());
  EXPECT_EQ(f.contributing(), std::vector<std::string>{"a"});
  EXPECT_NEAR(f.heads[0].variance_factor, head.chi_square / 27.0, 1e-9);
}

// The base turns at a ship's rate (about 1.2 deg/s); the side head exposes 20 ms before the
// up head, whose time is the fusion time. Brought over with the body rate, the fused error is
// at the noise; the rate's uncertainty (drawn per trial from its stated covariance, 0.05
// deg/s per axis: 3.6" over 20 ms, above the star noise) is in the covariance (chi-square).
// Without a rate the early head drops out (no_rate); with the rate taken as zero the two
// heads disagree by ~80" and one drops.
TEST(Fusion, TimeAlignmentWithKnownRate) {
  std::mt19937_64 rng(19);
  const Eigen::Vector3d omega = deg_to_rad(1.0) * Eigen::Vector3d(0.5, -0.3, 1.0);
  const double rate_sigma = deg_to_rad(0.05);
  frames::AngularVelocity stated;
  stated.covariance_rad2_s2 = Eigen::Matrix3d::Identity() * rate_sigma * rate_sigma;
  const std::int64_t offset_ns = 20'000'000;
  constexpr int kTrials = 1000;
  double sum = 0.0, sum_without_rate_term = 0.0;
  std::normal_distribution<double> normal(0.0, rate_sigma);
  for (int t = 0; t < kTrials; ++t) {
    const Eigen::Matrix3d truth_at_fusion = random_rotation(rng);
    // base_from_icrs(t_f - 20 ms) = exp(-[omega (-0.02) x]) base_from_icrs(t_f)
    const Eigen::Matrix3d truth_early = base_motion(omega, -1e-9 * offset_ns) * truth_at_fusion;
    std::vector<HeadObservation> heads = {
        observe(rng, "up", kHeadUp, truth_at_fusion, 12, kSigma, kT0_ns),
        observe(rng, "side", kHeadSide, truth_early, 12, kSigma, kT0_ns - offset_ns)};
    FusionOptions options;
    options.scale_by_residuals = false;
    stated.base_rad_s = omega + Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    const FusedAttitude f = fuse_heads(heads, kT0_ns, stated, options);
    ASSERT_TRUE(f.valid);
    ASSERT_EQ(f.heads_used, 2) << f.heads[1].reason;
    EXPECT_NEAR(f.heads[1].dt_s, 0.02, 1e-12);
    const Eigen::Vector3d e = attitude_error_rad(f.base_from_icrs, truth_at_fusion);
    sum += chi_square(e, f.covariance_rad2);
    sum_without_rate_term += chi_square(e, f.star_covariance_rad2);
    if (t == 0) {
      const FusedAttitude no_rate = fuse_heads(heads, kT0_ns, std::nullopt, options);
      EXPECT_EQ(no_rate.heads[1].outcome, HeadOutcome::kNoRate) << no_rate.heads[1].reason;
      EXPECT_EQ(no_rate.contributing(), std::vector<std::string>{"up"});
      frames::AngularVelocity zero;  // a wrong (zero) rate, stated as exact
      const FusedAttitude wrong = fuse_heads(heads, kT0_ns, zero, options);
      EXPECT_EQ(wrong.heads_used, 1);
      EXPECT_GT(wrong.heads[0].disagreement_chi2, 100.0);
    }
  }
  const double dof = 3.0 * kTrials;
  EXPECT_NEAR(sum, dof, 4.5 * std::sqrt(2.0 * dof));
  EXPECT_GT(sum_without_rate_term, 2.0 * dof);  // the rate term matters here
}

// A coherent installation error of each head (drawn from its stated covariance, 3" per axis)
// is propagated: chi-square consistent with it, and far off without it.
TEST(Fusion, InstallationCovariancePropagated) {
  std::mt19937_64 rng(20);
  const double install_sigma = arcsec_to_rad(3.0);
  std::normal_distribution<double> normal(0.0, install_sigma);
  constexpr int kTrials = 1000;
  double sum = 0.0, sum_stars_only = 0.0;
  for (int t = 0; t < kTrials; ++t) {
    const Eigen::Matrix3d truth = random_rotation(rng);
    std::vector<HeadObservation> heads;
    for (const auto& [id, mount] : {std::pair{"up", kHeadUp}, std::pair{"side", kHeadSide}}) {
      const Eigen::Matrix3d real =
          small_turn(Eigen::Vector3d(normal(rng), normal(rng), normal(rng))) * mount;
      heads.push_back(observe(rng, id, mount, truth, 12, kSigma, kT0_ns, real));
      heads.back().installation_covariance_rad2 =
          Eigen::Matrix3d::Identity() * install_sigma * install_sigma;
    }
    FusionOptions options;
    options.scale_by_residuals = false;
    const FusedAttitude f = fuse_heads(heads, kT0_ns, std::nullopt, options);
    ASSERT_EQ(f.heads_used, 2);
    const Eigen::Vector3d e = attitude_error_rad(f.base_from_icrs, truth);
    sum += chi_square(e, f.covariance_rad2);
    sum_stars_only += chi_square(e, f.star_covariance_rad2);
  }
  const double dof = 3.0 * kTrials;
  EXPECT_NEAR(sum, dof, 4.5 * std::sqrt(2.0 * dof));
  EXPECT_GT(sum_stars_only, 2.0 * dof);
}

// Heads that cannot be used drop out with their reason; the fusion goes on with the rest and
// equals the fusion of the rest alone.
TEST(Fusion, HeadDroppedOnBadInput) {
  std::mt19937_64 rng(21);
  const Eigen::Matrix3d truth = random_rotation(rng);
  const Eigen::Matrix3d third = rot_x(deg_to_rad(-60.0));
  const HeadObservation up = observe(rng, "up", kHeadUp, truth, 12, kSigma, kT0_ns);
  const HeadObservation side = observe(rng, "side", kHeadSide, truth, 12, kSigma, kT0_ns);
  const FusedAttitude reference = fuse_heads(std::vector{up, side}, kT0_ns, std::nullopt);
  ASSERT_EQ(reference.heads_used, 2);
  auto expect_dropped = [&](HeadObservation bad, HeadOutcome outcome, const char* text) {
    const FusedAttitude f = fuse_heads(std::vector{up, bad}, kT0_ns, std::nullopt);
    ASSERT_TRUE(f.valid);
    EXPECT_EQ(f.contributing(), std::vector<std::string>{"up"}) << to_string(outcome);
    EXPECT_EQ(f.heads[1].outcome, outcome) << f.heads[1].reason;
    EXPECT_NE(f.heads[1].reason.find(text), std::string::npos) << f.heads[1].reason;
    const FusedAttitude alone = fuse_heads(std::vector{up}, kT0_ns, std::nullopt);
    EXPECT_LT(attitude_error_rad(f.base_from_icrs, alone.base_from_icrs).norm(), 1e-14);
  };
  HeadObservation few = side;
  few.stars.resize(2);
  expect_dropped(few, HeadOutcome::kTooFewStars, "2 stars");
  HeadObservation stale = side;
  stale.utc_mid_exposure_ns = kT0_ns - 800'000'000;  // 0.8 s old, bound 0.5 s
  expect_dropped(stale, HeadOutcome::kStale, "0.800 s");
  HeadObservation blind = side;
  blind.unavailable = "not_identified: 0 stars (cloud)";
  expect_dropped(blind, HeadOutcome::kUnavailable, "cloud");
  HeadObservation catalog = side;
  catalog.apparent_references = false;
  expect_dropped(catalog, HeadOutcome::kReferenceKind, "J2000");
  // Stars 5x noisier than stated (a blurred or misidentified frame).
  expect_dropped(
      observe(rng, "side", kHeadSide, truth, 12, 5.0 * kSigma, kT0_ns, std::nullopt, kSigma),
      HeadOutcome::kResiduals, "residuals");
  // Installed 60" off what it states (about base x, across both boresights), noise 1.5x the stated
  // (so its own residuals are the larger of the two): the attitudes disagree and this head goes.
  expect_dropped(
      observe(rng, "side", kHeadSide, truth, 12, 1.5 * kSigma, kT0_ns,
              small_turn(Eigen::Vector3d(arcsec_to_rad(60.0), 0, 0)) * kHeadSide, kSigma),
      HeadOutcome::kDisagrees, "disagree");

  // Three heads, one moved by 30": the leave-one-out test names it, the other two fuse.
  const HeadObservation moved =
      observe(rng, "moved", third, truth, 12, kSigma, kT0_ns,
              small_turn(Eigen::Vector3d(arcsec_to_rad(30.0), 0, 0)) * third);
  const FusedAttitude three = fuse_heads(std::vector{up, side, moved}, kT0_ns, std::nullopt);
  EXPECT_EQ(three.contributing(), (std::vector<std::string>{"up", "side"}));
  EXPECT_EQ(three.heads[2].outcome, HeadOutcome::kDisagrees);
  EXPECT_GT(three.heads[2].disagreement_chi2, 21.1);
  EXPECT_LT(attitude_error_rad(three.base_from_icrs, reference.base_from_icrs).norm(), 1e-14);

  // None usable: not valid, every head's reason in the message.
  const FusedAttitude none = fuse_heads(std::vector{blind, stale}, kT0_ns, std::nullopt);
  EXPECT_FALSE(none.valid);
  EXPECT_NE(none.reason.find("cloud"), std::string::npos) << none.reason;
  EXPECT_NE(none.reason.find("stale"), std::string::npos) << none.reason;
  EXPECT_EQ(none.heads_used, 0);
}

// An installation that is not a rotation, a bad star or a bad rate: InputError naming it.
TEST(Fusion, BadInputNamed) {
  std::mt19937_64 rng(22);
  const Eigen::Matrix3d truth = random_rotation(rng);
  HeadObservation h = observe(rng, "port", kHeadUp, truth, 5, kSigma, kT0_ns);
  auto message_of = [&](const HeadObservation& head,
                        const std::optional<frames::AngularVelocity>& rate = std::nullopt) {
    try {
      fuse_heads(std::vector{head}, kT0_ns, rate);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  HeadObservation mirrored = h;
  mirrored.base_from_head = Eigen::Vector3d(1, 1, -1).asDiagonal();
  EXPECT_NE(message_of(mirrored).find("'port'"), std::string::npos) << message_of(mirrored);
  EXPECT_NE(message_of(mirrored).find("reflection"), std::string::npos);
  HeadObservation scaled = h;
  scaled.base_from_head *= 1.001;
  EXPECT_NE(message_of(scaled).find("not a rotation"), std::string::npos) << message_of(scaled);
  HeadObservation star = h;
  star.stars[3].sigma_rad = 0.0;
  EXPECT_NE(message_of(star).find("star 3"), std::string::npos) << message_of(star);
  HeadObservation negative = h;
  negative.installation_covariance_rad2(0, 0) = -1e-10;
  EXPECT_NE(message_of(negative).find("not a covariance"), std::string::npos);
  frames::AngularVelocity nan_rate;
  nan_rate.base_rad_s.x() = std::nan("");
  EXPECT_NE(message_of(h, nan_rate).find("rate"), std::string::npos);
  EXPECT_EQ(message_of(h), "no error");
}

// The rate from tracking: two attitudes give frames::mean_angular_velocity; three give the
// mean rate over any interval exactly for a constant angular acceleration about a fixed axis
// (where the rotation vectors add exactly), which two cannot (their lag).
TEST(Fusion, MeanRateFromTrackExactForConstantAcceleration) {
  std::mt19937_64 rng(23);
  const Eigen::Matrix3d b0 = random_rotation(rng);
  const Eigen::Vector3d axis = Eigen::Vector3d(0.2, -0.5, 0.8).normalized();
  const double w0 = deg_to_rad(1.0), alpha = deg_to_rad(2.0);  // rad/s, rad/s^2
  auto at = [&](double t) {
    TimedAttitude a;
    a.utc_ns = kT0_ns + static_cast<std::int64_t>(std::llround(t * 1e9));
    a.base_from_icrs = base_motion(axis, w0 * t + 0.5 * alpha * t * t) * b0;
    a.covariance_rad2 = Eigen::Matrix3d::Identity() * 1e-12;
    return a;
  };
  const std::vector<TimedAttitude> three = {at(-0.2), at(0.0), at(-0.1)};  // any order
  const auto from = kT0_ns, to = kT0_ns + 20'000'000;
  const frames::AngularVelocity r = mean_rate_between(three, from, to);
  const Eigen::Vector3d expected = axis * (w0 + 0.5 * alpha * (0.0 + 0.02));
  EXPECT_LT((r.base_rad_s - expected).norm(), 1e-12) << r.base_rad_s.transpose();
  // Weights of the quadratic's derivative over [0, 0.02] s with nodes -0.2, -0.1, 0:
  // c = (6, -22, 16)/s in the order -0.2, -0.1, 0 => C = (36 + 484 + 256) 1e-12.
  EXPECT_NEAR(r.covariance_rad2_s2(0, 0), 776e-12, 1e-15);
  // Two attitudes: the mean rate over their own interval, as frames::mean_angular_velocity.
  const std::vector<TimedAttitude> two = {at(-0.1), at(0.0)};
  const frames::AngularVelocity r2 = mean_rate_between(two, two[0].utc_ns, two[1].utc_ns);
  const frames::AngularVelocity m =
      frames::mean_angular_velocity(two[0].base_from_icrs, two[0].covariance_rad2,
                                    two[1].base_from_icrs, two[1].covariance_rad2, 0.1);
  EXPECT_LT((r2.base_rad_s - m.base_rad_s).norm(), 1e-12);
  EXPECT_LT((r2.covariance_rad2_s2 - m.covariance_rad2_s2).norm(), 1e-18);
  // ...and extrapolated with the lag a constant rate has: off by alpha x 0.06 s.
  const frames::AngularVelocity lagging = mean_rate_between(two, from, to);
  EXPECT_NEAR((lagging.base_rad_s - expected).norm(), alpha * 0.06, 1e-9);
  EXPECT_THROW(mean_rate_between(std::vector{at(0.0)}, from, to), InputError);
  EXPECT_THROW(mean_rate_between(std::vector{at(0.0), at(0.0)}, from, to), InputError);
  EXPECT_THROW(mean_rate_between(three, from, from), InputError);
}

TEST(Fusion, NewestFrameTimeIgnoresUnavailableHeads) {
  std::vector<HeadObservation> heads(3);
  heads[0].utc_mid_exposure_ns = 10;
  heads[1].utc_mid_exposure_ns = 30;
  heads[1].unavailable = "camera down";
  heads[2].utc_mid_exposure_ns = 20;
  EXPECT_EQ(newest_frame_utc_ns(heads), std::optional<std::int64_t>(20));
  heads.resize(2);
  heads[0].unavailable = "lost";
  EXPECT_EQ(newest_frame_utc_ns(heads), std::nullopt);
}

}  // namespace
}  // namespace startrack::attitude
