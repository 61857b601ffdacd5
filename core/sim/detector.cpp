// The detector renderer. See detector.hpp for the model and the pixel convention.
#include "core/sim/detector.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <unordered_set>

#include "core/common/input_error.hpp"

namespace startrack::sim {
namespace {

constexpr double kInvSqrt2 = 0.70710678118654752440;

// The largest frame the project handles (the extractor's stated limit is 4096 x 4096; the
// renderer allows a little more so that tests of the limit can be made).
constexpr int kMaxSidePx = 16384;

void require_finite(std::string_view what, double value, std::string_view source) {
  if (std::isnan(value)) throw_bad_value(what, "(missing)", source, "must be given");
  if (!std::isfinite(value)) throw_bad_value(what, value, source, "must be finite");
}

void require_positive(std::string_view what, double value, std::string_view source) {
  require_finite(what, value, source);
  if (!(value > 0.0)) throw_bad_value(what, value, source, "must be > 0");
}

void require_non_negative(std::string_view what, double value, std::string_view source) {
  require_finite(what, value, source);
  if (value < 0.0) throw_bad_value(what, value, source, "must be >= 0");
}

// Adds a separable pixel-integrated Gaussian of `flux_e` to `electrons`.
void add_gaussian(double x_px, double y_px, double flux_e, double sigma_px,
                  image::Raster<double>& electrons) {
  if (flux_e == 0.0 || sigma_px <= 0.0) return;
  const double reach = 6.0 * sigma_px + 1.0;
  const int x_lo = std::max(0, static_cast<int>(std::floor(x_px - reach)));
  const int x_hi = std::min(electrons.width_px() - 1, static_cast<int>(std::ceil(x_px + reach)));
  const int y_lo = std::max(0, static_cast<int>(std::floor(y_px - reach)));
  const int y_hi = std::min(electrons.height_px() - 1, static_cast<int>(std::ceil(y_px + reach)));
  if (x_lo > x_hi || y_lo > y_hi) return;
  std::vector<double> fx(static_cast<std::size_t>(x_hi - x_lo + 1));
  for (int i = x_lo; i <= x_hi; ++i) {
    fx[static_cast<std::size_t>(i - x_lo)] = gaussian_pixel_fraction(i, x_px, sigma_px);
  }
  for (int j = y_lo; j <= y_hi; ++j) {
    const double fy = flux_e * gaussian_pixel_fraction(j, y_px, sigma_px);
    if (fy == 0.0) continue;
    double* row = electrons.row(j);
    for (int i = x_lo; i <= x_hi; ++i) row[i] += fy * fx[static_cast<std::size_t>(i - x_lo)];
  }
}

void add_streak(const DetectorSpec& detector, const LineSource& line,
                image::Raster<double>& electrons) {
  const double length = std::hypot(line.x1_px - line.x0_px, line.y1_px - line.y0_px);
  // Sampled every 0.2 px: finer than any PSF the project uses (sigma >= 0.3 px), so the
  // sampled line is indistinguishable from the continuous one after the PSF blur.
  const int steps = std::max(1, static_cast<int>(std::ceil(length / 0.2)));
  for (int k = 0; k < steps; ++k) {
    const double t = (k + 0.5) / steps;
    const PointSource p{line.x0_px + t * (line.x1_px - line.x0_px),
                        line.y0_px + t * (line.y1_px - line.y0_px), line.flux_e / steps};
    add_point_source(detector, p, electrons);
  }
}

// Poisson deviate of mean `mean_e` (normal approximation above 1e5, where the Poisson
// skewness 1/sqrt(mean) < 0.3 % is far below anything measurable in a 16-bit pixel).
double poisson_electrons(double mean_e, std::mt19937_64& rng) {
  if (mean_e <= 0.0) return 0.0;
  if (mean_e > 1e5) {
    std::normal_distribution<double> normal(mean_e, std::sqrt(mean_e));
    return std::max(0.0, normal(rng));
  }
  std::poisson_distribution<long> poisson(mean_e);
  return static_cast<double>(poisson(rng));
}

}  // namespace

void DetectorSpec::validate(std::string_view source) const {
  if (width_px <= 0 || width_px > kMaxSidePx) {
    throw_bad_value("detector width_px", width_px, source,
                    "must be in [1, " + std::to_string(kMaxSidePx) + "]");
  }
  if (height_px <= 0 || height_px > kMaxSidePx) {
    throw_bad_value("detector height_px", height_px, source,
                    "must be in [1, " + std::to_string(kMaxSidePx) + "]");
  }
  require_positive("detector pixel_pitch_um", pixel_pitch_um, source);
  if (bit_depth != 8 && bit_depth != 12 && bit_depth != 16) {
    throw_bad_value("detector bit_depth", bit_depth, source, "must be 8, 12 or 16");
  }
  require_positive("detector gain_e_per_adu", gain_e_per_adu, source);
  require_non_negative("detector read_noise_e", read_noise_e, source);
  require_non_negative("detector dark_current_e_per_s", dark_current_e_per_s, source);
  require_positive("detector full_well_e", full_well_e, source);
  require_non_negative("detector bias_adu", bias_adu, source);
  if (bias_adu >= adc_max_adu()) {
    throw_bad_value("detector bias_adu", bias_adu, source,
                    "must be below the ADC maximum " + std::to_string(adc_max_adu()));
  }
  require_positive("detector psf_sigma_px", psf_sigma_px, source);
  if (psf_sigma_px > 100.0) {
    throw_bad_value("detector psf_sigma_px", psf_sigma_px, source, "must be <= 100 px");
  }
  require_non_negative("detector psf_halo_fraction", psf_halo_fraction, source);
  if (psf_halo_fraction > 1.0) {
    throw_bad_value("detector psf_halo_fraction", psf_halo_fraction, source, "must be <= 1");
  }
  require_non_negative("detector psf_halo_sigma_px", psf_halo_sigma_px, source);
  if (psf_halo_fraction > 0.0 && !(psf_halo_sigma_px > 0.0 && psf_halo_sigma_px <= 100.0)) {
    throw_bad_value("detector psf_halo_sigma_px", psf_halo_sigma_px, source,
                    "must be in (0, 100] px when psf_halo_fraction > 0");
  }
  require_non_negative("detector hot_pixel_fraction", hot_pixel_fraction, source);
  if (hot_pixel_fraction > 0.1) {
    throw_bad_value("detector hot_pixel_fraction", hot_pixel_fraction, source,
                    "must be <= 0.1 (a chip with more hot pixels is broken)");
  }
  require_non_negative("detector hot_pixel_current_e_per_s", hot_pixel_current_e_per_s, source);
  require_non_negative("detector hot_pixel_current_max_e_per_s", hot_pixel_current_max_e_per_s,
                       source);
  require_non_negative("detector spike_pixel_fraction", spike_pixel_fraction, source);
  if (spike_pixel_fraction > 0.1) {
    throw_bad_value("detector spike_pixel_fraction", spike_pixel_fraction, source,
                    "must be <= 0.1");
  }
  require_non_negative("detector spike_min_e", spike_min_e, source);
  require_non_negative("detector spike_max_e", spike_max_e, source);
  if (spike_pixel_fraction > 0.0 && !(spike_min_e > 0.0 && spike_max_e >= spike_min_e)) {
    throw_bad_value("detector spike_max_e", spike_max_e, source,
                    "must be >= spike_min_e > 0 when spike_pixel_fraction > 0");
  }
}

double gaussian_pixel_fraction(int i, double c_px, double sigma_px) {
  const double scale = kInvSqrt2 / sigma_px;
  return 0.5 * (std::erf((i + 0.5 - c_px) * scale) - std::erf((i - 0.5 - c_px) * scale));
}

void add_point_source(const DetectorSpec& detector, const PointSource& source,
                      image::Raster<double>& electrons) {
  const double halo = detector.psf_halo_fraction;
  add_gaussian(source.x_px, source.y_px, source.flux_e * (1.0 - halo), detector.psf_sigma_px,
               electrons);
  if (halo > 0.0) {
    add_gaussian(source.x_px, source.y_px, source.flux_e * halo, detector.psf_halo_sigma_px,
                 electrons);
  }
}

std::vector<image::PixelIndex> hot_pixel_positions(const DetectorSpec& detector) {
  const auto total = static_cast<std::uint64_t>(detector.width_px) *
                     static_cast<std::uint64_t>(detector.height_px);
  const auto count = static_cast<std::uint64_t>(
      std::llround(detector.hot_pixel_fraction * static_cast<double>(total)));
  std::vector<image::PixelIndex> positions;
  if (count == 0) return positions;
  std::mt19937_64 rng(detector.hot_pixel_seed);
  std::uniform_int_distribution<std::uint64_t> pick(0, total - 1);
  std::unordered_set<std::uint64_t> taken;
  positions.reserve(static_cast<std::size_t>(count));
  while (positions.size() < count) {
    const std::uint64_t index = pick(rng);
    if (!taken.insert(index).second) continue;
    const auto w = static_cast<std::uint64_t>(detector.width_px);
    positions.push_back({static_cast<int>(index % w), static_cast<int>(index / w)});
  }
  return positions;
}

std::vector<double> hot_pixel_currents_e_per_s(const DetectorSpec& detector) {
  const std::size_t count = hot_pixel_positions(detector).size();
  const double lo = detector.hot_pixel_current_e_per_s;
  const double hi = detector.hot_pixel_current_max_e_per_s;
  if (!(hi > lo) || !(lo > 0.0)) return std::vector<double>(count, lo);
  // Its own stream (seeded from the hot-pixel seed, not the positions' stream), so adding the
  // spread does not move the hot pixels.
  std::mt19937_64 rng(detector.hot_pixel_seed ^ 0x9e3779b97f4a7c15ULL);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<double> out(count);
  for (double& c : out) c = lo * std::exp(unit(rng) * std::log(hi / lo));
  return out;
}

image::Raster<double> render_expected_electrons(const DetectorSpec& detector,
                                                std::span<const PointSource> sources,
                                                const ExposureSpec& exposure) {
  detector.validate("render_expected_electrons");
  require_non_negative("exposure_s", exposure.exposure_s, "render_expected_electrons");
  require_non_negative("sky_e_per_px", exposure.sky_e_per_px, "render_expected_electrons");
  const double floor_e =
      exposure.sky_e_per_px + detector.dark_current_e_per_s * exposure.exposure_s;
  image::Raster<double> electrons(detector.width_px, detector.height_px, floor_e);
  for (const PointSource& s : sources) {
    if (!std::isfinite(s.x_px) || !std::isfinite(s.y_px) || !std::isfinite(s.flux_e) ||
        s.flux_e < 0.0) {
      throw_bad_value("point source flux_e", s.flux_e, "render_expected_electrons",
                      "and its position must be finite, flux >= 0");
    }
    add_point_source(detector, s, electrons);
  }
  for (const LineSource& line : exposure.streaks) add_streak(detector, line, electrons);
  const std::vector<image::PixelIndex> hot = hot_pixel_positions(detector);
  const std::vector<double> current = hot_pixel_currents_e_per_s(detector);
  for (std::size_t k = 0; k < hot.size(); ++k) {
    electrons.at(hot[k].y, hot[k].x) += current[k] * exposure.exposure_s;
  }
  return electrons;
}

image::Image render_frame_from_expected(const DetectorSpec& detector,
                                        const image::Raster<double>& expected_e,
                                        const ExposureSpec& exposure) {
  detector.validate("render_frame");
  if (expected_e.height_px() != detector.height_px || expected_e.width_px() != detector.width_px) {
    throw InputError("render_frame: expected-electrons image of " +
                     std::to_string(expected_e.width_px()) + " x " +
                     std::to_string(expected_e.height_px()) + " px is not of the detector size");
  }
  std::mt19937_64 rng(exposure.seed);
  image::Raster<double> electrons(expected_e.width_px(), expected_e.height_px());
  for (int y = 0; y < expected_e.height_px(); ++y) {
    const double* in = expected_e.row(y);
    double* out = electrons.row(y);
    for (int x = 0; x < expected_e.width_px(); ++x) out[x] = poisson_electrons(in[x], rng);
  }
  // Cosmic rays: straight tracks of 1-8 px at a random angle, energy exponential about the
  // mean, deposited directly in the pixels (charge, not light: no PSF).
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::exponential_distribution<double> energy(1.0 / std::max(1.0, exposure.cosmic_ray_energy_e));
  for (int k = 0; k < exposure.cosmic_ray_count; ++k) {
    const double x0 = unit(rng) * (electrons.width_px() - 1);
    const double y0 = unit(rng) * (electrons.height_px() - 1);
    const double angle = unit(rng) * 6.283185307179586;
    const int length = 1 + static_cast<int>(unit(rng) * 8.0);
    const double per_pixel = energy(rng) / length;
    for (int s = 0; s < length; ++s) {
      const int x = static_cast<int>(std::lround(x0 + s * std::cos(angle)));
      const int y = static_cast<int>(std::lround(y0 + s * std::sin(angle)));
      if (x >= 0 && y >= 0 && x < electrons.width_px() && y < electrons.height_px()) {
        electrons.at(y, x) += per_pixel;
      }
    }
  }
  // Impulse noise: single pixels of log-uniform charge at random places of this frame.
  const auto pixels = static_cast<double>(electrons.width_px()) * electrons.height_px();
  const auto spikes = static_cast<long>(std::llround(detector.spike_pixel_fraction * pixels));
  const double spike_span = std::log(std::max(detector.spike_max_e, detector.spike_min_e) /
                                     std::max(detector.spike_min_e, 1e-300));
  for (long k = 0; k < spikes; ++k) {
    const int x =
        std::min(electrons.width_px() - 1, static_cast<int>(unit(rng) * electrons.width_px()));
    const int y =
        std::min(electrons.height_px() - 1, static_cast<int>(unit(rng) * electrons.height_px()));
    electrons.at(y, x) += detector.spike_min_e * std::exp(unit(rng) * spike_span);
  }
  std::normal_distribution<double> read(0.0, detector.read_noise_e);
  const double adc_max = detector.adc_max_adu();
  const bool eight_bit = detector.bit_depth == 8;
  image::Image frame(expected_e.width_px(), expected_e.height_px(),
                     eight_bit ? image::PixelType::kU8 : image::PixelType::kU16);
  for (int y = 0; y < electrons.height_px(); ++y) {
    const double* e = electrons.row(y);
    for (int x = 0; x < electrons.width_px(); ++x) {
      const double collected = std::min(e[x], detector.full_well_e);
      const double noisy = collected + (detector.read_noise_e > 0.0 ? read(rng) : 0.0);
      const double adu =
          std::clamp(std::round(noisy / detector.gain_e_per_adu + detector.bias_adu), 0.0, adc_max);
      if (eight_bit) {
        frame.row<std::uint8_t>(y)[x] = static_cast<std::uint8_t>(adu);
      } else {
        frame.row<std::uint16_t>(y)[x] = static_cast<std::uint16_t>(adu);
      }
    }
  }
  return frame;
}

image::Image render_frame(const DetectorSpec& detector, std::span<const PointSource> sources,
                          const ExposureSpec& exposure) {
  return render_frame_from_expected(
      detector, render_expected_electrons(detector, sources, exposure), exposure);
}

}  // namespace startrack::sim
