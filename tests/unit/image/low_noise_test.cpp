// Issue 18: noise, SNR and shape on quantised low-noise 8-bit frames (read noise ~1 ADU,
// background near 0, hot pixels and impulse spikes of 5-40 ADU), rendered by core/sim.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "core/image/background.hpp"
#include "core/image/extract.hpp"
#include "core/image/quantised_noise.hpp"
#include "core/image/sharpness.hpp"
#include "core/sim/detector.hpp"

namespace startrack::image {
namespace {

using sim::DetectorSpec;
using sim::ExposureSpec;
using sim::PointSource;

constexpr double kPi = 3.14159265358979323846;

// The hard class: 8-bit, gain 6 e-/ADU, read noise `read_adu` ADU, bias `bias_adu`.
DetectorSpec hard_detector(double read_adu, double bias_adu, int width = 1392, int height = 1040) {
  DetectorSpec d;
  d.width_px = width;
  d.height_px = height;
  d.pixel_pitch_um = 6.45;
  d.bit_depth = 8;
  d.gain_e_per_adu = 6.0;
  d.read_noise_e = 6.0 * read_adu;
  d.full_well_e = 18000.0;
  d.bias_adu = bias_adu;
  d.psf_sigma_px = 0.9;
  return d;
}

void add_defects(DetectorSpec& d) {
  d.hot_pixel_fraction = 2e-3;
  d.hot_pixel_current_e_per_s = 600.0;  // 5 ADU in 50 ms
  d.hot_pixel_current_max_e_per_s = 4800.0;
  d.spike_pixel_fraction = 1e-3;
  d.spike_min_e = 30.0;
  d.spike_max_e = 240.0;
}

// The scatter of the pixel values a normal noise of sigma ADU gives after rounding to whole
// ADU (Sheppard: sigma^2 + 1/12), the noise the estimator must report.
double quantised_scatter(double sigma_adu) {
  return std::sqrt(sigma_adu * sigma_adu + 1.0 / 12.0);
}

struct NoiseCase {
  double read_adu, bias_adu;
  bool defects;
};

class QuantisedNoise : public ::testing::TestWithParam<NoiseCase> {};

// The frame-wide noise (median of the mesh) against the known one. Statistical tolerance:
// ~370 cells of 256 samples; one cell's sigma is good to ~6 % (1/sqrt(2 n) with the
// truncation's ~1.3x), the median of the filtered mesh to ~0.5 %; 3 % is 6 of those and
// leaves room for the 1/12 approximation at sigma 0.5 ADU (0.5 %). The old estimator gave
// 0.5-0.63 ADU at sigma 1 ADU with the bias at 0-1 ADU.
TEST_P(QuantisedNoise, MeshNoiseIsTheQuantisedScatter) {
  const NoiseCase c = GetParam();
  DetectorSpec d = hard_detector(c.read_adu, c.bias_adu);
  if (c.defects) add_defects(d);
  ExposureSpec e;
  e.exposure_s = 0.05;
  e.seed = 18;
  const Image frame = sim::render_frame(d, {}, e);
  const BackgroundMap map = estimate_background(view_of(frame));
  const double expected = quantised_scatter(c.read_adu);
  EXPECT_NEAR(map.median_noise(), expected, 0.03 * expected)
      << "read " << c.read_adu << " ADU, bias " << c.bias_adu;
  // The level is the bias (the mean of the unclipped noise), good to sigma / sqrt(256) per
  // cell, far better over the mesh: 0.05 ADU.
  EXPECT_NEAR(map.median_level(), c.bias_adu, 0.05);
}

INSTANTIATE_TEST_SUITE_P(EightBit, QuantisedNoise,
                         ::testing::Values(NoiseCase{1.0, 10.0, false}, NoiseCase{1.0, 1.0, false},
                                           NoiseCase{1.0, 0.0, false}, NoiseCase{1.0, 1.0, true},
                                           NoiseCase{0.5, 5.0, false}, NoiseCase{0.7, 1.0, true},
                                           NoiseCase{2.0, 2.0, true}, NoiseCase{3.0, 20.0, false}));

TEST(QuantisedNoiseFit, RecoversLevelAndSigmaOfAClippedHistogram) {
  // Exact expected counts of level 0.7, sigma 1.1, clipped at 0, plus an upper-tail
  // population (stars, hot pixels) the fit must ignore.
  const double level = 0.7, sigma = 1.1;
  std::vector<std::uint32_t> counts(40, 0);
  auto phi = [](double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); };
  for (int k = 0; k < 40; ++k) {
    const double lo = k == 0 ? 0.0 : phi((k - 0.5 - level) / sigma);
    const double hi = phi((k + 0.5 - level) / sigma);
    counts[static_cast<std::size_t>(k)] = static_cast<std::uint32_t>(std::lround(1e6 * (hi - lo)));
  }
  for (int k = 8; k < 40; ++k) counts[static_cast<std::size_t>(k)] += 2000;
  const auto fit = fit_quantised_normal(counts, 0, 0, 1.0, 1.0);
  ASSERT_TRUE(fit.has_value());
  EXPECT_NEAR(fit->level_adu, level, 0.01);
  EXPECT_NEAR(fit->sigma_adu, sigma, 0.01);
}

// Stars at a known expected SNR on the hard frame: the extractor's snr (with the gain given,
// so that the stars' photon noise counts) agrees with the SNR of the pixels, and the flux
// errors it states agree with the scatter of the measured fluxes.
TEST(LowNoiseSnr, ReportedSnrIsTheMeasuredOne) {
  DetectorSpec d = hard_detector(1.0, 1.0, 1024, 1024);
  add_defects(d);
  const double g = d.gain_e_per_adu;
  // Background-limited flux SNR of a Gaussian PSF (docs/image-and-extraction.md):
  // var = F + 4 pi sigma^2 (r^2 + g^2 / 12), electrons.
  const double v_b = d.read_noise_e * d.read_noise_e + g * g / 12.0;
  const double area = 4.0 * kPi * d.psf_sigma_px * d.psf_sigma_px;
  auto snr_of = [&](double flux_e) { return flux_e / std::sqrt(flux_e + area * v_b); };
  // Flux for SNR 10 (above the detection limit, so selection does not bias the fluxes).
  double flux_e = 100.0;
  while (snr_of(flux_e) < 10.0) flux_e *= 1.01;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> phase(-0.5, 0.5);
  std::vector<PointSource> stars;
  for (int y = 16; y < d.height_px - 16; y += 32) {
    for (int x = 16; x < d.width_px - 16; x += 32) {
      stars.push_back({x + phase(rng), y + phase(rng), flux_e});
    }
  }
  ExposureSpec e;
  e.exposure_s = 0.05;
  e.seed = 3;
  const Image frame = sim::render_frame(d, stars, e);
  ExtractOptions o;
  o.gain_e_per_adu = g;
  const ExtractionResult r = extract_stars(view_of(frame), o);
  std::vector<double> snr, pull, flux;
  for (const PointSource& s : stars) {
    const Star* best = nullptr;
    for (const Star& m : r.stars) {
      if (std::hypot(m.x_px - s.x_px, m.y_px - s.y_px) < 1.5) best = &m;
    }
    if (best == nullptr) continue;
    snr.push_back(best->snr);
    flux.push_back(best->flux_adu);
    pull.push_back((best->flux_adu - flux_e / g) / best->flux_err_adu);
  }
  ASSERT_GT(snr.size(), 0.95 * static_cast<double>(stars.size()));  // of 1024 stars
  auto mean_of = [](const std::vector<double>& v) {
    double m = 0.0;
    for (double x : v) m += x / static_cast<double>(v.size());
    return m;
  };
  auto std_of = [&](const std::vector<double>& v) {
    const double m = mean_of(v);
    double var = 0.0;
    for (double x : v) var += (x - m) * (x - m) / static_cast<double>(v.size() - 1);
    return std::sqrt(var);
  };
  // The SNR the pixels give: the true flux over the measured fluxes' scatter (the fit has
  // the PSF width free, so it is below the fixed-width bound snr_of, ~10 / 1.6 here). The
  // reported snr must be that one: its median within 10 % (the scatter of ~1000 fluxes is
  // itself good to 2.2 %; 10 % is 4.5 of those).
  const double measured_snr = (flux_e / g) / std_of(flux);
  std::sort(snr.begin(), snr.end());
  EXPECT_NEAR(snr[snr.size() / 2], measured_snr, 0.1 * measured_snr)
      << "the bound for a fixed-width fit is 10";
  // The stated flux errors are honest: the pulls have unit scatter (+-15 %, 7 sigma of the
  // 1000-star sample) and no gross bias (< 0.3 flux sigma).
  EXPECT_NEAR(std_of(pull), 1.0, 0.15);
  EXPECT_NEAR(mean_of(pull), 0.0, 0.3);
}

// The shape test on rendered pixels: single bright pixels (hot pixels and spikes of 5-40 ADU)
// come out below 0, faint stars (SNR 6) above.
TEST(ShapeTest, StarsPassAndSinglePixelsFail) {
  DetectorSpec d = hard_detector(1.0, 1.0, 1024, 1024);
  const double g = d.gain_e_per_adu;
  const double v_b = d.read_noise_e * d.read_noise_e + g * g / 12.0;
  const double area = 4.0 * kPi * d.psf_sigma_px * d.psf_sigma_px;
  double flux_e = 50.0;
  while (flux_e / std::sqrt(flux_e + area * v_b) < 6.0) flux_e *= 1.01;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> phase(-0.5, 0.5);
  std::vector<PointSource> stars;
  for (int y = 16; y < d.height_px - 16; y += 32) {
    for (int x = 16; x < d.width_px - 16; x += 32) {
      stars.push_back({x + phase(rng), y + phase(rng), flux_e});
    }
  }
  ExposureSpec e;
  e.exposure_s = 0.05;
  e.seed = 5;
  Image frame = sim::render_frame(d, stars, e);
  const double noise = quantised_scatter(1.0);
  int stars_kept = 0;
  for (const PointSource& s : stars) {
    stars_kept += psf_over_pixel_chi2(view_of(frame), s.x_px, s.y_px, 1.0, noise, 0.9, 255.0) > 0.0;
  }
  // A star of SNR 6 scores ~SNR^2 (1 - g_p^2 / |g|^2) ~ 25 with a spread of ~2 SNR = 12: about
  // 2 % below 0. Asserted: >= 95 % of the 1024 kept (4 sigma of the binomial below 98 %).
  EXPECT_GE(stars_kept, static_cast<int>(0.95 * static_cast<double>(stars.size())));

  // Single pixels of 5-40 ADU at pixel centres between the stars (offset 16 px).
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int pixels = 0, pixels_rejected = 0;
  for (int y = 32; y < d.height_px - 32; y += 32) {
    for (int x = 32; x < d.width_px - 32; x += 32) {
      const double h = 5.0 * std::exp(unit(rng) * std::log(8.0));
      auto& v = frame.row<std::uint8_t>(y)[x];
      v = static_cast<std::uint8_t>(std::min(255.0, v + std::round(h)));
      // The position the extractor would give: the pixel itself.
      pixels_rejected +=
          psf_over_pixel_chi2(view_of(frame), x, y, 1.0, noise, 0.9, 255.0) < 0.0 ? 1 : 0;
      ++pixels;
    }
  }
  // A 5-ADU pixel scores -(5 / 1.04)^2 (1 - 0.29) = -16 with a spread of ~8: ~2 % above 0 at
  // the faint end, none above 10 ADU; over the log-uniform mix >= 97 % must be rejected.
  EXPECT_GE(pixels_rejected, static_cast<int>(0.97 * pixels));
}

// The stars' centroid errors with the gain NOT given (as `startrack solve` runs): the fit's
// background-only weights leave out the stars' photon noise, which on this 1 ADU background
// is most of the error of a bright star (for a star of F e-, the variance of the
// background-weighted centroid is (1 + (4/9) F / (2 pi s^2 b)) x the background-only one, s
// the pixel-widened PSF sigma and b the background variance in e-^2: 1.45x at 220 e-, 20x at
// 9200 e-). The extractor estimates the gain from the fits' chi-square and adds the photon
// term: the stated errors must describe the measured scatter at every brightness.
TEST(LowNoiseCentroid, ErrorsWithoutTheGainIncludeThePhotonNoise) {
  DetectorSpec d = hard_detector(1.0, 1.0, 1024, 1024);
  const double g = d.gain_e_per_adu;
  // Three brightnesses, interleaved on one grid: ~320 stars each. 250 e- is SNR ~8 (the hard
  // set's faint matched stars), 1500 e- ~40, 5000 e- ~120 (peak ~140 ADU, unsaturated).
  const std::vector<double> levels_e{250.0, 1500.0, 5000.0};
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> phase(-0.5, 0.5);
  std::vector<PointSource> stars;
  std::vector<int> level_of;
  int k = 0;
  for (int y = 16; y < d.height_px - 16; y += 32) {
    for (int x = 16; x < d.width_px - 16; x += 32, ++k) {
      stars.push_back({x + phase(rng), y + phase(rng), levels_e[static_cast<std::size_t>(k % 3)]});
      level_of.push_back(k % 3);
    }
  }
  ExposureSpec e;
  e.exposure_s = 0.05;
  e.seed = 9;
  const Image frame = sim::render_frame(d, stars, e);
  const ExtractionResult r = extract_stars(view_of(frame), ExtractOptions{});  // gain unknown
  // The gain the fits imply: the weighted median over the ~640 stars at SNR >= 10, each
  // of which tells 1 / g to ~40 % (photon-limited), so its noise is ~2 %. It reads ~10 %
  // high (6.62 here): the wing pixels clipped at 0 ADU (bias 1 ADU) scatter less than the
  // unclipped noise the weights assume, which lowers the chi-square. 20 % holds both.
  EXPECT_NEAR(r.gain_estimate_e_per_adu, g, 0.2 * g);
  std::vector<std::vector<double>> pulls(levels_e.size()), pulls_without(levels_e.size());
  for (std::size_t i = 0; i < stars.size(); ++i) {
    const PointSource& s = stars[i];
    const Star* best = nullptr;
    for (const Star& m : r.stars) {
      if (std::hypot(m.x_px - s.x_px, m.y_px - s.y_px) < 1.5) best = &m;
    }
    if (best == nullptr || best->flags != 0) continue;
    auto& p = pulls[static_cast<std::size_t>(level_of[i])];
    p.push_back((best->x_px - s.x_px) / best->x_err_px);
    p.push_back((best->y_px - s.y_px) / best->y_err_px);
    // The detection's significance stays background-only: = snr without the gain.
    EXPECT_EQ(best->detection_snr, best->snr);
  }
  auto rms = [](const std::vector<double>& v) {
    double sum = 0.0;
    for (double x : v) sum += x * x;
    return std::sqrt(sum / static_cast<double>(v.size()));
  };
  for (std::size_t l = 0; l < levels_e.size(); ++l) {
    // ~640 pulls per level (2 axes): the RMS of n unit normals has a standard deviation of
    // 1 / sqrt(2 n) = 0.028. Band: 1 +- 0.15, 5 of those plus the fit's ~5 % above the
    // Cramer-Rao bound (docs/image-and-extraction.md); measured 1.06-1.08. Without the
    // photon term the RMS is 1.30 at 250 e-, 2.07 at 1500 e- and 3.46 at 5000 e-.
    ASSERT_GT(pulls[l].size(), 500u) << levels_e[l] << " e-";
    EXPECT_NEAR(rms(pulls[l]), 1.0, 0.15) << levels_e[l] << " e-";
  }
}

// With the gain given the flux error has the photon noise in it, and snr with it; the
// detection's significance (the point-source cut's) does not: the same stars pass the cut
// whether or not the gain is known.
TEST(LowNoiseSnr, DetectionSnrIsBackgroundOnlyWithTheGainGiven) {
  DetectorSpec d = hard_detector(1.0, 1.0, 512, 512);
  std::vector<PointSource> stars;
  for (int y = 32; y < d.height_px - 32; y += 64) {
    for (int x = 32; x < d.width_px - 32; x += 64) stars.push_back({x + 0.3, y - 0.2, 3000.0});
  }
  ExposureSpec e;
  e.exposure_s = 0.05;
  e.seed = 4;
  const Image frame = sim::render_frame(d, stars, e);
  ExtractOptions with_gain;
  with_gain.gain_e_per_adu = d.gain_e_per_adu;
  const ExtractionResult known = extract_stars(view_of(frame), with_gain);
  const ExtractionResult unknown = extract_stars(view_of(frame), ExtractOptions{});
  EXPECT_EQ(known.gain_estimate_e_per_adu, 0.0);  // nothing to estimate
  ASSERT_EQ(known.stars.size(), stars.size());
  ASSERT_EQ(unknown.stars.size(), stars.size());
  for (std::size_t i = 0; i < known.stars.size(); ++i) {
    const Star& a = known.stars[i];
    const Star* b = nullptr;
    for (const Star& m : unknown.stars) {
      if (std::hypot(m.x_px - a.x_px, m.y_px - a.y_px) < 0.5) b = &m;
    }
    ASSERT_NE(b, nullptr);
    // 3000 e- on 1 ADU of background: photon noise 2.2x the background's in the flux
    // variance, so snr falls to ~0.55 x the detection's significance.
    EXPECT_LT(a.snr, 0.7 * a.detection_snr);
    // The two fits' background-only significance agree (different weights, the same
    // background noise): within 10 %.
    EXPECT_NEAR(a.detection_snr, b->detection_snr, 0.1 * b->detection_snr);
  }
}

}  // namespace
}  // namespace startrack::image
