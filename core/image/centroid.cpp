// Centroids on a patch. See centroid.hpp.
#include "core/image/centroid.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Dense>

namespace startrack::image {
namespace {

constexpr double kInvSqrt2 = 0.70710678118654752440;
constexpr double kInvSqrt2Pi = 0.39894228040143267794;

// Pixel-integrated 1-D Gaussian and its derivatives along one patch axis.
struct AxisProfile {
  std::vector<double> value, d_centre, d_sigma;

  void compute(int first_px, int count, double centre_px, double sigma_px) {
    value.resize(static_cast<std::size_t>(count));
    d_centre.resize(value.size());
    d_sigma.resize(value.size());
    const double scale = kInvSqrt2 / sigma_px;
    const double inv_two_var = 0.5 / (sigma_px * sigma_px);
    // Edges at first - 0.5 + k, k = 0..count: erf and exp evaluated once per edge.
    double u_lo = first_px - 0.5 - centre_px;
    double erf_lo = std::erf(u_lo * scale);
    double g_lo = std::exp(-u_lo * u_lo * inv_two_var);
    for (int k = 0; k < count; ++k) {
      const double u_hi = u_lo + 1.0;
      const double erf_hi = std::erf(u_hi * scale);
      const double g_hi = std::exp(-u_hi * u_hi * inv_two_var);
      const auto i = static_cast<std::size_t>(k);
      value[i] = 0.5 * (erf_hi - erf_lo);
      d_centre[i] = -kInvSqrt2Pi / sigma_px * (g_hi - g_lo);
      d_sigma[i] = -kInvSqrt2Pi / (sigma_px * sigma_px) * (u_hi * g_hi - u_lo * g_lo);
      u_lo = u_hi;
      erf_lo = erf_hi;
      g_lo = g_hi;
    }
  }
};

using Vector5 = Eigen::Matrix<double, 5, 1>;
using Matrix5 = Eigen::Matrix<double, 5, 5>;

struct Normal {
  Matrix5 a = Matrix5::Zero();
  Vector5 b = Vector5::Zero();
  double chi2 = 0.0;
  int used = 0;
};

// Normal equations at parameters p = (x, y, flux, sigma, background); weights from the model.
// The 15 distinct entries of the symmetric 5x5 matrix are summed as scalars (this loop is the
// extractor's hot spot).
Normal accumulate(const Patch& patch, const Vector5& p, double noise2, double inv_gain,
                  AxisProfile& px, AxisProfile& py) {
  px.compute(patch.x0_px, patch.width_px, p[0], p[3]);
  py.compute(patch.y0_px, patch.height_px, p[1], p[3]);
  const double flux = p[2], background = p[4];
  double a00 = 0, a01 = 0, a02 = 0, a03 = 0, a04 = 0, a11 = 0, a12 = 0, a13 = 0, a14 = 0;
  double a22 = 0, a23 = 0, a24 = 0, a33 = 0, a34 = 0, a44 = 0;
  double b0 = 0, b1 = 0, b2 = 0, b3 = 0, b4 = 0, chi2 = 0;
  int used = 0;
  for (int j = 0; j < patch.height_px; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    const double ey = py.value[jj], dey = py.d_centre[jj], sey = py.d_sigma[jj];
    const double* row = patch.value.data() + static_cast<std::size_t>(j * patch.width_px);
    for (int i = 0; i < patch.width_px; ++i) {
      const double d = row[i];
      if (d != d) continue;
      const auto ii = static_cast<std::size_t>(i);
      const double ex = px.value[ii];
      const double shape = ex * ey;
      const double star = flux * shape;
      const double r = d - (background + star);
      const double w = 1.0 / (noise2 + std::max(0.0, star) * inv_gain);
      const double j0 = flux * px.d_centre[ii] * ey;
      const double j1 = flux * ex * dey;
      const double j2 = shape;
      const double j3 = flux * (px.d_sigma[ii] * ey + ex * sey);
      const double wj0 = w * j0, wj1 = w * j1, wj2 = w * j2, wj3 = w * j3;
      a00 += wj0 * j0;
      a01 += wj0 * j1;
      a02 += wj0 * j2;
      a03 += wj0 * j3;
      a04 += wj0;
      a11 += wj1 * j1;
      a12 += wj1 * j2;
      a13 += wj1 * j3;
      a14 += wj1;
      a22 += wj2 * j2;
      a23 += wj2 * j3;
      a24 += wj2;
      a33 += wj3 * j3;
      a34 += wj3;
      a44 += w;
      b0 += wj0 * r;
      b1 += wj1 * r;
      b2 += wj2 * r;
      b3 += wj3 * r;
      b4 += w * r;
      chi2 += w * r * r;
      ++used;
    }
  }
  Normal n;
  n.a << a00, a01, a02, a03, a04, a01, a11, a12, a13, a14, a02, a12, a22, a23, a24, a03, a13, a23,
      a33, a34, a04, a14, a24, a34, a44;
  n.b << b0, b1, b2, b3, b4;
  n.chi2 = chi2;
  n.used = used;
  return n;
}

// The photon-noise terms of a fit whose weights are background-only (1 / noise^2) at
// parameters p, whose normal matrix is `a`: per unit 1 / gain, the covariance the photon noise
// adds, A^-1 P A^-1 with P = sum_i w_i^2 model_i J_i J_i^T, and the chi-square it adds on
// average, sum_i w_i model_i - tr(A^-1 P) (what the fit's own 5 parameters absorb removed).
struct PhotonTerms {
  Matrix5 covariance = Matrix5::Zero();
  double chi2 = 0.0;
  double chi2_raw = 0.0;  // sum w_i model_i
  double chi2_var = 0.0;  // sum (w_i model_i)^2
};

PhotonTerms photon_terms(const Patch& patch, const Vector5& p, double noise2, const Matrix5& a_inv,
                         AxisProfile& px, AxisProfile& py) {
  px.compute(patch.x0_px, patch.width_px, p[0], p[3]);
  py.compute(patch.y0_px, patch.height_px, p[1], p[3]);
  const double flux = p[2];
  const double w = 1.0 / noise2;
  Matrix5 pm = Matrix5::Zero();
  double q = 0.0, q2 = 0.0;
  Vector5 j;
  for (int row = 0; row < patch.height_px; ++row) {
    const auto jj = static_cast<std::size_t>(row);
    const double ey = py.value[jj], dey = py.d_centre[jj], sey = py.d_sigma[jj];
    const double* values = patch.value.data() + static_cast<std::size_t>(row * patch.width_px);
    for (int i = 0; i < patch.width_px; ++i) {
      if (values[i] != values[i]) continue;
      const auto ii = static_cast<std::size_t>(i);
      const double ex = px.value[ii];
      const double star = std::max(0.0, flux * ex * ey);
      if (star == 0.0) continue;
      j << flux * px.d_centre[ii] * ey, flux * ex * dey, ex * ey,
          flux * (px.d_sigma[ii] * ey + ex * sey), 1.0;
      pm.noalias() += (w * w * star) * (j * j.transpose());
      q += w * star;
      q2 += (w * star) * (w * star);
    }
  }
  PhotonTerms t;
  t.covariance = a_inv * pm * a_inv;
  t.chi2 = q - (a_inv * pm).trace();
  t.chi2_raw = q;
  t.chi2_var = q2;
  return t;
}

bool inside(const Patch& patch, double x_px, double y_px) {
  return x_px >= patch.x0_px - 0.5 && y_px >= patch.y0_px - 0.5 &&
         x_px <= patch.x0_px + patch.width_px - 0.5 && y_px <= patch.y0_px + patch.height_px - 0.5;
}

}  // namespace

std::optional<Centroid> centre_of_gravity(const Patch& patch) {
  double sum = 0.0, sx = 0.0, sy = 0.0;
  for (int j = 0; j < patch.height_px; ++j) {
    for (int i = 0; i < patch.width_px; ++i) {
      const double v = patch.at(i, j);
      if (v != v) continue;
      sum += v;
      sx += v * (patch.x0_px + i);
      sy += v * (patch.y0_px + j);
    }
  }
  if (!(sum > 0.0)) return std::nullopt;
  Centroid c{sx / sum, sy / sum, sum, 1};
  if (!inside(patch, c.x_px, c.y_px)) return std::nullopt;
  return c;
}

std::optional<Centroid> windowed_centroid(const Patch& patch, double x0_px, double y0_px,
                                          double sigma_window_px, int max_iterations) {
  if (!(sigma_window_px > 0.0)) return std::nullopt;
  Centroid c{x0_px, y0_px, 0.0, 0};
  const double inv_two_var = 0.5 / (sigma_window_px * sigma_window_px);
  std::vector<double> wx(static_cast<std::size_t>(patch.width_px));
  std::vector<double> wy(static_cast<std::size_t>(patch.height_px));
  for (int iteration = 1; iteration <= max_iterations; ++iteration) {
    for (int i = 0; i < patch.width_px; ++i) {
      const double dx = patch.x0_px + i - c.x_px;
      wx[static_cast<std::size_t>(i)] = std::exp(-dx * dx * inv_two_var);
    }
    for (int j = 0; j < patch.height_px; ++j) {
      const double dy = patch.y0_px + j - c.y_px;
      wy[static_cast<std::size_t>(j)] = std::exp(-dy * dy * inv_two_var);
    }
    double sum = 0.0, sx = 0.0, sy = 0.0;
    for (int j = 0; j < patch.height_px; ++j) {
      const double dy = patch.y0_px + j - c.y_px;
      for (int i = 0; i < patch.width_px; ++i) {
        const double v = patch.at(i, j);
        if (v != v) continue;
        const double wv = wx[static_cast<std::size_t>(i)] * wy[static_cast<std::size_t>(j)] * v;
        sum += wv;
        sx += wv * (patch.x0_px + i - c.x_px);
        sy += wv * dy;
      }
    }
    if (!(sum > 0.0)) return std::nullopt;
    const double step_x = 2.0 * sx / sum, step_y = 2.0 * sy / sum;
    c.x_px += step_x;
    c.y_px += step_y;
    c.flux_adu = sum;
    c.iterations = iteration;
    if (!inside(patch, c.x_px, c.y_px)) return std::nullopt;
    if (std::abs(step_x) < 1e-5 && std::abs(step_y) < 1e-5) break;
  }
  return c;
}

std::optional<PsfFit> fit_gaussian_psf(const Patch& patch, const PsfFitStart& start,
                                       double noise_adu, double gain_e_per_adu,
                                       int max_iterations) {
  if (!(noise_adu > 0.0) || !(start.sigma_px > 0.0) || !(start.flux_adu > 0.0)) {
    return std::nullopt;
  }
  const double noise2 = noise_adu * noise_adu;
  const double inv_gain = gain_e_per_adu > 0.0 ? 1.0 / gain_e_per_adu : 0.0;
  const double sigma_max = 0.5 * std::min(patch.width_px, patch.height_px);
  Vector5 p;
  p << start.x_px, start.y_px, start.flux_adu, start.sigma_px, 0.0;
  AxisProfile px, py;
  Normal n = accumulate(patch, p, noise2, inv_gain, px, py);
  if (n.used < 8) return std::nullopt;
  double lambda = 1e-3;
  int iteration = 0;
  // Converged when the step is below 2 % of each parameter's own statistical precision
  // (1 / sqrt of the normal-matrix diagonal, a lower bound of its standard error): the
  // remaining iteration error then adds < 0.05 % to the centroid variance. The test comes
  // before the trial evaluation: near the optimum the model-dependent weights make chi2
  // jitter, and a step that small is taken without asking chi2.
  auto negligible = [&](const Vector5& step) {
    return std::abs(step[0]) * std::sqrt(n.a(0, 0)) < 0.02 &&
           std::abs(step[1]) * std::sqrt(n.a(1, 1)) < 0.02 &&
           std::abs(step[3]) * std::sqrt(n.a(3, 3)) < 0.02;
  };
  for (iteration = 1; iteration <= max_iterations; ++iteration) {
    Matrix5 damped = n.a;
    damped.diagonal() *= 1.0 + lambda;
    const Vector5 step = damped.ldlt().solve(n.b);
    if (!step.allFinite()) return std::nullopt;
    const Vector5 trial = p + step;
    const bool valid = trial[2] > 0.0 && trial[3] >= 0.25 && trial[3] <= sigma_max &&
                       inside(patch, trial[0], trial[1]);
    if (valid && negligible(step)) {
      p = trial;  // the normal matrix of the previous point serves for the covariance
      break;
    }
    if (valid) {
      Normal t = accumulate(patch, trial, noise2, inv_gain, px, py);
      if (t.chi2 <= n.chi2 * (1.0 + 1e-9)) {
        p = trial;
        n = t;
        lambda = std::max(1e-7, lambda * 0.1);
        continue;
      }
    }
    lambda *= 10.0;
    if (lambda > 1e6) break;
  }
  if (!(p[2] > 0.0) || !(p[3] >= 0.25) || !(p[3] <= sigma_max) || !inside(patch, p[0], p[1])) {
    return std::nullopt;
  }
  const Matrix5 covariance = n.a.inverse();
  if (!covariance.allFinite() || covariance(0, 0) <= 0.0 || covariance(1, 1) <= 0.0 ||
      covariance(2, 2) <= 0.0) {
    return std::nullopt;
  }
  PsfFit fit;
  fit.x_px = p[0];
  fit.y_px = p[1];
  fit.flux_adu = p[2];
  fit.sigma_px = p[3];
  fit.background_adu = p[4];
  fit.x_err_px = std::sqrt(covariance(0, 0));
  fit.y_err_px = std::sqrt(covariance(1, 1));
  fit.flux_err_adu = std::sqrt(covariance(2, 2));
  fit.chi2_per_dof = n.used > 5 ? n.chi2 / (n.used - 5) : 0.0;
  fit.iterations = iteration;
  fit.chi2 = n.chi2;
  fit.dof = n.used - 5;
  fit.flux_err_background_adu = fit.flux_err_adu;
  if (inv_gain > 0.0) {
    const Matrix5 background_only = accumulate(patch, p, noise2, 0.0, px, py).a.inverse();
    if (background_only.allFinite() && background_only(2, 2) > 0.0) {
      fit.flux_err_background_adu = std::sqrt(background_only(2, 2));
    }
  } else {
    const PhotonTerms photon = photon_terms(patch, p, noise2, covariance, px, py);
    fit.x_photon_var_px2_e_per_adu = std::max(0.0, photon.covariance(0, 0));
    fit.y_photon_var_px2_e_per_adu = std::max(0.0, photon.covariance(1, 1));
    fit.photon_chi2_e_per_adu = std::max(0.0, photon.chi2);
    fit.photon_chi2_raw_e_per_adu = photon.chi2_raw;
    fit.photon_chi2_var_e2_per_adu2 = photon.chi2_var;
  }
  return fit;
}

}  // namespace startrack::image
