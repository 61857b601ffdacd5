// core/solve/sip_wcs: the TAN-SIP WCS of a solved frame reproduces its sensor model. The
// 0.01 px bound is the fit's design target (a hundredth of a pixel: far below any centroid
// noise), checked at random pixels that are on neither the fit nor the check grid.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/calib/sensor_model.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/solve/sip_wcs.hpp"

namespace startrack::solve {
namespace {

// A 20 deg, 2048 x 1536 sensor.
calib::NominalGeometry wide_geometry() {
  return {2048, 1536, 1024.0 / std::tan(deg_to_rad(10.0))};
}

// A strongly distorted real lens: k1 = -0.15 moves the corners by 9 px (r = 0.22 in
// normalised units), plus k2, decentring, a shifted principal point, unequal fx/fy, tilt and
// a rotation about the boresight.
calib::SensorModel distorted_physical() {
  const calib::NominalGeometry g = wide_geometry();
  const double f = g.focal_length_px;
  return calib::SensorModel(calib::SensorModelType::kPhysical, g,
                            {f * 1.003, f * 1.0035, 1031.7, 760.2, -0.15, 0.06, 0.0, 2e-4, -1e-4,
                             deg_to_rad(0.05), deg_to_rad(-0.03), deg_to_rad(0.7)},
                            "test physical");
}

calib::SensorModel distorted_poly14() {
  // Normalised coordinates reach 0.22: a6 = -0.1 is 5 px at the corners, the quadratic
  // terms about 1-2 px.
  return calib::SensorModel(
      calib::SensorModelType::kPoly14, wide_geometry(),
      {2e-3, 1e-3, 1e-4, 3e-3, -2e-3, 1e-3, -0.1, -1e-3, 1.5e-3, -2e-4, 1e-3, 2e-3, -3e-3, -0.09},
      "test poly14");
}

calib::SensorModel tilted_affine6() {
  return calib::SensorModel(calib::SensorModelType::kAffine6, wide_geometry(),
                            {1.002, 0.999, deg_to_rad(0.4), deg_to_rad(0.45), 3e-3, -2e-3},
                            "test affine6");
}

Eigen::Matrix3d base_from_icrs_at(double ra_deg, double dec_deg, double roll_deg) {
  // Any proper rotation works; build one from three angles.
  return (Eigen::AngleAxisd(deg_to_rad(roll_deg), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(deg_to_rad(90.0 + dec_deg), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(-deg_to_rad(ra_deg), Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

double angle_rad(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

struct Errors {
  double forward_px = 0.0;  // SIP pixel -> sky vs the model, in local pixels
  double inverse_px = 0.0;  // model sky -> SIP AP/BP pixel vs the pixel
};

Errors random_pixel_errors(const TanSipWcs& w, const calib::SensorModel& model,
                           const Eigen::Matrix3d& base_from_icrs) {
  std::mt19937_64 rng(42);
  const auto& g = model.geometry();
  std::uniform_real_distribution<double> ux(-0.5, g.width_px - 0.5), uy(-0.5, g.height_px - 0.5);
  Errors e;
  for (int i = 0; i < 3000; ++i) {
    const double x = ux(rng), y = uy(rng);
    const Eigen::Vector3d truth =
        base_from_icrs.transpose() * *model.pixel_to_base_direction({x, y});
    const Eigen::Vector3d next =
        base_from_icrs.transpose() * *model.pixel_to_base_direction({x + 1.0, y});
    const double px_rad = angle_rad(truth, next);  // the local pixel scale
    e.forward_px = std::max(e.forward_px, angle_rad(w.pixel_to_direction(x, y), truth) / px_rad);
    const auto back = w.direction_to_pixel(truth);
    EXPECT_TRUE(back.has_value());
    if (back) e.inverse_px = std::max(e.inverse_px, std::hypot(back->x() - x, back->y() - y));
  }
  return e;
}

void expect_reproduces(const calib::SensorModel& model, const Eigen::Matrix3d& base_from_icrs) {
  const TanSipWcs w = fit_tan_sip(model, base_from_icrs);
  EXPECT_TRUE(w.is_sip()) << model.name();
  EXPECT_LE(w.max_error_px, 0.01) << model.name();
  EXPECT_LE(w.inverse_max_error_px, 0.01) << model.name();
  EXPECT_DOUBLE_EQ(w.crpix1, 1024.5);
  EXPECT_DOUBLE_EQ(w.crpix2, 768.5);
  // CRVAL is the model's direction of the detector centre.
  const Eigen::Vector3d centre =
      base_from_icrs.transpose() * *model.pixel_to_base_direction({1023.5, 767.5});
  const double ra = deg_to_rad(w.crval1_deg), dec = deg_to_rad(w.crval2_deg);
  const Eigen::Vector3d crval(std::cos(dec) * std::cos(ra), std::cos(dec) * std::sin(ra),
                              std::sin(dec));
  EXPECT_LT(rad_to_arcsec(angle_rad(crval, centre)), 1e-6);
  const Errors e = random_pixel_errors(w, model, base_from_icrs);
  EXPECT_LE(e.forward_px, 0.01) << model.name();
  EXPECT_LE(e.inverse_px, 0.01) << model.name();
  std::printf(
      "%-9s SIP order %d (inverse %d): check grid max %.2e px rms %.2e px, inverse %.2e "
      "px; random pixels %.2e / %.2e px\n",
      model.name(), w.sip_order, w.inverse_order, w.max_error_px, w.rms_error_px,
      w.inverse_max_error_px, e.forward_px, e.inverse_px);
}

TEST(SipWcs, StronglyDistortedPhysicalLens) {
  const calib::SensorModel model = distorted_physical();
  // The distortion is real: the corner moves by several pixels from the undistorted pinhole.
  const calib::SensorModel nominal =
      calib::SensorModel::nominal(calib::SensorModelType::kPhysical, wide_geometry());
  const auto corner = model.base_direction_to_pixel(*nominal.pixel_to_base_direction({0.0, 0.0}));
  ASSERT_TRUE(corner.has_value());
  EXPECT_GT(std::hypot(corner->x_px, corner->y_px), 5.0);
  expect_reproduces(model, base_from_icrs_at(83.8, -5.4, 30.0));
}

TEST(SipWcs, Poly14AndAffine6) {
  expect_reproduces(distorted_poly14(), base_from_icrs_at(210.0, 54.0, -120.0));
  expect_reproduces(tilted_affine6(), base_from_icrs_at(0.2, 10.0, 200.0));
}

TEST(SipWcs, NearThePoleAndAcrossRaZero) {
  // CRVAL within 0.01 deg of the pole, and fields straddling RA 0.
  expect_reproduces(distorted_physical(), base_from_icrs_at(10.0, 89.99, 45.0));
  expect_reproduces(distorted_physical(), base_from_icrs_at(359.99, -30.0, 90.0));
}

TEST(SipWcs, NominalModelIsPureTan) {
  const calib::SensorModel model =
      calib::SensorModel::nominal(calib::SensorModelType::kPhysical, wide_geometry());
  const Eigen::Matrix3d r = base_from_icrs_at(120.0, -60.0, 10.0);
  const TanSipWcs w = fit_tan_sip(model, r);
  EXPECT_FALSE(w.is_sip());
  EXPECT_EQ(w.inverse_order, 0);
  EXPECT_LT(w.max_error_px, 1e-6);
  const Errors e = random_pixel_errors(w, model, r);
  EXPECT_LT(e.forward_px, 1e-6);
  EXPECT_LT(e.inverse_px, 1e-6);
}

TEST(SipWcs, CentredPinholeIsTheAnalyticTan) {
  // For a pinhole at the detector centre, CD = [[x.e, y.e], [x.n, y.n]] / f (deg/px), with x,
  // y the detector axes on the sky and e, n east and north at the boresight.
  const ident::PinholeCamera camera = ident::PinholeCamera::centred(1024, 768, 3000.0);
  const Eigen::Matrix3d r = base_from_icrs_at(45.0, 20.0, 33.0);
  const TanSipWcs w = fit_tan_sip(camera, r);
  EXPECT_FALSE(w.is_sip());
  const Eigen::Vector3d x = r.row(0).transpose(), y = r.row(1).transpose(),
                        z = r.row(2).transpose();
  const Eigen::Vector3d north = (Eigen::Vector3d::UnitZ() - z.z() * z).normalized();
  const Eigen::Vector3d east = north.cross(z);
  const double k = kDegPerRad / camera.focal_px;
  EXPECT_NEAR(w.cd_deg_per_px(0, 0), k * x.dot(east), 1e-12);
  EXPECT_NEAR(w.cd_deg_per_px(0, 1), k * y.dot(east), 1e-12);
  EXPECT_NEAR(w.cd_deg_per_px(1, 0), k * x.dot(north), 1e-12);
  EXPECT_NEAR(w.cd_deg_per_px(1, 1), k * y.dot(north), 1e-12);
}

TEST(SipWcs, RefusesWhatNoPolynomialReaches) {
  // A map with a 1 px ripple of 14 px period: no SIP polynomial of order <= 9 follows it.
  const ident::PinholeCamera camera = ident::PinholeCamera::centred(1024, 1024, 3000.0);
  const PixelToSky rippled = [&](double x, double y) -> std::optional<Eigen::Vector3d> {
    return camera.direction(x + std::sin(x / 2.2), y);
  };
  try {
    fit_tan_sip(rippled, 1024, 1024, SipFitOptions{}, "rippled test map");
    FAIL() << "a ripple was fitted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("rippled test map"), std::string::npos) << m;
    EXPECT_NE(m.find("0.05 px bound"), std::string::npos) << m;
  }
}

TEST(SipWcs, RefusesPixelsWithoutDirection) {
  const PixelToSky blind = [](double x, double) -> std::optional<Eigen::Vector3d> {
    if (x > 500.0) return std::nullopt;
    return Eigen::Vector3d(0.0, 0.0, 1.0);
  };
  EXPECT_THROW(fit_tan_sip(blind, 1024, 1024, SipFitOptions{}, "half-blind map"), InputError);
}

}  // namespace
}  // namespace startrack::solve
