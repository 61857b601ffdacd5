// Cramer-Rao bound from the expected-electrons image. See psf_fisher.hpp.
#include "core/sim/psf_fisher.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Dense>

namespace startrack::sim {

CramerRaoBound cramer_rao_bound(const DetectorSpec& detector, const PointSource& source,
                                double sky_e_per_px, double dark_e_per_px) {
  detector.validate("cramer_rao_bound");
  const double sigma_max = std::max(
      detector.psf_sigma_px, detector.psf_halo_fraction > 0.0 ? detector.psf_halo_sigma_px : 0.0);
  const int half = static_cast<int>(std::ceil(6.0 * sigma_max)) + 2;
  // A window-sized detector without hot pixels, the star at the same sub-pixel phase.
  DetectorSpec window = detector;
  window.width_px = window.height_px = 2 * half + 1;
  window.hot_pixel_fraction = 0.0;
  const double cx = half + (source.x_px - std::round(source.x_px));
  const double cy = half + (source.y_px - std::round(source.y_px));
  ExposureSpec exposure;
  exposure.exposure_s = 0.0;
  exposure.sky_e_per_px = sky_e_per_px + dark_e_per_px;
  constexpr double kStepPx = 1e-3;
  auto render = [&](double x, double y) {
    const PointSource s{x, y, source.flux_e};
    return render_expected_electrons(window, std::span<const PointSource>(&s, 1), exposure);
  };
  const image::Raster<double> mu = render(cx, cy);
  const image::Raster<double> x_plus = render(cx + kStepPx, cy), x_minus = render(cx - kStepPx, cy);
  const image::Raster<double> y_plus = render(cx, cy + kStepPx), y_minus = render(cx, cy - kStepPx);
  const double floor_e = exposure.sky_e_per_px;
  const double extra_var = detector.read_noise_e * detector.read_noise_e +
                           detector.gain_e_per_adu * detector.gain_e_per_adu / 12.0;
  Eigen::Matrix4d fisher = Eigen::Matrix4d::Zero();
  for (int j = 0; j < mu.height_px(); ++j) {
    for (int i = 0; i < mu.width_px(); ++i) {
      const double m = mu.at(j, i);
      Eigen::Vector4d d;
      d << (x_plus.at(j, i) - x_minus.at(j, i)) / (2.0 * kStepPx),
          (y_plus.at(j, i) - y_minus.at(j, i)) / (2.0 * kStepPx),
          source.flux_e > 0.0 ? (m - floor_e) / source.flux_e : 0.0, 1.0;
      fisher += d * d.transpose() / (m + extra_var);
    }
  }
  const Eigen::Matrix4d covariance = fisher.inverse();
  CramerRaoBound bound;
  bound.sigma_x_px = std::sqrt(covariance(0, 0));
  bound.sigma_y_px = std::sqrt(covariance(1, 1));
  bound.sigma_flux_e = std::sqrt(covariance(2, 2));
  bound.snr = source.flux_e / bound.sigma_flux_e;
  return bound;
}

}  // namespace startrack::sim
