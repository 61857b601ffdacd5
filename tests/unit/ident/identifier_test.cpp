#include "core/ident/identifier.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Dense>

#include "core/attitude/boresight.hpp"
#include "core/common/units.hpp"
#include "core/ident/false_match.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/ident/star_list_simulation.hpp"

namespace startrack::ident {
namespace {

// A synthetic sky: stars uniform on the sphere with a realistic magnitude distribution
// (about 5,000 stars to V 6, the count of the real sky, growing x3 per magnitude).
std::vector<DatabaseStarInput> synthetic_sky(std::mt19937_64& rng, std::size_t count,
                                             double mag_limit) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<DatabaseStarInput> stars;
  for (std::size_t i = 0; i < count; ++i) {
    DatabaseStarInput s;
    s.icrs_unit = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    // N(<m) ~ 3^m: m = mag_limit + log(u) / log(3).
    s.vmag = mag_limit + std::log(std::max(1e-12, uniform(rng))) / std::log(3.0);
    const astro::RaDec rd = astro::ra_dec_of(s.icrs_unit);
    s.astrometry.ra_rad = rd.ra_rad;
    s.astrometry.dec_rad = rd.dec_rad;
    s.catalog_id = static_cast<std::uint32_t>(i);
    s.catalog_index = static_cast<std::uint32_t>(i);
    stars.push_back(s);
  }
  return stars;
}

const PatternDatabase& test_database() {
  static const PatternDatabase db = [] {
    std::mt19937_64 rng(42);
    const auto sky = synthetic_sky(rng, 5000, 6.0);
    DatabaseBuildOptions options;
    options.fov_min_rad = deg_to_rad(10.0);
    options.fov_max_rad = deg_to_rad(20.0);
    options.mag_limit = 6.0;
    return PatternDatabase::from_image(build_pattern_database(sky, options, "synthetic"),
                                       "synthetic test database");
  }();
  return db;
}

StarListSimOptions sim_options(double fov_deg) {
  StarListSimOptions o;
  o.camera = PinholeCamera::centred(1024, 768,
                                    PinholeCamera::focal_for_fov(1024, 768, deg_to_rad(fov_deg)));
  o.mag_limit = 6.0;
  o.centroid_sigma_px = 0.3;
  return o;
}

// The binomial tail against a direct sum for small n, and its extremes.
TEST(FalseMatch, BinomialTail) {
  const int n = 12;
  const double p = 0.07;
  for (int k = 0; k <= n + 1; ++k) {
    double direct = 0.0;
    for (int j = k; j <= n; ++j) {
      direct += std::tgamma(n + 1.0) / (std::tgamma(j + 1.0) * std::tgamma(n - j + 1.0)) *
                std::pow(p, j) * std::pow(1 - p, n - j);
    }
    EXPECT_NEAR(binomial_upper_tail(k, n, p), std::min(1.0, direct),
                1e-12 * std::max(1.0, direct) + 1e-300);
  }
  EXPECT_GT(binomial_upper_tail(30, 40, 1e-3), 0.0);  // ~1e-84: no underflow
  EXPECT_LT(binomial_upper_tail(30, 40, 1e-3), 1e-80);
}

// Lost-in-space on synthetic frames with centroid noise, 10% missing and 2 false stars,
// unknown field of view: every accepted identification must be right (each matched star is
// the true one), and nearly all frames solve. 60 frames keep the test fast; the full
// statistics are bench/ident's job.
TEST(LostInSpace, SolvesSyntheticFramesWithoutWrongMatches) {
  const PatternDatabase& db = test_database();
  std::mt19937_64 rng(2026);
  int solved = 0, wrong = 0, rich = 0;
  const int frames = 60;
  for (int f = 0; f < frames; ++f) {
    const double fov_deg = 12.0 + 6.0 * (f % 3) / 2.0;
    const auto options = sim_options(fov_deg);
    const Eigen::Matrix3d truth = random_attitude(rng);
    const auto frame = simulate_star_list(db, truth, options, rng);
    const Identification id = identify_lost_in_space(db, frame.stars, 1024, 768);
    if (frame.stars.size() >= 12) ++rich;
    if (!id.solved) {
      // With few stars (2 of them false) the chance-match bound of 1e-9 cannot be reached:
      // only frames with >= 12 stars are required to solve.
      EXPECT_LT(frame.stars.size(), 12u) << "frame " << f << ": " << id.reason;
      continue;
    }
    ++solved;
    EXPECT_LE(id.false_match_probability, 1e-9);
    bool right = true;
    for (const auto& m : id.matches) {
      if (frame.truth[static_cast<std::size_t>(m.image_index)] !=
          static_cast<std::int64_t>(m.db_star))
        right = false;
    }
    // The attitude agrees with truth to far better than a pixel (30"-70"/px here).
    const double error_arcsec =
        rad_to_arcsec(attitude::attitude_error_rad(id.sensor_from_icrs, truth).head<2>().norm());
    if (!right || error_arcsec > 30.0) ++wrong;
    EXPECT_NEAR(id.camera.fov_rad(), deg_to_rad(fov_deg), deg_to_rad(0.05));
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_GE(solved, rich) << solved << " of " << frames;
  EXPECT_GE(rich, frames / 2);  // the test is about something
}

// The sequential Bonferroni factors spend at most the whole bound over the search's cap
// (sum of 1 / (h H(cap)) <= 1, and within 1e-4 of it: the harmonic bound is tight), and
// Fisher's combination is a p-value: P(combined <= a) = a for two independent uniforms,
// within the binomial noise of the Monte Carlo (200000 draws, 4 sigma).
TEST(FalseMatch, SequentialFactorsAndFisherCombination) {
  for (const int cap : {1, 7, 20, 21, 20000}) {
    double spent = 0.0;
    for (int h = 1; h <= cap; ++h) spent += 1.0 / sequential_hypotheses(h, cap);
    EXPECT_LE(spent, 1.0 + 1e-12) << cap;
    EXPECT_GT(spent, 1.0 - 1e-4) << cap;
  }
  EXPECT_NEAR(sequential_hypotheses(1, 20000), 10.48, 0.01);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int draws = 200000;
  for (const double a : {0.1, 0.01, 0.001}) {
    int below = 0;
    for (int i = 0; i < draws; ++i) below += combined_p_value(u(rng), u(rng)) <= a ? 1 : 0;
    const double sigma = std::sqrt(draws * a * (1.0 - a));
    EXPECT_NEAR(below, draws * a, 4.0 * sigma) << a;
  }
  EXPECT_DOUBLE_EQ(combined_p_value(1.0, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(combined_p_value(0.0, 0.5), 0.0);
}

// A sparse frame (issue 18): 6 catalog stars and 3 false ones bright enough to build
// patterns on, the rest of the field's stars only among 60 faint false detections (hot
// pixels and noise peaks that passed the shape test). The bright test alone cannot reach
// 1e-9: 2 chance matches of 5 stars at p ~ 2e-4 give ~3e-7 before any Bonferroni factor.
// With the faint detections the catalog predicts it does, every match right; and pure
// noise, bright and faint, never solves.
TEST(LostInSpace, SparseFramesSolveOnTheFaintDetectionsTheCatalogPredicts) {
  const PatternDatabase& db = test_database();
  std::mt19937_64 rng(2018);
  std::uniform_real_distribution<double> ux(-0.5, 1023.5), uy(-0.5, 767.5), u(0.0, 1.0);
  IdentifyOptions options;
  options.fov_estimate_rad = deg_to_rad(15.0);
  int frames = 0, solved = 0, solved_bright_only = 0, wrong = 0;
  for (int f = 0; f < 40; ++f) {
    StarListSimOptions sim = sim_options(15.0);
    sim.false_stars = 0;
    const Eigen::Matrix3d truth = random_attitude(rng);
    const auto frame = simulate_star_list(db, truth, sim, rng);
    if (frame.stars.size() < 12) continue;  // 6 bright + at least 6 faint real stars
    ++frames;
    std::vector<ImageStar> bright(frame.stars.begin(), frame.stars.begin() + 6);
    std::vector<std::int64_t> bright_truth(frame.truth.begin(), frame.truth.begin() + 6);
    for (int i = 0; i < 3; ++i) {  // false, ranked among the real ones
      bright.push_back({ux(rng), uy(rng), bright[static_cast<std::size_t>(i)].flux * 0.99});
      bright_truth.push_back(-1);
    }
    std::vector<ImageStar> faint(frame.stars.begin() + 6, frame.stars.end());
    for (int i = 0; i < 60; ++i) faint.push_back({ux(rng), uy(rng), 1e-6 * u(rng)});
    const Identification alone = identify_lost_in_space(db, bright, 1024, 768, options);
    solved_bright_only += alone.solved ? 1 : 0;
    const Identification id = identify_lost_in_space(db, bright, 1024, 768, options, faint);
    if (!id.solved) continue;
    ++solved;
    EXPECT_LE(id.false_match_probability, 1e-9);
    EXPECT_GE(id.faint_matched, 3);
    for (const auto& m : id.matches) {
      if (bright_truth[static_cast<std::size_t>(m.image_index)] !=
          static_cast<std::int64_t>(m.db_star)) {
        ++wrong;
      }
    }
  }
  ASSERT_GE(frames, 15);  // the test is about something
  EXPECT_EQ(solved_bright_only, 0);
  EXPECT_EQ(wrong, 0);
  // A frame fails only when no 4 of its 6 bright stars verify (2 of the 3 false stars close
  // to a real one, or the 6 real stars nearly collinear): allow 1 in 10.
  EXPECT_GE(solved, frames * 9 / 10) << solved << " of " << frames;

  for (int trial = 0; trial < 10; ++trial) {
    std::vector<ImageStar> bright, faint;
    for (int i = 0; i < 12; ++i) bright.push_back({ux(rng), uy(rng), 1.0 + u(rng)});
    for (int i = 0; i < 150; ++i) faint.push_back({ux(rng), uy(rng), 1e-6 * u(rng)});
    const Identification id = identify_lost_in_space(db, bright, 1024, 768, options, faint);
    EXPECT_FALSE(id.solved) << "trial " << trial << ": P " << id.false_match_probability;
  }
}

// Random star lists (pure noise) and too few stars: never solved, always a reason.
TEST(LostInSpace, NoiseAndTinyInputsAreRejected) {
  const PatternDatabase& db = test_database();
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> x(0, 1023), y(0, 767), flux(0, 1);
  for (int trial = 0; trial < 10; ++trial) {
    std::vector<ImageStar> noise;
    for (int i = 0; i < 30; ++i) noise.push_back({x(rng), y(rng), flux(rng)});
    const auto id = identify_lost_in_space(db, noise, 1024, 768);
    EXPECT_FALSE(id.solved);
    EXPECT_FALSE(id.reason.empty());
  }
  const std::vector<ImageStar> three{{1, 1, 1}, {100, 100, 1}, {200, 50, 1}};
  EXPECT_FALSE(identify_lost_in_space(db, three, 1024, 768).solved);
  EXPECT_FALSE(identify_lost_in_space(db, {}, 1024, 768).solved);
  const std::vector<ImageStar> nan_stars(8, ImageStar{std::nan(""), 1.0, 1.0});
  EXPECT_FALSE(identify_lost_in_space(db, nan_stars, 1024, 768).solved);
}

// A field of view far from the estimate: not solved (never a wrong answer).
TEST(LostInSpace, WrongFovEstimateFailsCleanly) {
  const PatternDatabase& db = test_database();
  std::mt19937_64 rng(11);
  IdentifyOptions options;
  options.fov_estimate_rad = deg_to_rad(19.0);
  for (int trial = 0; trial < 5; ++trial) {
    const auto frame = simulate_star_list(db, random_attitude(rng), sim_options(12.0), rng);
    EXPECT_FALSE(identify_lost_in_space(db, frame.stars, 1024, 768, options).solved);
  }
}

// Tracking: from the previous attitude and rate, the next frame is matched locally; with a
// prior far off (10 deg) it fails, so the caller falls back to lost-in-space.
TEST(Tracking, FollowsRotatingSensorAndRejectsBadPrior) {
  const PatternDatabase& db = test_database();
  std::mt19937_64 rng(13);
  const auto options = sim_options(15.0);
  const Eigen::Vector3d rate(deg_to_rad(0.5), deg_to_rad(-0.3), deg_to_rad(1.0));  // rad/s
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d previous = random_attitude(rng);
    const Eigen::Matrix3d now = propagate_attitude(previous, rate, 0.1);
    const auto frame = simulate_star_list(db, now, options, rng);
    if (frame.stars.size() < 8) continue;
    // The prediction is off by the unmodelled 2% of the rate.
    const Eigen::Matrix3d predicted = propagate_attitude(previous, rate * 0.98, 0.1);
    const auto id = track(db, frame.stars, options.camera, predicted);
    ASSERT_TRUE(id.solved) << id.reason;
    for (const auto& m : id.matches) {
      EXPECT_EQ(frame.truth[static_cast<std::size_t>(m.image_index)],
                static_cast<std::int64_t>(m.db_star));
    }
    const Eigen::Matrix3d far = propagate_attitude(now, Eigen::Vector3d(0.17, 0.0, 0.0), 1.0);
    EXPECT_FALSE(track(db, frame.stars, options.camera, far).solved);
  }
}

}  // namespace
}  // namespace startrack::ident
