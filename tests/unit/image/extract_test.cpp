// Tests of the star extractor (core/image) on frames rendered by core/sim/detector.
#include "core/image/extract.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "core/common/input_error.hpp"
#include "core/image/background.hpp"
#include "core/image/opencv_interop.hpp"
#include "core/sim/detector.hpp"
#include "core/sim/psf_fisher.hpp"

namespace startrack::image {
namespace {

using sim::DetectorSpec;
using sim::ExposureSpec;
using sim::PointSource;

DetectorSpec detector(int width, int height, int bits = 16) {
  DetectorSpec d;
  d.width_px = width;
  d.height_px = height;
  d.pixel_pitch_um = 5.5;
  d.bit_depth = bits;
  d.gain_e_per_adu = bits == 8 ? 8.0 : 2.0;
  d.read_noise_e = 5.0;
  d.full_well_e = 40000.0;
  d.bias_adu = bits == 8 ? 10.0 : 100.0;
  d.psf_sigma_px = 1.0;
  return d;
}

// Stars on a grid (spacing 24 px, well separated for sigma 1 px) at random sub-pixel phases.
std::vector<PointSource> grid(const DetectorSpec& d, double flux_e, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> phase(-0.5, 0.5);
  std::vector<PointSource> stars;
  for (int y = 20; y < d.height_px - 12; y += 24) {
    for (int x = 20; x < d.width_px - 12; x += 24)
      stars.push_back({x + phase(rng), y + phase(rng), flux_e});
  }
  return stars;
}

const Star* nearest(const ExtractionResult& r, double x, double y, double max_px) {
  const Star* best = nullptr;
  double best_d = max_px;
  for (const Star& s : r.stars) {
    const double d = std::hypot(s.x_px - x, s.y_px - y);
    if (d < best_d) {
      best_d = d;
      best = &s;
    }
  }
  return best;
}

// The Gaussian fit must reach the Cramer-Rao bound: the issue requires RMS <= 1.2 x CRB at
// SNR >= 20. With n independent axis errors the sample RMS has relative standard error
// 1/sqrt(2n); the test allows 3 of those on top of the 1.2, and also checks the RMS is not
// below the bound by more than that (an unbiased estimator cannot beat it).
TEST(Extract, CentroidRmsReachesCramerRaoBoundAtSnr30) {
  const DetectorSpec d = detector(384, 384);
  std::mt19937_64 rng(11);
  const double sky = 50.0;
  const double flux = 1670.0;  // CRB flux SNR ~30 for these detector values
  double sum_err2 = 0.0, sum_crb2 = 0.0;
  int n = 0;
  for (int frame = 0; frame < 3; ++frame) {
    const auto stars = grid(d, flux, rng);
    ExposureSpec exposure;
    exposure.sky_e_per_px = sky;
    exposure.seed = rng();
    const cv::Mat image = startrack::image::to_mat(sim::render_frame(d, stars, exposure));
    ExtractOptions options;
    options.gain_e_per_adu = d.gain_e_per_adu;
    const ExtractionResult r = extract_stars(view_of(image), options);
    for (const PointSource& s : stars) {
      const Star* m = nearest(r, s.x_px, s.y_px, 2.0);
      ASSERT_NE(m, nullptr) << "missed star at " << s.x_px << ", " << s.y_px;
      const auto crb = sim::cramer_rao_bound(d, s, sky, 0.0);
      sum_err2 += std::pow(m->x_px - s.x_px, 2) + std::pow(m->y_px - s.y_px, 2);
      sum_crb2 += crb.sigma_x_px * crb.sigma_x_px + crb.sigma_y_px * crb.sigma_y_px;
      n += 2;
    }
  }
  const double rms = std::sqrt(sum_err2 / n), crb = std::sqrt(sum_crb2 / n);
  const double margin = 3.0 / std::sqrt(2.0 * n);
  EXPECT_LT(rms, crb * (1.2 + margin)) << "rms " << rms << " crb " << crb << " n " << n;
  EXPECT_GT(rms, crb * (1.0 - margin)) << "rms " << rms << " crb " << crb;
}

// Windowed (XWIN) and centre-of-gravity centroids are unbiased but less efficient: they must at
// least meet the 0.05 px at SNR 50 for sigma 1 px.
TEST(Extract, AlternativeCentroidsMeetSnr50Requirement) {
  const DetectorSpec d = detector(256, 256);
  std::mt19937_64 rng(5);
  const auto stars = grid(d, 3626.0, rng);  // CRB flux SNR 50 (bench/image/extraction_accuracy)
  ExposureSpec exposure;
  exposure.sky_e_per_px = 50.0;
  exposure.seed = 9;
  const cv::Mat image = startrack::image::to_mat(sim::render_frame(d, stars, exposure));
  for (CentroidMethod method : {CentroidMethod::kWindowed, CentroidMethod::kCentreOfGravity}) {
    ExtractOptions options;
    options.method = method;
    const ExtractionResult r = extract_stars(view_of(image), options);
    double sum2 = 0.0;
    int n = 0;
    for (const PointSource& s : stars) {
      const Star* m = nearest(r, s.x_px, s.y_px, 2.0);
      ASSERT_NE(m, nullptr);
      sum2 += std::pow(m->x_px - s.x_px, 2) + std::pow(m->y_px - s.y_px, 2);
      n += 2;
    }
    EXPECT_LT(std::sqrt(sum2 / n), 0.05) << static_cast<int>(method);
  }
}

// A pure-noise frame: the 5-sigma threshold on the 3x3 mean has a one-sided tail probability
// of 2.9e-7 per pixel, i.e. < 0.1 expected false detections on 512^2 pixels; 2 is already a
// 1e-3-probability event.
TEST(Extract, NoiseFrameHasAlmostNoFalseDetections) {
  const DetectorSpec d = detector(512, 512);
  ExposureSpec exposure;
  exposure.sky_e_per_px = 100.0;
  exposure.seed = 21;
  const cv::Mat image = startrack::image::to_mat(sim::render_frame(d, {}, exposure));
  const ExtractionResult r = extract_stars(view_of(image));
  EXPECT_LE(r.stars.size(), 2u);
  // The noise estimate: sqrt(sky + read^2) / gain, plus quantisation 1/12 ADU^2. The mesh
  // median over 64 cells of 256 samples is good to a few per cent.
  const double expected_noise = std::sqrt((100.0 + 25.0) / 4.0 + 1.0 / 12.0);
  EXPECT_NEAR(r.noise_adu, expected_noise, 0.05 * expected_noise);
  EXPECT_NEAR(r.background_adu, 100.0 + 100.0 / 2.0, 0.1 * expected_noise);
}

TEST(Extract, RejectsHotPixelsAndCosmicRaysKeepsStars) {
  DetectorSpec d = detector(256, 256);
  d.hot_pixel_fraction = 5e-4;  // 33 hot pixels
  d.hot_pixel_current_e_per_s = 3000.0;
  std::mt19937_64 rng(3);
  const auto stars = grid(d, 5000.0, rng);
  ExposureSpec exposure;
  exposure.sky_e_per_px = 50.0;
  exposure.cosmic_ray_count = 10;
  exposure.cosmic_ray_energy_e = 8000.0;
  exposure.seed = 4;
  const cv::Mat image = startrack::image::to_mat(sim::render_frame(d, stars, exposure));
  const ExtractionResult r = extract_stars(view_of(image));
  for (const startrack::image::PixelIndex& p : sim::hot_pixel_positions(d)) {
    const Star* m = nearest(r, p.x, p.y, 1.0);
    if (m == nullptr) continue;
    // Only a real star may be reported there.
    bool star_there = false;
    for (const PointSource& s : stars) star_there |= std::hypot(s.x_px - p.x, s.y_px - p.y) < 4.0;
    EXPECT_TRUE(star_there) << "hot pixel reported at " << p.x << ", " << p.y;
  }
  EXPECT_GE(r.rejected_sharp, 20);
  int found = 0;
  for (const PointSource& s : stars) found += nearest(r, s.x_px, s.y_px, 1.0) != nullptr ? 1 : 0;
  // A star may be lost only where a hot pixel or cosmic ray lands on it.
  EXPECT_GE(found, static_cast<int>(stars.size()) - 2);
}

TEST(Extract, SaturatedStarIsFlaggedAndStillCentred) {
  const DetectorSpec d = detector(128, 128);
  const std::vector<PointSource> stars{{64.3, 60.6, 2e6}};
  ExposureSpec exposure;
  exposure.sky_e_per_px = 50.0;
  exposure.seed = 2;
  const cv::Mat image = startrack::image::to_mat(sim::render_frame(d, stars, exposure));
  const ExtractionResult r = extract_stars(view_of(image));
  ASSERT_FALSE(r.stars.empty());
  const Star& s = r.stars.front();
  EXPECT_NE(s.flags & kFlagSaturated, 0u);
  // The unsaturated wings hold ~1e5 e- (SNR > 100): 0.05 px is a loose bound on the error.
  EXPECT_NEAR(s.x_px, 64.3, 0.05);
  EXPECT_NEAR(s.y_px, 60.6, 0.05);
}

TEST(Extract, StreakIsRejectedAsElongated) {
  const DetectorSpec d = detector(256, 256);
  ExposureSpec exposure;
  exposure.sky_e_per_px = 50.0;
  exposure.streaks.push_back({30.0, 40.0, 200.0, 120.0, 4e5});
  exposure.seed = 6;
  const std::vector<PointSource> stars{{60.2, 200.7, 8000.0}};
  const cv::Mat image = startrack::image::to_mat(sim::render_frame(d, stars, exposure));
  const ExtractionResult r = extract_stars(view_of(image));
  EXPECT_GE(r.rejected_elongated, 1);
  ASSERT_EQ(r.stars.size(), 1u);
  EXPECT_NEAR(r.stars[0].x_px, 60.2, 0.2);
  ExtractOptions keep;
  keep.keep_rejected = true;
  const ExtractionResult all = extract_stars(view_of(image), keep);
  bool flagged = false;
  for (const Star& s : all.stars) flagged |= (s.flags & kFlagElongated) != 0;
  EXPECT_TRUE(flagged);
}

TEST(Extract, EightBitFrameAndBrightestFirst) {
  const DetectorSpec d = detector(200, 150, 8);
  const std::vector<PointSource> stars{
      {50.4, 50.1, 3000.0}, {120.7, 80.2, 12000.0}, {150.1, 30.9, 6000.0}};
  ExposureSpec exposure;
  exposure.sky_e_per_px = 200.0;
  exposure.seed = 8;
  const cv::Mat image = startrack::image::to_mat(sim::render_frame(d, stars, exposure));
  ASSERT_EQ(image.type(), CV_8UC1);
  const ExtractionResult r = extract_stars(view_of(image));
  ASSERT_EQ(r.stars.size(), 3u);
  EXPECT_NEAR(r.stars[0].x_px, 120.7, 0.2);
  EXPECT_NEAR(r.stars[1].x_px, 150.1, 0.2);
  EXPECT_NEAR(r.stars[2].x_px, 50.4, 0.2);
  // FWHM of a sigma-1 Gaussian is 2.355 px; fitted within 10 % at these SNRs (> 30).
  EXPECT_NEAR(r.stars[0].fwhm_px, 2.355, 0.24);
  ExtractOptions one;
  one.max_stars = 1;
  EXPECT_EQ(extract_stars(view_of(image), one).stars.size(), 1u);
}

// A sky gradient of 3x across the frame (a moonlit horizon): the mesh follows it, so every
// star is found and there are no false detections on the bright side.
TEST(Extract, FollowsBackgroundGradient) {
  const DetectorSpec d = detector(512, 256);
  std::mt19937_64 rng(13);
  const auto stars = grid(d, 3000.0, rng);
  ExposureSpec exposure;
  exposure.seed = 14;
  cv::Mat expected = startrack::image::to_mat(sim::render_expected_electrons(d, stars, exposure));
  for (int y = 0; y < expected.rows; ++y) {
    for (int x = 0; x < expected.cols; ++x) expected.at<double>(y, x) += 100.0 + 200.0 * x / 511.0;
  }
  const cv::Mat image = startrack::image::to_mat(
      sim::render_frame_from_expected(d, startrack::image::to_raster(expected), exposure));
  const ExtractionResult r = extract_stars(view_of(image));
  int found = 0;
  for (const PointSource& s : stars) found += nearest(r, s.x_px, s.y_px, 1.0) != nullptr ? 1 : 0;
  EXPECT_EQ(found, static_cast<int>(stars.size()));
  EXPECT_LE(r.stars.size(), stars.size() + 2);
  const BackgroundMap map = estimate_background(view_of(image));
  // Level at the right edge: bias 100 + 300 e- / 2 e-/ADU = 250 ADU, within a noise sigma.
  EXPECT_NEAR(map.level_at(500.0, 128.0), 100.0 + (100.0 + 200.0 * 500.0 / 511.0) / 2.0, 5.0);
}

TEST(Extract, DegenerateFramesGiveReasonsNotCrashes) {
  const cv::Mat zeros = cv::Mat::zeros(64, 64, CV_16UC1);
  ExtractionResult r = extract_stars(view_of(zeros));
  EXPECT_TRUE(r.stars.empty());
  EXPECT_NE(r.reason.find("flat"), std::string::npos) << r.reason;
  const cv::Mat saturated(64, 64, CV_16UC1, cv::Scalar(65535));
  r = extract_stars(view_of(saturated));
  EXPECT_TRUE(r.stars.empty());
  EXPECT_FALSE(r.reason.empty());
  const cv::Mat nan(32, 32, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  r = extract_stars(view_of(nan));
  EXPECT_TRUE(r.stars.empty());
  EXPECT_NE(r.reason.find("finite"), std::string::npos) << r.reason;
  EXPECT_THROW(extract_stars(ImageView{}), InputError);
  const cv::Mat empty;
  EXPECT_THROW(extract_stars(view_of(empty)), InputError);
  ExtractOptions bad;
  bad.threshold_sigma = -1.0;
  EXPECT_THROW(extract_stars(view_of(zeros), bad), InputError);
  const cv::Mat rgb(8, 8, CV_8UC3);
  EXPECT_THROW(view_of(rgb), InputError);
}

// 12-bit data in 16-bit words: with bit_depth 12 the saturation level is 4095 ADU.
TEST(Extract, TwelveBitFrameSaturatesAtAdcMaximum) {
  DetectorSpec d = detector(128, 128, 12);
  d.full_well_e = 1e6;  // the ADC saturates first
  const std::vector<PointSource> stars{{40.3, 50.6, 1e6}, {90.2, 80.1, 5000.0}};
  ExposureSpec exposure;
  exposure.sky_e_per_px = 50.0;
  exposure.seed = 12;
  const cv::Mat image = startrack::image::to_mat(sim::render_frame(d, stars, exposure));
  ExtractOptions options;
  options.bit_depth = 12;
  const ExtractionResult r = extract_stars(view_of(image), options);
  ASSERT_EQ(r.stars.size(), 2u);
  EXPECT_NE(r.stars[0].flags & kFlagSaturated, 0u);
  EXPECT_EQ(r.stars[1].flags & kFlagSaturated, 0u);
  EXPECT_NEAR(r.stars[0].x_px, 40.3, 0.05);  // from the unsaturated wings, SNR > 100
}

// 100000 x 1 and 1 x 100000: a line of pixels (a line-scan sensor, or a wrongly declared
// shape). No crash; a star on it is found.
TEST(Extract, OneRowFrames) {
  cv::Mat row(1, 100000, CV_16UC1);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(100.0, 3.0);
  for (int x = 0; x < row.cols; ++x)
    row.at<std::uint16_t>(0, x) = static_cast<std::uint16_t>(std::lround(noise(rng)));
  for (int dx = -3; dx <= 3; ++dx) {
    row.at<std::uint16_t>(0, 5000 + dx) +=
        static_cast<std::uint16_t>(std::lround(2000.0 * std::exp(-0.5 * dx * dx)));
  }
  const ExtractionResult r = extract_stars(view_of(row));
  ASSERT_FALSE(r.stars.empty());
  EXPECT_NEAR(r.stars[0].x_px, 5000.0, 0.2);
  const cv::Mat column = row.t();
  EXPECT_NO_THROW(extract_stars(view_of(column)));
}

// A float frame with NaN holes (bad columns of a calibrated frame): the stars away from the
// holes are found exactly as without them.
TEST(Extract, FloatFrameWithNanHoles) {
  const DetectorSpec d = detector(128, 128);
  const std::vector<PointSource> stars{{40.2, 40.8, 8000.0}, {90.6, 70.3, 8000.0}};
  ExposureSpec exposure;
  exposure.sky_e_per_px = 50.0;
  exposure.seed = 17;
  cv::Mat image;
  startrack::image::to_mat(sim::render_frame(d, stars, exposure)).convertTo(image, CV_32F);
  for (int y = 0; y < image.rows; ++y) {
    image.at<float>(y, 10) = std::numeric_limits<float>::quiet_NaN();
    image.at<float>(y, 11) = std::numeric_limits<float>::quiet_NaN();
  }
  const ExtractionResult r = extract_stars(view_of(image));
  ASSERT_EQ(r.stars.size(), 2u);
  EXPECT_NE(nearest(r, 40.2, 40.8, 0.2), nullptr);
  EXPECT_NE(nearest(r, 90.6, 70.3, 0.2), nullptr);
}

}  // namespace
}  // namespace startrack::image

namespace startrack::image {
namespace {

// The histogram estimator used for integer frames must give the same order statistics and
// clipped moments as the selection-based one used for float frames (same samples, same rule):
// equal up to float rounding of the sums.
TEST(Background, IntegerHistogramPathEqualsSelectionPath) {
  sim::DetectorSpec d = detector(300, 200);
  std::mt19937_64 rng(2);
  const auto stars = grid(d, 20000.0, rng);
  sim::ExposureSpec exposure;
  exposure.sky_e_per_px = 300.0;
  exposure.seed = 3;
  const cv::Mat frame = startrack::image::to_mat(sim::render_frame(d, stars, exposure));
  cv::Mat as_float;
  frame.convertTo(as_float, CV_32F);
  const BackgroundMap a = estimate_background(view_of(frame));
  const BackgroundMap b = estimate_background(view_of(as_float));
  for (double y : {0.0, 57.0, 199.0}) {
    for (double x : {0.0, 150.5, 299.0}) {
      EXPECT_NEAR(a.level_at(x, y), b.level_at(x, y), 1e-3);
      EXPECT_NEAR(a.noise_at(x, y), b.noise_at(x, y), 1e-3);
    }
  }
}

}  // namespace
}  // namespace startrack::image
