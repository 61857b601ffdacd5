#pragma once
// Sensor models (COLMAP-style): each model is a small struct with a name, a documented
// parameter list and TEMPLATED static functions, so that the same code serves the runtime
// (T = double) and Ceres autodiff (T = ceres::Jet).
//
// Every model maps a pixel position to the ideal base-frame tangent-plane coordinates
// (mu, nu) and back. Conventions (docs/conventions.md):
//   pixel   x = column, y = row of the stored image, (0, 0) = centre of the first stored
//           pixel; units px.
//   base    x forward, y starboard, z down; the sensor boresight is nominally along -z.
//   tangent plane of the base frame about -z:  mu = d_y / (-d_z),  nu = d_x / (-d_z)
//           (for a leveled, north-aligned base: mu towards east, nu towards north, at the
//           zenith). Dimensionless (tangent of the angle from the boresight).
//   nominal mounting: pixel +x towards +mu, pixel +y towards +nu.
//   normalised pixel coordinates (affine6, poly14):
//           x = (x_px - cx0) / f0,  y = (y_px - cy0) / f0,
//           cx0 = (width - 1) / 2, cy0 = (height - 1) / 2, f0 = nominal focal length in px,
//           so that x, y are comparable to mu, nu (x = mu for a perfect nominal sensor).
//
// Each model provides
//   static constexpr const char* kName;
//   static constexpr int kNumParams;
//   static constexpr std::array<const char*, kNumParams> kParamNames;
//   static constexpr std::array<ParamGroup, kNumParams> kParamGroups;
//       what each parameter is (COLMAP's focal / principal point / extra indices), so that
//       generic code (the configuration reader, reports) never names a model's parameters
//   static constexpr bool kPrincipalPointInPixels;
//       true: the kPrincipalPoint pair is the boresight pixel itself (x, y in px); false: it
//       is the tangent-plane offset (mu, nu) added after the mapping, dimensionless
//   static std::array<double, kNumParams> nominal_params(const NominalGeometry&);
//       the parameters of a perfect sensor (the identity gnomonic mapping)
//   template <typename T> static bool pixel_to_tangent(const T* params,
//       const NominalGeometry&, const T& x_px, const T& y_px, T* mu, T* nu);
//   template <typename T> static bool tangent_to_pixel(const T* params,
//       const NominalGeometry&, const T& mu, const T& nu, T* x_px, T* y_px);
// Both return false when the point has no image (behind the detector, or an iterative
// inverse that does not converge). The closed-form direction of each model is named in its
// comment; the other direction is Newton's method, converged to 1e-10 px.

#include <ceres/jet.h>
#include <ceres/rotation.h>

#include <array>
#include <cmath>

namespace startrack::calib {

// The role of a model parameter. Every model has exactly two kPrincipalPoint parameters, the
// x/mu one first.
enum class ParamGroup {
  kFocal,           // scale of the image axes (focal lengths, or relative scale factors)
  kPrincipalPoint,  // where the boresight falls: a pixel, or a tangent-plane offset
  kDistortion,      // everything else of the lens: radial, tangential, polynomial terms
  kRotation,        // angles of the detector (installation, axis rotations), radians
};

// The nominal geometry every model is defined against.
struct NominalGeometry {
  int width_px = 0;              // detector columns
  int height_px = 0;             // detector rows
  double focal_length_px = 0.0;  // nominal focal length in pixels (focal length / pitch)
  double centre_x_px() const { return 0.5 * (width_px - 1); }
  double centre_y_px() const { return 0.5 * (height_px - 1); }
};

namespace detail {

// The value (not the derivatives) of a double or a Ceres Jet.
inline double scalar_part(double value) {
  return value;
}
template <typename T, int N>
double scalar_part(const ceres::Jet<T, N>& value) {
  return scalar_part(value.a);
}

// Solves forward(x, y) = (target_a, target_b) for (x, y) by Newton's method, starting at
// (*x, *y). `forward(params, x, y, &a, &b)` is the model's closed-form direction, callable
// with T and with double. The Jacobian is evaluated in double (central differences of the
// scalar parts, step `step`), so that with T = Jet the derivative parts converge to the
// derivatives of the exact inverse (implicit function theorem) as the values do.
// `tolerance` is in the units of x, y. Returns false when it does not converge.
template <typename T, int kNumParams, typename Forward>
bool newton_invert_2d(const T* params, const Forward& forward, const T& target_a, const T& target_b,
                      double tolerance, double step, T* x, T* y) {
  std::array<double, static_cast<std::size_t>(kNumParams)> p_double{};
  for (int i = 0; i < kNumParams; ++i)
    p_double[static_cast<std::size_t>(i)] = scalar_part(params[i]);
  int converged_iterations = 0;
  for (int iteration = 0; iteration < 60; ++iteration) {
    T a, b;
    if (!forward(params, *x, *y, &a, &b)) return false;
    const T ra = a - target_a;
    const T rb = b - target_b;
    const double xs = scalar_part(*x), ys = scalar_part(*y);
    double a1, b1, a2, b2, a3, b3, a4, b4;
    if (!forward(p_double.data(), xs + step, ys, &a1, &b1) ||
        !forward(p_double.data(), xs - step, ys, &a2, &b2) ||
        !forward(p_double.data(), xs, ys + step, &a3, &b3) ||
        !forward(p_double.data(), xs, ys - step, &a4, &b4)) {
      return false;
    }
    const double j11 = (a1 - a2) / (2.0 * step), j21 = (b1 - b2) / (2.0 * step);
    const double j12 = (a3 - a4) / (2.0 * step), j22 = (b3 - b4) / (2.0 * step);
    const double det = j11 * j22 - j12 * j21;
    if (!(std::fabs(det) > 1e-300)) return false;
    const T dx = (j22 * ra - j12 * rb) / det;
    const T dy = (-j21 * ra + j11 * rb) / det;
    *x -= dx;
    *y -= dy;
    const double step_size = std::hypot(scalar_part(dx), scalar_part(dy));
    if (!std::isfinite(step_size)) return false;
    // Two more iterations after the value converged: they cost nothing and let the
    // derivative parts of a Jet settle too.
    if (step_size < tolerance) {
      if (++converged_iterations >= 2) return true;
    }
  }
  return false;
}

}  // namespace detail

// Base-frame unit direction (d_x, d_y, d_z) <-> tangent-plane coordinates about -z.
// False when the direction is not in front of the sensor (d_z >= 0).
template <typename T>
bool base_direction_to_tangent(const T* d, T* mu, T* nu) {
  const T depth = -d[2];
  if (!(detail::scalar_part(depth) > 0.0)) return false;
  *mu = d[1] / depth;
  *nu = d[0] / depth;
  return true;
}

// The unit base-frame direction of tangent-plane coordinates (mu, nu).
template <typename T>
void tangent_to_base_direction(const T& mu, const T& nu, T* d) {
  using std::sqrt;
  const T norm = sqrt(T(1.0) + mu * mu + nu * nu);
  d[0] = nu / norm;
  d[1] = mu / norm;
  d[2] = T(-1.0) / norm;
}

// ---------------------------------------------------------------------------------------
// affine6: the seed's eq. 3 on normalised pixel coordinates (x, y):
//   mu = m x cos t1 - n y sin t2 + c
//   nu = m x sin t1 + n y cos t2 + f
// m, n: scale of each image axis (dimensionless, 1 = nominal focal length); t1: rotation of
// the image x axis from mu, t2: rotation of the image y axis from nu (radians; t1 != t2 is
// non-orthogonality); c, f: shift of the origin in the tangent plane (dimensionless,
// tangent-plane units). Closed form both ways (a 2x2 linear map).
struct Affine6 {
  static constexpr const char* kName = "affine6";
  static constexpr int kNumParams = 6;
  static constexpr std::array<const char*, kNumParams> kParamNames = {"m",      "n", "t1_rad",
                                                                      "t2_rad", "c", "f"};
  static constexpr std::array<ParamGroup, kNumParams> kParamGroups = {
      ParamGroup::kFocal,    ParamGroup::kFocal,          ParamGroup::kRotation,
      ParamGroup::kRotation, ParamGroup::kPrincipalPoint, ParamGroup::kPrincipalPoint};
  static constexpr bool kPrincipalPointInPixels = false;
  static std::array<double, kNumParams> nominal_params(const NominalGeometry&) {
    return {1.0, 1.0, 0.0, 0.0, 0.0, 0.0};
  }

  template <typename T>
  static bool pixel_to_tangent(const T* p, const NominalGeometry& g, const T& x_px, const T& y_px,
                               T* mu, T* nu) {
    using std::cos;
    using std::sin;
    const T x = (x_px - g.centre_x_px()) / g.focal_length_px;
    const T y = (y_px - g.centre_y_px()) / g.focal_length_px;
    *mu = p[0] * x * cos(p[2]) - p[1] * y * sin(p[3]) + p[4];
    *nu = p[0] * x * sin(p[2]) + p[1] * y * cos(p[3]) + p[5];
    return true;
  }

  template <typename T>
  static bool tangent_to_pixel(const T* p, const NominalGeometry& g, const T& mu, const T& nu,
                               T* x_px, T* y_px) {
    using std::cos;
    using std::sin;
    const T a11 = p[0] * cos(p[2]), a12 = -p[1] * sin(p[3]);
    const T a21 = p[0] * sin(p[2]), a22 = p[1] * cos(p[3]);
    const T det = a11 * a22 - a12 * a21;
    if (!(std::fabs(detail::scalar_part(det)) > 1e-300)) return false;
    const T u = mu - p[4], v = nu - p[5];
    const T x = (a22 * u - a12 * v) / det;
    const T y = (-a21 * u + a11 * v) / det;
    *x_px = x * g.focal_length_px + g.centre_x_px();
    *y_px = y * g.focal_length_px + g.centre_y_px();
    return true;
  }
};

// ---------------------------------------------------------------------------------------
// poly14: the seed's eq. 9 on normalised pixel coordinates (x, y):
//   mu - x = a0 x + a1 y + a2 + a3 x^2 + a4 x y + a5 y^2 + a6 x (x^2 + y^2)
//   nu - y = b0 x + b1 y + b2 + b3 x^2 + b4 x y + b5 y^2 + b6 y (x^2 + y^2)
// All coefficients dimensionless (x, y, mu, nu are). Zero coefficients = the identity
// (a perfect sensor). Closed form pixel -> tangent; tangent -> pixel by Newton.
struct Poly14 {
  static constexpr const char* kName = "poly14";
  static constexpr int kNumParams = 14;
  static constexpr std::array<const char*, kNumParams> kParamNames = {
      "a0", "a1", "a2", "a3", "a4", "a5", "a6", "b0", "b1", "b2", "b3", "b4", "b5", "b6"};
  // a0, b1: scale corrections of x and y; a2, b2: the offset; the rest: distortion.
  static constexpr std::array<ParamGroup, kNumParams> kParamGroups = {
      ParamGroup::kFocal,          ParamGroup::kDistortion, ParamGroup::kPrincipalPoint,
      ParamGroup::kDistortion,     ParamGroup::kDistortion, ParamGroup::kDistortion,
      ParamGroup::kDistortion,     ParamGroup::kDistortion, ParamGroup::kFocal,
      ParamGroup::kPrincipalPoint, ParamGroup::kDistortion, ParamGroup::kDistortion,
      ParamGroup::kDistortion,     ParamGroup::kDistortion};
  static constexpr bool kPrincipalPointInPixels = false;
  static std::array<double, kNumParams> nominal_params(const NominalGeometry&) { return {}; }

  // The seed's eq. 9 itself, on normalised coordinates.
  template <typename T>
  static bool normalised_to_tangent(const T* p, const T& x, const T& y, T* mu, T* nu) {
    const T r2 = x * x + y * y;
    *mu =
        x + p[0] * x + p[1] * y + p[2] + p[3] * x * x + p[4] * x * y + p[5] * y * y + p[6] * x * r2;
    *nu = y + p[7] * x + p[8] * y + p[9] + p[10] * x * x + p[11] * x * y + p[12] * y * y +
          p[13] * y * r2;
    return true;
  }

  template <typename T>
  static bool pixel_to_tangent(const T* p, const NominalGeometry& g, const T& x_px, const T& y_px,
                               T* mu, T* nu) {
    const T x = (x_px - g.centre_x_px()) / g.focal_length_px;
    const T y = (y_px - g.centre_y_px()) / g.focal_length_px;
    return normalised_to_tangent(p, x, y, mu, nu);
  }

  template <typename T>
  static bool tangent_to_pixel(const T* p, const NominalGeometry& g, const T& mu, const T& nu,
                               T* x_px, T* y_px) {
    const auto forward = [](const auto* q, const auto& x, const auto& y, auto* a, auto* b) {
      return normalised_to_tangent(q, x, y, a, b);
    };
    T x = mu, y = nu;                                    // the identity as the first guess
    const double tolerance = 1e-10 / g.focal_length_px;  // 1e-10 px
    if (!detail::newton_invert_2d<T, kNumParams>(p, forward, mu, nu, tolerance, 1e-6, &x, &y)) {
      return false;
    }
    *x_px = x * g.focal_length_px + g.centre_x_px();
    *y_px = y * g.focal_length_px + g.centre_y_px();
    return true;
  }
};

// ---------------------------------------------------------------------------------------
// physical: pinhole camera with Brown-Conrady distortion (OpenCV's k1, k2, p1, p2, k3
// convention) and the detector-to-base rotation (installation error).
//   params: fx_px, fy_px   focal length in pixels along x and y (hold fy = fx for square
//                          pixels by fitting one and copying; both are kept here)
//           cx_px, cy_px   principal point, pixels (pixel convention above)
//           k1, k2, k3     radial distortion on normalised camera coordinates
//           p1, p2         tangential (decentring) distortion
//           rx_rad, ry_rad, rz_rad  rotation vector (angle-axis, radians) taking camera-frame
//                          directions into the nominal detector frame N (x_N towards mu,
//                          y_N towards nu, z_N along the nominal boresight -z_base).
//                          rx, ry tilt the detector (a shift of the image, like cx, cy to
//                          first order: do not fit both freely), rz rotates it about the
//                          boresight.
// Camera frame C: x_C along pixel +x, y_C along pixel +y, z_C the optical axis.
// tangent -> pixel (closed form): v_C = R(r)^T (mu, nu, 1); (xn, yn) = v_C.xy / v_C.z;
//   r2 = xn^2 + yn^2; radial = 1 + k1 r2 + k2 r2^2 + k3 r2^3;
//   xd = xn radial + 2 p1 xn yn + p2 (r2 + 2 xn^2); yd = yn radial + p1 (r2 + 2 yn^2) + 2 p2 xn yn;
//   x_px = cx + fx xd; y_px = cy + fy yd.
// pixel -> tangent: undistortion by Newton, then the rotation.
struct Physical {
  static constexpr const char* kName = "physical";
  static constexpr int kNumParams = 12;
  static constexpr std::array<const char*, kNumParams> kParamNames = {
      "fx_px", "fy_px", "cx_px", "cy_px",  "k1",     "k2",
      "k3",    "p1",    "p2",    "rx_rad", "ry_rad", "rz_rad"};
  static constexpr std::array<ParamGroup, kNumParams> kParamGroups = {
      ParamGroup::kFocal,          ParamGroup::kFocal,      ParamGroup::kPrincipalPoint,
      ParamGroup::kPrincipalPoint, ParamGroup::kDistortion, ParamGroup::kDistortion,
      ParamGroup::kDistortion,     ParamGroup::kDistortion, ParamGroup::kDistortion,
      ParamGroup::kRotation,       ParamGroup::kRotation,   ParamGroup::kRotation};
  static constexpr bool kPrincipalPointInPixels = true;
  static std::array<double, kNumParams> nominal_params(const NominalGeometry& g) {
    return {g.focal_length_px,
            g.focal_length_px,
            g.centre_x_px(),
            g.centre_y_px(),
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0};
  }

  // Distortion of ideal normalised camera coordinates (xn, yn) into distorted ones.
  template <typename T>
  static bool distort(const T* p, const T& xn, const T& yn, T* xd, T* yd) {
    const T r2 = xn * xn + yn * yn;
    const T radial = T(1.0) + r2 * (p[4] + r2 * (p[5] + r2 * p[6]));
    *xd = xn * radial + T(2.0) * p[7] * xn * yn + p[8] * (r2 + T(2.0) * xn * xn);
    *yd = yn * radial + p[7] * (r2 + T(2.0) * yn * yn) + T(2.0) * p[8] * xn * yn;
    return true;
  }

  template <typename T>
  static bool tangent_to_pixel(const T* p, const NominalGeometry&, const T& mu, const T& nu,
                               T* x_px, T* y_px) {
    const T v_nominal[3] = {mu, nu, T(1.0)};
    const T inverse_rotation[3] = {-p[9], -p[10], -p[11]};
    T v_camera[3];
    ceres::AngleAxisRotatePoint(inverse_rotation, v_nominal, v_camera);
    if (!(detail::scalar_part(v_camera[2]) > 0.0)) return false;
    const T xn = v_camera[0] / v_camera[2];
    const T yn = v_camera[1] / v_camera[2];
    T xd, yd;
    distort(p, xn, yn, &xd, &yd);
    *x_px = p[2] + p[0] * xd;
    *y_px = p[3] + p[1] * yd;
    return true;
  }

  template <typename T>
  static bool pixel_to_tangent(const T* p, const NominalGeometry&, const T& x_px, const T& y_px,
                               T* mu, T* nu) {
    const T xd = (x_px - p[2]) / p[0];
    const T yd = (y_px - p[3]) / p[1];
    const auto forward = [](const auto* q, const auto& x, const auto& y, auto* a, auto* b) {
      return distort(q, x, y, a, b);
    };
    T xn = xd, yn = yd;
    const double tolerance = 1e-10 / std::fabs(detail::scalar_part(p[0]));  // 1e-10 px
    if (!detail::newton_invert_2d<T, kNumParams>(p, forward, xd, yd, tolerance, 1e-6, &xn, &yn)) {
      return false;
    }
    const T v_camera[3] = {xn, yn, T(1.0)};
    const T rotation[3] = {p[9], p[10], p[11]};
    T v_nominal[3];
    ceres::AngleAxisRotatePoint(rotation, v_camera, v_nominal);
    if (!(detail::scalar_part(v_nominal[2]) > 0.0)) return false;
    *mu = v_nominal[0] / v_nominal[2];
    *nu = v_nominal[1] / v_nominal[2];
    return true;
  }
};

}  // namespace startrack::calib
