// extraction_accuracy: completeness, false detections and centroid error of the star extractor
// versus SNR, next to the Cramer-Rao bound, on frames rendered by core/sim/detector with
// stars at random sub-pixel positions. Also the S-curve (bias versus sub-pixel phase).
//
//   extraction_accuracy [--sigma PX] [--method fit|win|cog] [--frames N] [--bits 8|12|16]
//                       [--gain E_PER_ADU] [--read E] [--sky E] [--seed S]
//
// SNR is the best achievable flux SNR of the star (flux / Cramer-Rao flux sigma, with
// position, flux and background unknown), so a row at SNR 50 holds stars of one flux.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "core/image/extract.hpp"
#include "core/image/opencv_interop.hpp"
#include "core/sim/detector.hpp"
#include "core/sim/psf_fisher.hpp"

namespace {

using startrack::image::CentroidMethod;
using startrack::image::ExtractOptions;
using startrack::sim::DetectorSpec;
using startrack::sim::ExposureSpec;
using startrack::sim::PointSource;

struct Args {
  double sigma_px = 1.0;
  CentroidMethod method = CentroidMethod::kGaussianFit;
  int frames = 6;
  int bits = 16;
  double gain = 2.0;
  double read_e = 5.0;
  double sky_e = 50.0;
  std::uint64_t seed = 1;
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    const char* v = argv[i + 1];
    if (key == "--sigma")
      a.sigma_px = std::atof(v);
    else if (key == "--frames")
      a.frames = std::atoi(v);
    else if (key == "--bits")
      a.bits = std::atoi(v);
    else if (key == "--gain")
      a.gain = std::atof(v);
    else if (key == "--read")
      a.read_e = std::atof(v);
    else if (key == "--sky")
      a.sky_e = std::atof(v);
    else if (key == "--seed")
      a.seed = std::strtoull(v, nullptr, 10);
    else if (key == "--method") {
      const std::string m = v;
      a.method = m == "win"   ? CentroidMethod::kWindowed
                 : m == "cog" ? CentroidMethod::kCentreOfGravity
                              : CentroidMethod::kGaussianFit;
    } else {
      std::fprintf(stderr, "unknown option %s\n", key.c_str());
      std::exit(2);
    }
  }
  return a;
}

DetectorSpec make_detector(const Args& a) {
  DetectorSpec d;
  d.width_px = 512;
  d.height_px = 512;
  d.pixel_pitch_um = 5.5;
  d.bit_depth = a.bits;
  d.gain_e_per_adu = a.gain;
  d.read_noise_e = a.read_e;
  d.dark_current_e_per_s = 0.0;
  d.full_well_e = 1e9;  // no saturation in the accuracy runs: the bound is for unsaturated stars
  d.bias_adu = a.bits == 8 ? 10.0 : 100.0;
  d.psf_sigma_px = a.sigma_px;
  return d;
}

// Flux (electrons) whose Cramer-Rao SNR is `snr` (bisection; the SNR grows with the flux).
double flux_for_snr(const DetectorSpec& d, double sky_e, double snr) {
  double lo = 1.0, hi = 1e9;
  for (int k = 0; k < 100; ++k) {
    const double mid = std::sqrt(lo * hi);
    const double s = startrack::sim::cramer_rao_bound(d, {10.3, 10.7, mid}, sky_e, 0.0).snr;
    (s < snr ? lo : hi) = mid;
  }
  return std::sqrt(lo * hi);
}

struct Row {
  double snr = 0.0;
  double truth = 0, found = 0, false_detections = 0;
  double sum_dx2 = 0.0, sum_dy2 = 0.0, sum_crb_x2 = 0.0, sum_crb_y2 = 0.0;
  double time_ms = 0.0;
  std::vector<double> phase, dx;  // for the S-curve
};

Row run_level(const Args& a, double snr, std::mt19937_64& rng) {
  const DetectorSpec d = make_detector(a);
  const double flux = flux_for_snr(d, a.sky_e, snr);
  ExtractOptions options;
  options.method = a.method;
  options.gain_e_per_adu = a.gain;
  options.psf_sigma_px = a.sigma_px;
  options.bit_depth = a.bits;
  Row row;
  row.snr = snr;
  std::uniform_real_distribution<double> phase(-0.5, 0.5);
  const int spacing = std::max(24, static_cast<int>(std::ceil(16.0 * a.sigma_px)));
  for (int f = 0; f < a.frames; ++f) {
    std::vector<PointSource> stars;
    for (int y = spacing; y < d.height_px - spacing / 2; y += spacing) {
      for (int x = spacing; x < d.width_px - spacing / 2; x += spacing) {
        stars.push_back({x + phase(rng), y + phase(rng), flux});
      }
    }
    ExposureSpec exposure;
    exposure.sky_e_per_px = a.sky_e;
    exposure.seed = rng();
    const cv::Mat frame =
        startrack::image::to_mat(startrack::sim::render_frame(d, stars, exposure));
    const std::clock_t t0 = std::clock();  // CPU time: the machine may be shared
    const auto result = startrack::image::extract_stars(startrack::image::view_of(frame), options);
    row.time_ms += 1e3 * static_cast<double>(std::clock() - t0) / CLOCKS_PER_SEC;
    std::vector<bool> used(result.stars.size(), false);
    for (const PointSource& s : stars) {
      ++row.truth;
      int best = -1;
      double best_d2 = 2.0 * 2.0;  // a match is within 2 px (far beyond any centroid error)
      for (std::size_t k = 0; k < result.stars.size(); ++k) {
        const double ddx = result.stars[k].x_px - s.x_px, ddy = result.stars[k].y_px - s.y_px;
        const double d2 = ddx * ddx + ddy * ddy;
        if (d2 < best_d2) {
          best_d2 = d2;
          best = static_cast<int>(k);
        }
      }
      const auto crb = startrack::sim::cramer_rao_bound(d, s, a.sky_e, 0.0);
      row.sum_crb_x2 += crb.sigma_x_px * crb.sigma_x_px;
      row.sum_crb_y2 += crb.sigma_y_px * crb.sigma_y_px;
      if (best < 0) {
        row.sum_crb_x2 -= crb.sigma_x_px * crb.sigma_x_px;  // only matched stars in the RMS
        row.sum_crb_y2 -= crb.sigma_y_px * crb.sigma_y_px;
        continue;
      }
      used[static_cast<std::size_t>(best)] = true;
      ++row.found;
      const double ex = result.stars[static_cast<std::size_t>(best)].x_px - s.x_px;
      const double ey = result.stars[static_cast<std::size_t>(best)].y_px - s.y_px;
      row.sum_dx2 += ex * ex;
      row.sum_dy2 += ey * ey;
      row.phase.push_back(s.x_px - std::round(s.x_px));
      row.dx.push_back(ex);
    }
    for (bool u : used) row.false_detections += u ? 0.0 : 1.0;
  }
  return row;
}

// S-curve: mean x error in 10 bins of the sub-pixel phase; the amplitude is the largest |mean|
// and its noise the largest standard error of a bin mean.
void s_curve(const Row& row, double& amplitude, double& noise) {
  constexpr int kBins = 10;
  std::vector<double> sum(kBins, 0.0), sum2(kBins, 0.0);
  std::vector<int> n(kBins, 0);
  for (std::size_t k = 0; k < row.phase.size(); ++k) {
    const int b = std::clamp(static_cast<int>((row.phase[k] + 0.5) * kBins), 0, kBins - 1);
    sum[static_cast<std::size_t>(b)] += row.dx[k];
    sum2[static_cast<std::size_t>(b)] += row.dx[k] * row.dx[k];
    ++n[static_cast<std::size_t>(b)];
  }
  amplitude = 0.0;
  noise = 0.0;
  for (int b = 0; b < kBins; ++b) {
    const auto i = static_cast<std::size_t>(b);
    if (n[i] < 2) continue;
    const double mean = sum[i] / n[i];
    const double var = sum2[i] / n[i] - mean * mean;
    amplitude = std::max(amplitude, std::abs(mean));
    noise = std::max(noise, std::sqrt(var / n[i]));
  }
}

}  // namespace

int main(int argc, char** argv) {
  const Args a = parse(argc, argv);
  std::mt19937_64 rng(a.seed);
  const DetectorSpec d = make_detector(a);
  std::printf(
      "# extraction_accuracy: %dx%d px, %d-bit, PSF sigma %.2f px, gain %.2f e-/ADU, read "
      "noise %.1f e-, sky %.1f e-/px, method %s, %d frames per row\n",
      d.width_px, d.height_px, a.bits, a.sigma_px, a.gain, a.read_e, a.sky_e,
      a.method == CentroidMethod::kGaussianFit ? "gaussian-fit"
      : a.method == CentroidMethod::kWindowed  ? "windowed"
                                               : "centre-of-gravity",
      a.frames);
  std::printf(
      "# SNR = flux / CRB(flux); rms = centroid error RMS vs truth; crb = Cramer-Rao bound\n");
  std::printf("%6s %9s %9s %8s %8s %8s %8s %8s %7s %7s %8s\n", "SNR", "flux_e", "complete",
              "false/fr", "rms_x", "rms_y", "crb_x", "crb_y", "rms/crb", "note", "cpu_ms");
  const double levels[] = {5, 7, 10, 15, 20, 30, 50, 100, 200, 500};
  double worst_ratio_at_20 = 0.0, rms_at_50 = 0.0;
  Row at_200;
  for (double snr : levels) {
    Row row = run_level(a, snr, rng);
    const double rx = row.found > 0 ? std::sqrt(row.sum_dx2 / row.found) : 0.0;
    const double ry = row.found > 0 ? std::sqrt(row.sum_dy2 / row.found) : 0.0;
    const double cx = row.found > 0 ? std::sqrt(row.sum_crb_x2 / row.found) : 0.0;
    const double cy = row.found > 0 ? std::sqrt(row.sum_crb_y2 / row.found) : 0.0;
    const double ratio = cx > 0 ? std::max(rx / cx, ry / cy) : 0.0;
    // The bound is for unsaturated stars: rows whose brightest pixel reaches the ADC maximum
    // (8-bit frames at high SNR) are marked and left out of the verdicts.
    const double flux_e = flux_for_snr(d, a.sky_e, snr);
    const double peak_fraction =
        std::pow(startrack::sim::gaussian_pixel_fraction(0, 0.0, a.sigma_px), 2);
    const double peak_adu = d.bias_adu + (a.sky_e + flux_e * peak_fraction) / d.gain_e_per_adu;
    const bool saturated = peak_adu >= d.adc_max_adu();
    if (snr >= 20 && !saturated) worst_ratio_at_20 = std::max(worst_ratio_at_20, ratio);
    if (snr == 50) rms_at_50 = std::hypot(rx, ry) / std::sqrt(2.0);
    std::printf("%6.0f %9.0f %8.2f%% %8.2f %8.4f %8.4f %8.4f %8.4f %7.3f %7s %8.2f\n", snr, flux_e,
                100.0 * row.found / row.truth, row.false_detections / a.frames, rx, ry, cx, cy,
                ratio, saturated ? "sat" : "", row.time_ms / a.frames);
    if (snr == 200) at_200 = std::move(row);
  }
  double amplitude = 0.0, noise = 0.0;
  s_curve(at_200, amplitude, noise);
  std::printf("# worst rms/crb at SNR >= 20 (unsaturated rows): %.3f (target <= 1.2)\n",
              worst_ratio_at_20);
  std::printf("# centroid rms per axis at SNR 50: %.4f px (target <= 0.05 px for sigma 1 px)\n",
              rms_at_50);
  std::printf(
      "# S-curve at SNR 200: max |mean x error| over 10 phase bins = %.4f px (bin noise %.4f "
      "px; target <= 0.01 px)\n",
      amplitude, noise);
  return 0;
}
