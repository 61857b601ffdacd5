// core/ident point sources: the stars' width as the SNR-weighted mode of the detections'
// widths, and the second, compact lost-in-space attempt it enables.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "core/ident/point_sources.hpp"

namespace startrack::ident {
namespace {

// A frame like tree.jpg: 20 compact stars (FWHM 1.7 px +- 5 %, SNR 30-100) among 60 blobs of
// lit foliage spread over a decade of width (2.5-20 px, SNR 5-12), which own the median.
std::vector<Detection> tree_like_frame() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Detection> d;
  for (int i = 0; i < 60; ++i) {
    d.push_back({u(rng) * 500, u(rng) * 500, 5000.0 - i, 5.0 + 7.0 * u(rng),
                 2.5 * std::exp(u(rng) * std::log(8.0))});
  }
  for (int i = 0; i < 20; ++i) {
    d.push_back({u(rng) * 500, u(rng) * 500, 1000.0 - i, 30.0 + 70.0 * u(rng),
                 1.7 * (0.95 + 0.1 * u(rng))});
  }
  return d;
}

TEST(PointSources, CompactWidthIsTheStarsNotTheMedian) {
  const std::vector<Detection> d = tree_like_frame();
  std::vector<double> widths;
  for (const auto& x : d) widths.push_back(x.fwhm_px);
  std::sort(widths.begin(), widths.end());
  ASSERT_GT(widths[widths.size() / 2], 2.5);  // the foliage owns the median
  // Within one histogram bin (10 %) of the stars' 1.7 px.
  EXPECT_NEAR(compact_fwhm_px(d, 5.0), 1.7, 0.17);
  // The compact cut keeps the 20 stars and no foliage (all wider than 2.5 px > 1.3 x 1.87).
  PointSourceOptions tight;
  tight.reference_fwhm_px = compact_fwhm_px(d, 5.0);
  tight.max_fwhm_ratio = kCompactFwhmRatio;
  const PointSources kept = select_point_sources(d, tight);
  EXPECT_EQ(kept.stars.size(), 20u);
  // The default cut (2.5 x the median) lets the foliage through and fills the 60 slots with it.
  const PointSources loose = select_point_sources(d, {});
  int foliage = 0;
  for (int i : loose.detection_index) foliage += i < 60 ? 1 : 0;
  EXPECT_GT(foliage, 40);
}

// Issue 18: a frame dominated by single-pixel defects (hot pixels, spikes) brighter than the
// stars. The shape test drops the clear ones (psf_over_pixel_chi2 < 0); the doubtful survivors
// (0 <= chi2 < kConfidentPsfChi2) rank after every confident star, in the list and in the
// flux order identification sorts by; with the test off, the defects own the list.
TEST(PointSources, SinglePixelDefectsAreDroppedOrRankedLast) {
  std::vector<Detection> d;
  for (int i = 0; i < 200; ++i) {  // defects: bright, scores -50..-1
    d.push_back({10.0 + i, 20.0, 40.0 - 0.1 * i, 15.0, 0.5, -50.0 + 0.245 * i});
  }
  for (int i = 0; i < 20; ++i) {  // doubtful survivors: chi2 0..8
    d.push_back({10.0 + i, 40.0, 30.0 - 0.1 * i, 12.0, 0.6, 0.4 * i});
  }
  for (int i = 0; i < 10; ++i) {  // stars: fainter, scores ~30-60
    d.push_back({10.0 + i, 60.0, 20.0 - i, 6.0, 2.1, 30.0 + 3.0 * i});
  }
  std::stable_sort(d.begin(), d.end(),
                   [](const Detection& a, const Detection& b) { return a.flux > b.flux; });
  PointSourceOptions o;
  o.max_stars = 25;
  const PointSources p = select_point_sources(d, o);
  EXPECT_EQ(p.rejected_sharp, 200);
  ASSERT_EQ(p.stars.size(), 25u);
  for (int k = 0; k < 10; ++k) {  // the stars first, brightest first
    EXPECT_NEAR(p.stars[static_cast<std::size_t>(k)].y_px, 60.0, 1e-12);
  }
  double weakest_star = 1e300, brightest_doubtful = 0.0;
  for (const auto& s : p.stars) {
    if (s.y_px == 60.0) weakest_star = std::min(weakest_star, s.flux);
    if (s.y_px == 40.0) brightest_doubtful = std::max(brightest_doubtful, s.flux);
  }
  EXPECT_LT(brightest_doubtful, weakest_star);  // identification's flux order keeps it
  o.min_psf_chi2 = -std::numeric_limits<double>::infinity();  // no shape test
  const PointSources off = select_point_sources(d, o);
  int stars = 0;
  for (const auto& s : off.stars) stars += s.y_px == 60.0 ? 1 : 0;
  EXPECT_EQ(stars, 0);
}

// The faint verification's list: the detections below the SNR cut that pass the width and
// shape tests, brightest first, also past the max_stars cut; single-pixel defects stay out.
TEST(PointSources, FaintDetectionsAreKeptForVerificationOnly) {
  std::vector<Detection> d;
  for (int i = 0; i < 30; ++i) d.push_back({10.0 + i, 10.0, 100.0 - i, 20.0, 2.0, 100.0});
  for (int i = 0; i < 8; ++i) d.push_back({10.0 + i, 30.0, 50.0 - i, 3.5, 2.0, 6.0});   // faint
  for (int i = 0; i < 5; ++i) d.push_back({10.0 + i, 50.0, 40.0 - i, 3.5, 0.5, -5.0});  // defects
  for (int i = 0; i < 4; ++i) d.push_back({10.0 + i, 70.0, 30.0 - i, 3.5, 9.0, 6.0});   // wide
  PointSourceOptions o;
  o.max_stars = 20;
  const PointSources p = select_point_sources(d, o);
  EXPECT_EQ(p.stars.size(), 20u);
  ASSERT_EQ(p.faint.size(), 8u);
  ASSERT_EQ(p.faint_detection_index.size(), 8u);
  for (std::size_t k = 0; k < p.faint.size(); ++k) {
    EXPECT_EQ(p.faint[k].y_px, 30.0);
    EXPECT_EQ(p.faint_detection_index[k], 30 + static_cast<int>(k));
  }
  EXPECT_EQ(p.rejected_faint, 13);  // the 8 kept for verification and the 5 defects
}

TEST(PointSources, TooFewWidthsGiveNoCompactWidth) {
  std::vector<Detection> d(5, Detection{1.0, 1.0, 100.0, 50.0, 1.8});
  EXPECT_EQ(compact_fwhm_px(d, 5.0), 0.0);
  // Faint detections do not count.
  d.assign(30, Detection{1.0, 1.0, 100.0, 2.0, 1.8});
  EXPECT_EQ(compact_fwhm_px(d, 5.0), 0.0);
}

}  // namespace
}  // namespace startrack::ident
