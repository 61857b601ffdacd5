// Tests of the detector renderer (core/sim/detector).
#include "core/sim/detector.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/common/input_error.hpp"
#include "core/image/opencv_interop.hpp"
#include "core/sim/psf_fisher.hpp"

namespace startrack::sim {
namespace {

DetectorSpec test_detector() {
  DetectorSpec d;
  d.width_px = 64;
  d.height_px = 48;
  d.pixel_pitch_um = 5.5;
  d.bit_depth = 16;
  d.gain_e_per_adu = 1.0;
  d.read_noise_e = 5.0;
  d.dark_current_e_per_s = 0.0;
  d.full_well_e = 30000.0;
  d.bias_adu = 100.0;
  d.psf_sigma_px = 1.0;
  return d;
}

TEST(Detector, ValidateNamesMissingAndNegativeValues) {
  DetectorSpec missing;
  EXPECT_THROW(missing.validate("test"), InputError);
  DetectorSpec d = test_detector();
  EXPECT_NO_THROW(d.validate("test"));
  d.gain_e_per_adu = std::nan("");
  try {
    d.validate("sensor.yaml");
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("gain_e_per_adu"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sensor.yaml"), std::string::npos) << e.what();
  }
  d = test_detector();
  d.read_noise_e = -1.0;
  EXPECT_THROW(d.validate("t"), InputError);
  d = test_detector();
  d.bit_depth = 10;
  EXPECT_THROW(d.validate("t"), InputError);
  d = test_detector();
  d.width_px = 0;
  EXPECT_THROW(d.validate("t"), InputError);
  d = test_detector();
  d.psf_halo_fraction = 0.2;  // halo without a width
  EXPECT_THROW(d.validate("t"), InputError);
}

// Pixel integration conserves flux, and the first moment of a pixel-integrated Gaussian is its
// centre up to aliasing terms of order exp(-2 pi^2 sigma^2) ~ 3e-9 for sigma = 1 px (Poisson
// summation formula), hence the 1e-6 px tolerance.
TEST(Detector, ExpectedImageConservesFluxAndCentre) {
  const DetectorSpec d = test_detector();
  const std::vector<PointSource> stars{{20.3, 17.75, 10000.0}};
  ExposureSpec exposure;
  const cv::Mat e = startrack::image::to_mat(render_expected_electrons(d, stars, exposure));
  double sum = 0.0, sx = 0.0, sy = 0.0;
  for (int y = 0; y < e.rows; ++y) {
    for (int x = 0; x < e.cols; ++x) {
      const double v = e.at<double>(y, x);
      sum += v;
      sx += v * x;
      sy += v * y;
    }
  }
  EXPECT_NEAR(sum, 10000.0, 1e-6);  // 6-sigma truncation loses < 1e-8 of the flux
  EXPECT_NEAR(sx / sum, 20.3, 1e-6);
  EXPECT_NEAR(sy / sum, 17.75, 1e-6);
}

// A flat sky of N e- with gain 1 has variance N + read^2 + 1/12 (quantisation) ADU^2. The
// sample variance of n pixels has standard deviation var*sqrt(2/n); allow 5 of those.
TEST(Detector, FlatFrameHasPoissonPlusReadNoise) {
  DetectorSpec d = test_detector();
  d.width_px = 256;
  d.height_px = 256;
  ExposureSpec exposure;
  exposure.sky_e_per_px = 400.0;
  exposure.seed = 7;
  const cv::Mat frame = startrack::image::to_mat(render_frame(d, {}, exposure));
  ASSERT_EQ(frame.type(), CV_16UC1);
  cv::Scalar mean, stddev;
  cv::meanStdDev(frame, mean, stddev);
  const double expected_var = 400.0 + 25.0 + 1.0 / 12.0;
  const double n = 256.0 * 256.0;
  EXPECT_NEAR(mean[0], 500.0, 5.0 * std::sqrt(expected_var / n));
  EXPECT_NEAR(stddev[0] * stddev[0], expected_var, 5.0 * expected_var * std::sqrt(2.0 / n));
}

TEST(Detector, SameSeedSameFrameAndSaturation) {
  DetectorSpec d = test_detector();
  const std::vector<PointSource> stars{{30.0, 20.0, 1e7}, {10.2, 10.7, 3000.0}};
  ExposureSpec exposure;
  exposure.sky_e_per_px = 50.0;
  exposure.seed = 3;
  exposure.cosmic_ray_count = 2;
  const cv::Mat a = startrack::image::to_mat(render_frame(d, stars, exposure));
  const cv::Mat b = startrack::image::to_mat(render_frame(d, stars, exposure));
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  // The bright star saturates at the full well: 30000 e- / 1 e-/ADU + 100 bias (+ read noise).
  EXPECT_NEAR(a.at<std::uint16_t>(20, 30), 30100.0, 6.0 * d.read_noise_e);
  exposure.seed = 4;
  const cv::Mat c = startrack::image::to_mat(render_frame(d, stars, exposure));
  EXPECT_GT(cv::norm(a, c, cv::NORM_INF), 0.0);
}

TEST(Detector, EightBitFrameClampsAtAdcMax) {
  DetectorSpec d = test_detector();
  d.bit_depth = 8;
  d.bias_adu = 10.0;
  d.gain_e_per_adu = 10.0;
  const std::vector<PointSource> stars{{30.0, 20.0, 1e6}};
  ExposureSpec exposure;
  const cv::Mat frame = startrack::image::to_mat(render_frame(d, stars, exposure));
  ASSERT_EQ(frame.type(), CV_8UC1);
  EXPECT_EQ(frame.at<std::uint8_t>(20, 30), 255);
}

TEST(Detector, HotPixelsAreAFixedPattern) {
  DetectorSpec d = test_detector();
  d.hot_pixel_fraction = 0.01;
  const auto first = hot_pixel_positions(d);
  EXPECT_EQ(first.size(), static_cast<std::size_t>(std::lround(0.01 * 64 * 48)));
  EXPECT_EQ(first, hot_pixel_positions(d));
  ExposureSpec exposure;
  exposure.exposure_s = 0.5;
  const cv::Mat e = startrack::image::to_mat(render_expected_electrons(d, {}, exposure));
  EXPECT_DOUBLE_EQ(e.at<double>(first[0].y, first[0].x), 0.5 * d.hot_pixel_current_e_per_s);
}

// The numerical Cramer-Rao bound against its closed-form limits for a well-sampled Gaussian
// (sigma 3 px, where pixelation acts as sigma^2 -> sigma^2 + 1/12 to better than 0.1 %):
//   background-limited: sigma_x = sqrt(8 pi) s^2 sqrt(v_b) / F
//   source-limited:     sigma_x = s / sqrt(F)
// (docs/image-and-extraction.md). 1 % covers the neglected star photons (0.2 % of v_b at the
// peak in the first case) and the finite window.
TEST(CramerRao, MatchesClosedFormLimits) {
  DetectorSpec d = test_detector();
  d.psf_sigma_px = 3.0;
  d.read_noise_e = 0.0;
  d.gain_e_per_adu = 1e-3;  // quantisation variance g^2/12 negligible
  const double s2 = 9.0 + 1.0 / 12.0;
  const double flux = 1000.0, sky = 10000.0;
  const auto background_limited = cramer_rao_bound(d, {10.2, 10.7, flux}, sky, 0.0);
  const double expected_bg = std::sqrt(8.0 * 3.14159265358979 * sky) * s2 / flux;
  EXPECT_NEAR(background_limited.sigma_x_px / expected_bg, 1.0, 0.01);
  EXPECT_NEAR(background_limited.sigma_y_px / expected_bg, 1.0, 0.01);
  const double bright = 1e6;
  const auto source_limited = cramer_rao_bound(d, {10.2, 10.7, bright}, 0.0, 0.0);
  EXPECT_NEAR(source_limited.sigma_x_px / (std::sqrt(s2) / std::sqrt(bright)), 1.0, 0.01);
  // The flux SNR of a source-limited star is sqrt(F).
  EXPECT_NEAR(source_limited.snr / std::sqrt(bright), 1.0, 0.01);
}

}  // namespace
}  // namespace startrack::sim
