#include "core/solve/sip_wcs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/QR>

#include "core/common/input_error.hpp"

namespace startrack::solve {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegPerRad = 180.0 / kPi;

// The tangent point and its east and north unit vectors (LONPOLE 180: the standard
// coordinates xi, eta), from CRVAL so that writer and evaluator agree even at a pole.
struct TangentFrame {
  Eigen::Vector3d centre, east, north;
};

TangentFrame tangent_frame(double ra_deg, double dec_deg) {
  const double a = ra_deg / kDegPerRad, d = dec_deg / kDegPerRad;
  TangentFrame f;
  f.centre = {std::cos(d) * std::cos(a), std::cos(d) * std::sin(a), std::sin(d)};
  f.east = {-std::sin(a), std::cos(a), 0.0};
  f.north = {-std::sin(d) * std::cos(a), -std::sin(d) * std::sin(a), std::cos(d)};
  return f;
}

// Standard coordinates (xi, eta) in deg of a unit direction; nullopt behind the plane.
std::optional<Eigen::Vector2d> standard_deg(const TangentFrame& f, const Eigen::Vector3d& d) {
  const double depth = d.dot(f.centre);
  if (!(depth > 1e-9)) return std::nullopt;
  return Eigen::Vector2d(d.dot(f.east), d.dot(f.north)) * (kDegPerRad / depth);
}

// sum coef(p, q) u^p v^q over lo <= p + q <= order.
double polynomial(const Eigen::MatrixXd& coef, int lo, int order, double u, double v) {
  double sum = 0.0;
  double up = 1.0;
  for (int p = 0; p <= order; ++p) {
    double vq = 1.0;
    for (int q = 0; p + q <= order; ++q) {
      if (p + q >= lo && p < coef.rows() && q < coef.cols()) sum += coef(p, q) * up * vq;
      vq *= v;
    }
    up *= u;
  }
  return sum;
}

struct Term {
  int p, q;
};

std::vector<Term> terms(int lo, int order) {
  std::vector<Term> t;
  for (int n = lo; n <= order; ++n) {
    for (int p = n; p >= 0; --p) t.push_back({p, n - p});
  }
  return t;
}

// Least squares of `targets` (columns) on the monomials `t` of (u, v) / scale; returns the
// coefficient of each term in unscaled units, one column per target.
Eigen::MatrixXd fit_monomials(const std::vector<Term>& t, const std::vector<Eigen::Vector2d>& uv,
                              const Eigen::MatrixXd& targets, double scale,
                              bool* full_rank = nullptr) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(uv.size()), static_cast<Eigen::Index>(t.size()));
  for (std::size_t i = 0; i < uv.size(); ++i) {
    for (std::size_t k = 0; k < t.size(); ++k) {
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) =
          std::pow(uv[i].x() / scale, t[k].p) * std::pow(uv[i].y() / scale, t[k].q);
    }
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(m);
  if (full_rank != nullptr) *full_rank = qr.rank() == static_cast<Eigen::Index>(t.size());
  Eigen::MatrixXd c = qr.solve(targets);
  for (std::size_t k = 0; k < t.size(); ++k) {
    c.row(static_cast<Eigen::Index>(k)) /= std::pow(scale, t[k].p + t[k].q);
  }
  return c;
}

struct Sample {
  Eigen::Vector2d uv;   // pixel offset from CRPIX, px
  Eigen::Vector2d std;  // standard coordinates of the model's direction, deg
};

std::vector<Sample> sample_grid(const PixelToSky& sky, const TangentFrame& f, int width, int height,
                                int per_axis, double cx, double cy, const std::string& what) {
  std::vector<Sample> s;
  s.reserve(static_cast<std::size_t>(per_axis * per_axis));
  for (int j = 0; j < per_axis; ++j) {
    const double y = -0.5 + height * static_cast<double>(j) / (per_axis - 1);
    for (int i = 0; i < per_axis; ++i) {
      const double x = -0.5 + width * static_cast<double>(i) / (per_axis - 1);
      const auto d = sky(x, y);
      const auto xi_eta = d ? standard_deg(f, *d) : std::nullopt;
      if (!xi_eta) {
        char msg[160];
        std::snprintf(msg, sizeof msg, ": pixel (%.1f, %.1f) has no sky direction", x, y);
        throw InputError(what + std::string(msg));
      }
      s.push_back({{x - cx, y - cy}, *xi_eta});
    }
  }
  return s;
}

struct ForwardFit {
  Eigen::Matrix2d cd;
  Eigen::MatrixXd a, b;
  double max_px = 0.0, rms_px = 0.0;
};

ForwardFit fit_forward(const std::vector<Sample>& fit, const std::vector<Sample>& check, int order,
                       double scale) {
  const std::vector<Term> t = terms(1, std::max(order, 1));
  std::vector<Eigen::Vector2d> uv;
  Eigen::MatrixXd targets(static_cast<Eigen::Index>(fit.size()), 2);
  for (std::size_t i = 0; i < fit.size(); ++i) {
    uv.push_back(fit[i].uv);
    targets.row(static_cast<Eigen::Index>(i)) = fit[i].std.transpose();
  }
  const Eigen::MatrixXd c = fit_monomials(t, uv, targets, scale);
  ForwardFit r;
  r.cd << c(0, 0), c(1, 0), c(0, 1), c(1, 1);  // terms (1,0), (0,1)
  const Eigen::Matrix2d cd_inv = r.cd.inverse();
  const int n = std::max(order, 1) + 1;
  r.a = Eigen::MatrixXd::Zero(n, n);
  r.b = Eigen::MatrixXd::Zero(n, n);
  for (std::size_t k = 2; k < t.size(); ++k) {
    const Eigen::Vector2d ab = cd_inv * c.row(static_cast<Eigen::Index>(k)).transpose();
    r.a(t[k].p, t[k].q) = ab.x();
    r.b(t[k].p, t[k].q) = ab.y();
  }
  double sum2 = 0.0;
  for (const Sample& s : check) {
    const double u = s.uv.x(), v = s.uv.y();
    const Eigen::Vector2d distorted(u + polynomial(r.a, 2, order, u, v),
                                    v + polynomial(r.b, 2, order, u, v));
    const double e = (cd_inv * (r.cd * distorted - s.std)).norm();
    r.max_px = std::max(r.max_px, e);
    sum2 += e * e;
  }
  r.rms_px = std::sqrt(sum2 / static_cast<double>(check.size()));
  return r;
}

struct InverseFit {
  Eigen::MatrixXd ap, bp;
  double max_px = 0.0;
};

InverseFit fit_inverse(const std::vector<Sample>& fit, const std::vector<Sample>& check,
                       const Eigen::Matrix2d& cd, int order, double scale) {
  const Eigen::Matrix2d cd_inv = cd.inverse();
  const std::vector<Term> t = terms(1, order);
  std::vector<Eigen::Vector2d> uv;
  Eigen::MatrixXd targets(static_cast<Eigen::Index>(fit.size()), 2);
  for (std::size_t i = 0; i < fit.size(); ++i) {
    const Eigen::Vector2d focal = cd_inv * fit[i].std;
    uv.push_back(focal);
    targets.row(static_cast<Eigen::Index>(i)) = (fit[i].uv - focal).transpose();
  }
  const Eigen::MatrixXd c = fit_monomials(t, uv, targets, scale);
  InverseFit r;
  r.ap = Eigen::MatrixXd::Zero(order + 1, order + 1);
  r.bp = Eigen::MatrixXd::Zero(order + 1, order + 1);
  for (std::size_t k = 0; k < t.size(); ++k) {
    r.ap(t[k].p, t[k].q) = c(static_cast<Eigen::Index>(k), 0);
    r.bp(t[k].p, t[k].q) = c(static_cast<Eigen::Index>(k), 1);
  }
  for (const Sample& s : check) {
    const Eigen::Vector2d focal = cd_inv * s.std;
    const Eigen::Vector2d back(focal.x() + polynomial(r.ap, 1, order, focal.x(), focal.y()),
                               focal.y() + polynomial(r.bp, 1, order, focal.x(), focal.y()));
    r.max_px = std::max(r.max_px, (back - s.uv).norm());
  }
  return r;
}

std::string refusal(const std::string& what, const char* direction, double error_px, int order,
                    const SipFitOptions& o) {
  char msg[240];
  std::snprintf(msg, sizeof msg,
                ": the %s SIP polynomial reaches %.3g px at best (order %d), above the %.3g px "
                "bound; no WCS written",
                direction, error_px, order, o.refuse_error_px);
  return what + msg;
}

// AP/BP of the forward polynomial `w` (its CD, A, B already set): the lowest order reaching
// the target, else the best; throws InputError naming `what` above refuse_error_px.
void fit_inverse_into(TanSipWcs& w, const std::vector<Sample>& fit,
                      const std::vector<Sample>& check, double scale, const SipFitOptions& options,
                      const std::string& what) {
  InverseFit inv;
  int inv_order = 0;
  for (int order = 1; order <= options.max_order; ++order) {
    InverseFit trial = fit_inverse(fit, check, w.cd_deg_per_px, order, scale);
    if (inv_order == 0 || trial.max_px < inv.max_px) {
      inv = std::move(trial);
      inv_order = order;
    }
    if (inv.max_px <= options.target_error_px) break;
  }
  if (inv.max_px > options.refuse_error_px) {
    throw InputError(refusal(what, "inverse (AP/BP)", inv.max_px, inv_order, options));
  }
  w.inverse_order = inv_order;
  w.ap = inv.ap;
  w.bp = inv.bp;
  w.inverse_max_error_px = inv.max_px;
}

Eigen::Vector3d direction_of(const TangentFrame& f, const Eigen::Vector2d& std_deg) {
  const Eigen::Vector2d r = std_deg / kDegPerRad;
  return (f.centre + r.x() * f.east + r.y() * f.north).normalized();
}

void set_crval(TanSipWcs& w, const Eigen::Vector3d& d) {
  w.crval1_deg = std::atan2(d.y(), d.x()) * kDegPerRad;
  if (w.crval1_deg < 0.0) w.crval1_deg += 360.0;
  w.crval2_deg = std::asin(std::clamp(d.z(), -1.0, 1.0)) * kDegPerRad;
}

}  // namespace

Eigen::Vector3d TanSipWcs::pixel_to_direction(double x_px, double y_px) const {
  const TangentFrame f = tangent_frame(crval1_deg, crval2_deg);
  const double u = x_px + 1.0 - crpix1, v = y_px + 1.0 - crpix2;
  Eigen::Vector2d distorted(u, v);
  if (sip_order > 0) {
    distorted.x() += polynomial(a, 2, sip_order, u, v);
    distorted.y() += polynomial(b, 2, sip_order, u, v);
  }
  const Eigen::Vector2d std_rad = cd_deg_per_px * distorted / kDegPerRad;
  return (f.centre + std_rad.x() * f.east + std_rad.y() * f.north).normalized();
}

std::optional<Eigen::Vector2d> TanSipWcs::direction_to_pixel(
    const Eigen::Vector3d& direction) const {
  const TangentFrame f = tangent_frame(crval1_deg, crval2_deg);
  const auto xi_eta = standard_deg(f, direction.normalized());
  if (!xi_eta) return std::nullopt;
  Eigen::Vector2d uv = cd_deg_per_px.inverse() * *xi_eta;
  if (inverse_order > 0) {
    uv = Eigen::Vector2d(uv.x() + polynomial(ap, 1, inverse_order, uv.x(), uv.y()),
                         uv.y() + polynomial(bp, 1, inverse_order, uv.x(), uv.y()));
  }
  return Eigen::Vector2d(uv.x() + crpix1 - 1.0, uv.y() + crpix2 - 1.0);
}

TanSipWcs fit_tan_sip(const PixelToSky& pixel_to_sky, int width_px, int height_px,
                      const SipFitOptions& options, const char* what) {
  const std::string name = what;
  if (width_px < 2 || height_px < 2) {
    throw InputError(name + ": detector " + std::to_string(width_px) + " x " +
                     std::to_string(height_px) + " px is too small for a WCS");
  }
  if (options.max_order < 2 || options.max_order > 12 || options.fit_grid_per_axis < 4 ||
      options.check_grid_per_axis < 4 || !(options.target_error_px > 0.0) ||
      !(options.refuse_error_px >= options.target_error_px)) {
    throw InputError(name +
                     ": SIP fit options out of range (max_order 2..12, grids >= 4, "
                     "0 < target_error_px <= refuse_error_px)");
  }
  TanSipWcs w;
  w.width_px = width_px;
  w.height_px = height_px;
  const double cx = 0.5 * (width_px - 1), cy = 0.5 * (height_px - 1);
  w.crpix1 = cx + 1.0;
  w.crpix2 = cy + 1.0;
  const auto centre = pixel_to_sky(cx, cy);
  if (!centre) throw InputError(name + ": the detector centre has no sky direction");
  const Eigen::Vector3d c = centre->normalized();
  set_crval(w, c);
  const TangentFrame f = tangent_frame(w.crval1_deg, w.crval2_deg);

  const std::vector<Sample> fit =
      sample_grid(pixel_to_sky, f, width_px, height_px, options.fit_grid_per_axis, cx, cy, name);
  const std::vector<Sample> check =
      sample_grid(pixel_to_sky, f, width_px, height_px, options.check_grid_per_axis, cx, cy, name);
  const double scale = 0.5 * std::max(width_px, height_px);

  // Forward: pure TAN (order 0), then SIP orders 2.. until the target is reached.
  ForwardFit best = fit_forward(fit, check, 0, scale);
  int best_order = 0;
  for (int order = 2; best.max_px > options.target_error_px && order <= options.max_order;
       ++order) {
    ForwardFit trial = fit_forward(fit, check, order, scale);
    if (trial.max_px < best.max_px) {
      best = std::move(trial);
      best_order = order;
    }
  }
  if (best.max_px > options.refuse_error_px) {
    throw InputError(refusal(name, "forward", best.max_px, best_order, options));
  }
  w.cd_deg_per_px = best.cd;
  w.sip_order = best_order;
  w.max_error_px = best.max_px;
  w.rms_error_px = best.rms_px;
  if (best_order > 0) {
    w.a = best.a;
    w.b = best.b;
    fit_inverse_into(w, fit, check, scale, options, name);
  }
  return w;
}

TanSipWcs fit_tan_sip(const calib::SensorModel& model, const Eigen::Matrix3d& base_from_icrs,
                      const SipFitOptions& options) {
  const std::string what = std::string("TAN-SIP WCS of the ") + model.name() + " sensor model";
  const Eigen::Matrix3d icrs_from_base = base_from_icrs.transpose();
  const PixelToSky sky = [&](double x, double y) -> std::optional<Eigen::Vector3d> {
    const auto d = model.pixel_to_base_direction({x, y});
    if (!d) return std::nullopt;
    return Eigen::Vector3d(icrs_from_base * *d);
  };
  return fit_tan_sip(sky, model.geometry().width_px, model.geometry().height_px, options,
                     what.c_str());
}

TanSipWcs fit_tan_sip(const ident::PinholeCamera& camera, const Eigen::Matrix3d& sensor_from_icrs,
                      const SipFitOptions& options) {
  const Eigen::Matrix3d icrs_from_sensor = sensor_from_icrs.transpose();
  const PixelToSky sky = [&](double x, double y) -> std::optional<Eigen::Vector3d> {
    return Eigen::Vector3d(icrs_from_sensor * camera.direction(x, y));
  };
  return fit_tan_sip(sky, camera.width_px, camera.height_px, options,
                     "TAN WCS of the pinhole camera");
}

namespace {

double angle_arcsec(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kDegPerRad * 3600.0;
}

// Per axis, the coefficients of the radial-only form: the CRVAL term, CD's row, and k (shared
// by the axes; counted in full for each).
constexpr int kRadialCoefficients = 4;

// Per axis, the coefficients of a star fit of `order`: the CRVAL term, CD's row and the SIP
// terms 2..order.
int coefficients_per_axis(int order) {
  return (order + 1) * (order + 2) / 2;
}

// The forward TAN-SIP of `order` fitted to the stars `use` (CRPIX and size from `tan`, CRVAL
// moved to the fitted sky of CRPIX); nullopt when the stars do not determine it (rank).
// radial_k: the radial-only form instead (order must be 1): pixels distorted by
// (1 + k r^2) before the linear fit, written as SIP order 3 with A_3_0 = A_1_2 = B_2_1 =
// B_0_3 = k.
std::optional<TanSipWcs> fit_forward_to_stars(const TanSipWcs& tan, std::span<const SkyStar> stars,
                                              const std::vector<std::size_t>& use, int order,
                                              std::optional<double> radial_k = std::nullopt) {
  TanSipWcs w;
  w.width_px = tan.width_px;
  w.height_px = tan.height_px;
  w.crpix1 = tan.crpix1;
  w.crpix2 = tan.crpix2;
  w.crval1_deg = tan.crval1_deg;
  w.crval2_deg = tan.crval2_deg;
  const double scale = 0.5 * std::max(w.width_px, w.height_px);
  // Two passes with a constant term move CRVAL to the fitted direction of CRPIX; the last
  // fit, without it, is the SIP form (no constant term exists in SIP).
  for (int pass = 0; pass < 3; ++pass) {
    const bool with_constant = pass < 2;
    const TangentFrame f = tangent_frame(w.crval1_deg, w.crval2_deg);
    std::vector<Eigen::Vector2d> uv;
    std::vector<Eigen::Vector2d> xi_eta;
    for (std::size_t i : use) {
      const auto p = standard_deg(f, stars[i].icrs_unit.normalized());
      if (!p) continue;
      const double u = stars[i].x_px + 1.0 - w.crpix1, v = stars[i].y_px + 1.0 - w.crpix2;
      const double stretch = radial_k ? 1.0 + *radial_k * (u * u + v * v) : 1.0;
      uv.emplace_back(u * stretch, v * stretch);
      xi_eta.push_back(*p);
    }
    const std::vector<Term> t = terms(with_constant ? 0 : 1, order);
    if (uv.size() < t.size()) return std::nullopt;
    Eigen::MatrixXd targets(static_cast<Eigen::Index>(uv.size()), 2);
    for (std::size_t i = 0; i < uv.size(); ++i) {
      targets.row(static_cast<Eigen::Index>(i)) = xi_eta[i].transpose();
    }
    bool full_rank = false;
    const Eigen::MatrixXd c = fit_monomials(t, uv, targets, scale, &full_rank);
    if (!full_rank) return std::nullopt;
    if (with_constant) {
      set_crval(w, direction_of(f, c.row(0).transpose()));
      continue;
    }
    w.cd_deg_per_px << c(0, 0), c(1, 0), c(0, 1), c(1, 1);  // terms (1,0), (0,1)
    if (!(std::abs(w.cd_deg_per_px.determinant()) > 0.0)) return std::nullopt;
    const Eigen::Matrix2d cd_inv = w.cd_deg_per_px.inverse();
    w.sip_order = order;
    w.a = Eigen::MatrixXd::Zero(order + 1, order + 1);
    w.b = Eigen::MatrixXd::Zero(order + 1, order + 1);
    for (std::size_t k = 2; k < t.size(); ++k) {
      const Eigen::Vector2d ab = cd_inv * c.row(static_cast<Eigen::Index>(k)).transpose();
      w.a(t[k].p, t[k].q) = ab.x();
      w.b(t[k].p, t[k].q) = ab.y();
    }
    if (radial_k) {
      w.sip_order = 3;
      w.a = Eigen::MatrixXd::Zero(4, 4);
      w.b = Eigen::MatrixXd::Zero(4, 4);
      w.a(3, 0) = w.a(1, 2) = w.b(2, 1) = w.b(0, 3) = *radial_k;
    }
  }
  return w;
}

// The radial-only SIP (one k shared by both axes, CD and CRVAL free): k by golden-section
// search of the stars' RMS over |k| r_max^2 <= 0.1 (10 % at the corners), each k's CD and
// CRVAL the linear fit above.
std::optional<TanSipWcs> fit_radial_to_stars(const TanSipWcs& tan, std::span<const SkyStar> stars,
                                             const std::vector<std::size_t>& use) {
  const double r2_max = 0.25 * (static_cast<double>(tan.width_px) * tan.width_px +
                                static_cast<double>(tan.height_px) * tan.height_px);
  std::vector<SkyStar> subset;
  for (std::size_t i : use) subset.push_back(stars[i]);
  std::vector<std::size_t> all(subset.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  const auto rms = [&](double k) {
    const auto w = fit_forward_to_stars(tan, subset, all, 1, k);
    return w ? wcs_rms_arcsec(*w, subset) : std::numeric_limits<double>::infinity();
  };
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double lo = -0.1 / r2_max, hi = 0.1 / r2_max;
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
  double f1 = rms(x1), f2 = rms(x2);
  for (int it = 0; it < 60; ++it) {
    if (f1 < f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - g * (hi - lo);
      f1 = rms(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + g * (hi - lo);
      f2 = rms(x2);
    }
  }
  return fit_forward_to_stars(tan, subset, all, 1, 0.5 * (lo + hi));
}

// One candidate form: SIP of `order` with all terms, or the radial-only form (order 3).
std::optional<TanSipWcs> fit_candidate(const TanSipWcs& tan, std::span<const SkyStar> stars,
                                       const std::vector<std::size_t>& use, int order,
                                       bool radial) {
  return radial ? fit_radial_to_stars(tan, stars, use)
                : fit_forward_to_stars(tan, stars, use, order);
}

// K-fold held-out RMS of `order` (star i in fold i mod K); nullopt when a fold's training
// stars do not determine the fit.
std::optional<double> held_out_rms_arcsec(const TanSipWcs& tan, std::span<const SkyStar> stars,
                                          int order, bool radial, int folds) {
  double sum2 = 0.0;
  for (int fold = 0; fold < folds; ++fold) {
    std::vector<std::size_t> train;
    for (std::size_t i = 0; i < stars.size(); ++i) {
      if (static_cast<int>(i % static_cast<std::size_t>(folds)) != fold) train.push_back(i);
    }
    const auto w = fit_candidate(tan, stars, train, order, radial);
    if (!w) return std::nullopt;
    for (std::size_t i = static_cast<std::size_t>(fold); i < stars.size();
         i += static_cast<std::size_t>(folds)) {
      const double e =
          angle_arcsec(w->pixel_to_direction(stars[i].x_px, stars[i].y_px), stars[i].icrs_unit);
      sum2 += e * e;
    }
  }
  return std::sqrt(sum2 / static_cast<double>(stars.size()));
}

}  // namespace

double wcs_rms_arcsec(const TanSipWcs& wcs, std::span<const SkyStar> stars) {
  if (stars.empty()) return 0.0;
  double sum2 = 0.0;
  for (const SkyStar& s : stars) {
    const double e = angle_arcsec(wcs.pixel_to_direction(s.x_px, s.y_px), s.icrs_unit);
    sum2 += e * e;
  }
  return std::sqrt(sum2 / static_cast<double>(stars.size()));
}

StarSipFit fit_sip_to_stars(const TanSipWcs& tan, std::span<const SkyStar> stars,
                            const StarSipOptions& options) {
  if (options.min_order < 2 || options.max_order < options.min_order || options.max_order > 9 ||
      options.stars_per_coefficient < 1 || options.folds < 2 ||
      !(options.min_improvement > 0.0 && options.min_improvement <= 1.0)) {
    throw InputError(
        "SIP fit to stars: options out of range (2 <= min_order <= max_order <= 9, "
        "stars_per_coefficient >= 1, folds >= 2, 0 < min_improvement <= 1)");
  }
  StarSipFit out;
  out.wcs = tan;
  out.stars = static_cast<int>(stars.size());
  out.tan_rms_arcsec = wcs_rms_arcsec(tan, stars);
  out.rms_arcsec = out.tan_rms_arcsec;
  const int k = options.stars_per_coefficient;
  // The fewest coefficients per axis of any candidate: the radial-only form's 4.
  const int fewest =
      options.radial ? kRadialCoefficients : coefficients_per_axis(options.min_order);
  if (out.stars < k * fewest) {
    out.reason = "tan: " + std::to_string(out.stars) + " matched stars; SIP " +
                 (options.radial ? std::string("(radial only)")
                                 : "order " + std::to_string(options.min_order)) +
                 " needs at least " + std::to_string(k * fewest) + " (" + std::to_string(k) +
                 " per coefficient, " + std::to_string(fewest) + " per axis)";
    return out;
  }
  std::vector<std::size_t> all(stars.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  const SipOrderScore* best = nullptr;
  // The radial-only form first (4 coefficients per axis counting the shared k), then every
  // order with all its terms.
  if (options.radial && out.stars >= k * kRadialCoefficients) {
    const auto cv = held_out_rms_arcsec(tan, stars, 3, true, options.folds);
    const auto w = fit_radial_to_stars(tan, stars, all);
    if (cv && w) {
      out.orders.push_back({3, kRadialCoefficients, wcs_rms_arcsec(*w, stars), *cv, true});
    }
  }
  for (int order = options.min_order; order <= options.max_order; ++order) {
    if (out.stars < k * coefficients_per_axis(order)) break;
    const auto cv = held_out_rms_arcsec(tan, stars, order, false, options.folds);
    const auto w = fit_forward_to_stars(tan, stars, all, order);
    if (!cv || !w) continue;  // degenerate star layout at this order
    out.orders.push_back({order, coefficients_per_axis(order), wcs_rms_arcsec(*w, stars), *cv});
  }
  for (const SipOrderScore& s : out.orders) {
    if (best == nullptr || s.held_out_rms_arcsec < best->held_out_rms_arcsec) best = &s;
  }
  if (best == nullptr) {
    out.reason = "tan: the matched stars do not determine a SIP polynomial (degenerate layout)";
    return out;
  }
  if (!(best->held_out_rms_arcsec < options.min_improvement * out.tan_rms_arcsec)) {
    char text[240];
    std::snprintf(text, sizeof text,
                  "tan: SIP does not help: the best form (order %d%s) has a held-out RMS of "
                  "%.2f\" against %.2f\" for TAN (needs < %.2f x)",
                  best->order, best->radial ? ", radial only" : "", best->held_out_rms_arcsec,
                  out.tan_rms_arcsec, options.min_improvement);
    out.reason = text;
    return out;
  }
  TanSipWcs w = *fit_candidate(tan, stars, all, best->order, best->radial);
  {
    // AP/BP of the fitted forward polynomial over the whole detector.
    const TangentFrame f = tangent_frame(w.crval1_deg, w.crval2_deg);
    const PixelToSky forward = [&](double x, double y) -> std::optional<Eigen::Vector3d> {
      return w.pixel_to_direction(x, y);
    };
    const double cx = w.crpix1 - 1.0, cy = w.crpix2 - 1.0;
    const std::string what = "TAN-SIP WCS fitted to the matched stars";
    const SipFitOptions& o = options.inverse;
    try {
      const std::vector<Sample> fit =
          sample_grid(forward, f, w.width_px, w.height_px, o.fit_grid_per_axis, cx, cy, what);
      const std::vector<Sample> check =
          sample_grid(forward, f, w.width_px, w.height_px, o.check_grid_per_axis, cx, cy, what);
      fit_inverse_into(w, fit, check, 0.5 * std::max(w.width_px, w.height_px), o, what);
    } catch (const InputError& e) {
      out.reason = std::string("tan: order ") + std::to_string(best->order) +
                   " would help, but its inverse is not representable: " + e.what();
      return out;
    }
  }
  w.stars_fitted = out.stars;
  w.star_rms_arcsec = best->in_sample_rms_arcsec;
  w.star_held_out_rms_arcsec = best->held_out_rms_arcsec;
  out.wcs = w;
  out.sip = true;
  out.order = best->order;
  out.radial = best->radial;
  out.rms_arcsec = best->in_sample_rms_arcsec;
  out.held_out_rms_arcsec = best->held_out_rms_arcsec;
  char text[240];
  std::snprintf(text, sizeof text,
                "sip order %d%s: the lowest held-out RMS of the forms tried, %.2f\" (%d-fold), "
                "against %.2f\" for TAN",
                best->order, best->radial ? " (radial only)" : "", best->held_out_rms_arcsec,
                options.folds, out.tan_rms_arcsec);
  out.reason = text;
  return out;
}

}  // namespace startrack::solve
