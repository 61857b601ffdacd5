// The PSF-versus-single-pixel shape test. See sharpness.hpp.
#include "core/image/sharpness.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace startrack::image {
namespace {

constexpr double kInvSqrt2 = 0.70710678118654752440;
constexpr int kHalf = 2;  // 5x5 window

double raw_pixel(const ImageView& image, int x, int y) {
  switch (image.type) {
    case PixelType::kU8:
      return static_cast<double>(image.row<std::uint8_t>(y)[x]);
    case PixelType::kU16:
      return static_cast<double>(image.row<std::uint16_t>(y)[x]);
    case PixelType::kF32:
      return static_cast<double>(image.row<float>(y)[x]);
  }
  return 0.0;
}

// Fraction of a 1-D Gaussian (centre c, sigma s) in the pixel centred on i.
double pixel_fraction(int i, double c, double s) {
  const double k = kInvSqrt2 / s;
  return 0.5 * (std::erf((i + 0.5 - c) * k) - std::erf((i - 0.5 - c) * k));
}

}  // namespace

double psf_over_pixel_chi2(const ImageView& image, double x_px, double y_px, double level_adu,
                           double noise_adu, double psf_sigma_px, double saturation_adu) {
  const double inf = std::numeric_limits<double>::infinity();
  if (!(noise_adu > 0.0) || !std::isfinite(x_px) || !std::isfinite(y_px)) return inf;
  const double sigma = std::clamp(psf_sigma_px, kShapeMinSigmaPx, kShapeMaxSigmaPx);
  const int cx = std::clamp(static_cast<int>(std::lround(x_px)), 0, image.width_px - 1);
  const int cy = std::clamp(static_cast<int>(std::lround(y_px)), 0, image.height_px - 1);
  std::array<double, 2 * kHalf + 1> fx{}, fy{};
  for (int d = -kHalf; d <= kHalf; ++d) {
    fx[static_cast<std::size_t>(d + kHalf)] = pixel_fraction(cx + d, x_px, sigma);
    fy[static_cast<std::size_t>(d + kHalf)] = pixel_fraction(cy + d, y_px, sigma);
  }
  double vg = 0.0, gg = 0.0, peak = -inf;
  for (int dy = -kHalf; dy <= kHalf; ++dy) {
    const int y = cy + dy;
    if (y < 0 || y >= image.height_px) continue;
    for (int dx = -kHalf; dx <= kHalf; ++dx) {
      const int x = cx + dx;
      if (x < 0 || x >= image.width_px) continue;
      const double raw = raw_pixel(image, x, y);
      const bool core = std::abs(dx) <= 1 && std::abs(dy) <= 1;
      if (raw != raw) {
        if (core) return inf;
        continue;
      }
      if (saturation_adu > 0.0 && raw >= saturation_adu) return inf;
      const double v = raw - level_adu;
      const double g =
          fx[static_cast<std::size_t>(dx + kHalf)] * fy[static_cast<std::size_t>(dy + kHalf)];
      vg += v * g;
      gg += g * g;
      if (core) peak = std::max(peak, v);
    }
  }
  if (!(gg > 0.0) || !std::isfinite(peak)) return inf;
  const double a = std::max(0.0, vg);  // a negative PSF amplitude explains nothing
  return (a * a / gg - peak * peak) / (noise_adu * noise_adu);
}

}  // namespace startrack::image
