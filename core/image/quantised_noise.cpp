// Maximum-likelihood level and noise of quantised, floor-clipped pixel values. See
// quantised_noise.hpp.
#include "core/image/quantised_noise.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace startrack::image {
namespace {

constexpr double kInvSqrt2 = 0.70710678118654752440;
// Upper end of the fitted range, in sigma above the level: the truncated likelihood ignores
// everything above (stars, hot pixels), at a cost of ~1 % in the noise's statistical error.
constexpr double kUpperSigma = 2.5;
constexpr double kLowerSigma = 6.0;

double phi(double z) {
  return 0.5 * std::erfc(-z * kInvSqrt2);
}

struct Window {
  long lo = 0, hi = 0;  // values, inclusive
  bool lo_is_floor = false;
};

// Negative log-likelihood of the counts in `w` given (level, sigma), truncated to `w`.
double nll(std::span<const std::uint32_t> counts, long first_value, const Window& w, double level,
           double sigma) {
  if (!(sigma > 1e-3)) return std::numeric_limits<double>::infinity();
  const double inv = 1.0 / sigma;
  double total = 0.0, sum = 0.0;
  double lower = w.lo_is_floor ? 0.0 : phi((static_cast<double>(w.lo) - 0.5 - level) * inv);
  const double window_lower = lower;
  for (long v = w.lo; v <= w.hi; ++v) {
    const double upper = phi((static_cast<double>(v) + 0.5 - level) * inv);
    const auto c = static_cast<double>(counts[static_cast<std::size_t>(v - first_value)]);
    if (c > 0.0) {
      const double p = upper - lower;
      if (!(p > 1e-300)) return std::numeric_limits<double>::infinity();
      sum += c * std::log(p);
      total += c;
    }
    lower = upper;
  }
  const double p_window = lower - window_lower;
  if (!(p_window > 1e-300)) return std::numeric_limits<double>::infinity();
  return -(sum - total * std::log(p_window));
}

Window window_for(std::span<const std::uint32_t> counts, long first_value, long floor_value,
                  double level, double sigma) {
  const long last_value = first_value + static_cast<long>(counts.size()) - 1;
  Window w;
  w.hi = std::min(last_value, static_cast<long>(std::floor(level + kUpperSigma * sigma)));
  w.lo = std::max(first_value, static_cast<long>(std::floor(level - kLowerSigma * sigma)));
  w.lo = std::max(w.lo, floor_value);
  w.lo_is_floor = w.lo == floor_value;
  // At least four values: with the level at the floor, level + 2.5 sigma spans only two
  // or three, too few for two parameters of a truncated fit.
  w.hi = std::min(last_value, std::max(w.hi, w.lo + 3));
  return w;
}

}  // namespace

double QuantisedNormal::pixel_noise_adu() const {
  return std::sqrt(sigma_adu * sigma_adu + 1.0 / 12.0);
}

std::optional<QuantisedNormal> fit_quantised_normal(std::span<const std::uint32_t> counts,
                                                    long first_value, long floor_value,
                                                    double level_guess, double sigma_guess) {
  if (counts.empty()) return std::nullopt;
  double level = level_guess;
  double sigma = std::max(0.5, sigma_guess);
  // Two passes: the window follows the first fit's level and sigma.
  for (int pass = 0; pass < 2; ++pass) {
    const Window w = window_for(counts, first_value, floor_value, level, sigma);
    if (w.hi < w.lo) return std::nullopt;
    double in_window = 0.0;
    for (long v = w.lo; v <= w.hi; ++v) {
      in_window += static_cast<double>(counts[static_cast<std::size_t>(v - first_value)]);
    }
    if (in_window < 16.0) return std::nullopt;
    // Nelder-Mead in (level, ln sigma): three vertices, 2-D.
    auto f = [&](const std::array<double, 2>& p) {
      return nll(counts, first_value, w, p[0], std::exp(p[1]));
    };
    std::array<std::array<double, 2>, 3> x{{{level, std::log(sigma)},
                                            {level + 0.3 * sigma, std::log(sigma)},
                                            {level, std::log(sigma) + 0.3}}};
    std::array<double, 3> fx{f(x[0]), f(x[1]), f(x[2])};
    for (int iteration = 0; iteration < 100; ++iteration) {
      // Order: best x[0], worst x[2].
      for (int a = 0; a < 2; ++a) {
        for (int b = a + 1; b < 3; ++b) {
          if (fx[static_cast<std::size_t>(b)] < fx[static_cast<std::size_t>(a)]) {
            std::swap(fx[static_cast<std::size_t>(a)], fx[static_cast<std::size_t>(b)]);
            std::swap(x[static_cast<std::size_t>(a)], x[static_cast<std::size_t>(b)]);
          }
        }
      }
      const double spread = std::max(std::abs(x[2][0] - x[0][0]), std::abs(x[1][0] - x[0][0])) +
                            std::max(std::abs(x[2][1] - x[0][1]), std::abs(x[1][1] - x[0][1]));
      // 1e-4 in level (ADU) and ln sigma: 100x below the statistical error of a cell.
      if (spread < 1e-4) break;
      const std::array<double, 2> centroid{0.5 * (x[0][0] + x[1][0]), 0.5 * (x[0][1] + x[1][1])};
      auto along = [&](double t) {
        return std::array<double, 2>{centroid[0] + t * (x[2][0] - centroid[0]),
                                     centroid[1] + t * (x[2][1] - centroid[1])};
      };
      const std::array<double, 2> reflected = along(-1.0);
      const double f_reflected = f(reflected);
      if (f_reflected < fx[0]) {
        const std::array<double, 2> expanded = along(-2.0);
        const double f_expanded = f(expanded);
        if (f_expanded < f_reflected) {
          x[2] = expanded;
          fx[2] = f_expanded;
        } else {
          x[2] = reflected;
          fx[2] = f_reflected;
        }
      } else if (f_reflected < fx[1]) {
        x[2] = reflected;
        fx[2] = f_reflected;
      } else {
        const std::array<double, 2> contracted = along(f_reflected < fx[2] ? -0.5 : 0.5);
        const double f_contracted = f(contracted);
        if (f_contracted < std::min(f_reflected, fx[2])) {
          x[2] = contracted;
          fx[2] = f_contracted;
        } else {
          for (std::size_t k = 1; k < 3; ++k) {
            x[k] = {0.5 * (x[0][0] + x[k][0]), 0.5 * (x[0][1] + x[k][1])};
            fx[k] = f(x[k]);
          }
        }
      }
    }
    const std::size_t best =
        static_cast<std::size_t>(std::min_element(fx.begin(), fx.end()) - fx.begin());
    if (!std::isfinite(fx[best])) return std::nullopt;
    level = x[best][0];
    sigma = std::exp(x[best][1]);
  }
  if (!(sigma > 0.0) || !std::isfinite(level) || sigma > 1e4) return std::nullopt;
  return QuantisedNormal{level, sigma};
}

}  // namespace startrack::image
