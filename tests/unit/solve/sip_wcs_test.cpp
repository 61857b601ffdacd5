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

// ---- SIP fitted to matched stars (fit_sip_to_stars) ----

// Stars at random pixels of the model's detector, their catalog direction the model's sky of
// the true pixel, their measured pixel off by Gaussian noise of sigma_px per axis.
std::vector<SkyStar> noisy_stars(const PixelToSky& sky, int width, int height, int count,
                                 double sigma_px, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(0.0, width - 1.0), uy(0.0, height - 1.0);
  std::normal_distribution<double> noise(0.0, sigma_px);
  std::vector<SkyStar> stars;
  for (int i = 0; i < count; ++i) {
    const double x = ux(rng), y = uy(rng);
    stars.push_back({x + noise(rng), y + noise(rng), *sky(x, y)});
  }
  return stars;
}

// The undistorted sensor (the nominal physical model: a centred pinhole in the base frame).
const calib::SensorModel& nominal_sensor() {
  static const calib::SensorModel m =
      calib::SensorModel::nominal(calib::SensorModelType::kPhysical, wide_geometry());
  return m;
}

// The pure TAN a solve without calibration writes: the nominal focal length, centred.
TanSipWcs pinhole_tan(const Eigen::Matrix3d& base_from_icrs) {
  return fit_tan_sip(nominal_sensor(), base_from_icrs);
}

// The RMS angle that centroid noise alone leaves: sqrt(2) sigma (two axes) x the pixel scale.
double noise_rms_arcsec(double sigma_px) {
  return std::sqrt(2.0) * sigma_px * rad_to_arcsec(1.0 / wide_geometry().focal_length_px);
}

TEST(StarSip, DistortedLensChoosesSipDownToTheCentroidNoise) {
  const calib::SensorModel model = distorted_physical();
  const Eigen::Matrix3d r = base_from_icrs_at(56.75, 24.1, 15.0);
  const PixelToSky sky = [&](double x, double y) -> std::optional<Eigen::Vector3d> {
    return Eigen::Vector3d(r.transpose() * *model.pixel_to_base_direction({x, y}));
  };
  const double sigma_px = 0.1;
  const auto stars = noisy_stars(sky, 2048, 1536, 250, sigma_px, 7);
  const StarSipFit fit = fit_sip_to_stars(pinhole_tan(r), stars);
  ASSERT_TRUE(fit.sip) << fit.reason;
  // k1 is a cubic term: order 2 cannot follow it.
  EXPECT_GE(fit.order, 3) << fit.reason;
  EXPECT_TRUE(fit.wcs.is_sip());
  EXPECT_EQ(fit.wcs.sip_order, fit.order);
  EXPECT_EQ(fit.stars, 250);
  // The pinhole TAN is off by pixels; the SIP fit comes down to the noise: its held-out RMS
  // within 25 % of the noise floor (above it by the estimation noise of ~2 x 21 coefficients
  // in 500 equations, ~5 %).
  const double floor_arcsec = noise_rms_arcsec(sigma_px);
  EXPECT_GT(fit.tan_rms_arcsec, 10.0 * floor_arcsec);
  EXPECT_LT(fit.held_out_rms_arcsec, 1.25 * floor_arcsec) << fit.reason;
  EXPECT_GT(fit.held_out_rms_arcsec, 0.8 * floor_arcsec) << fit.reason;
  EXPECT_LE(fit.rms_arcsec, fit.held_out_rms_arcsec);  // in-sample is the optimistic one
  EXPECT_DOUBLE_EQ(fit.rms_arcsec, wcs_rms_arcsec(fit.wcs, stars));
  // The radial-only form and every order 2..5 were scored (250 stars allow 3 x 21 = 63 for
  // order 5); k1 alone does not describe this lens (k2, decentring, fx != fy): not radial.
  ASSERT_EQ(fit.orders.size(), 5u);
  EXPECT_TRUE(fit.orders.front().radial);
  EXPECT_EQ(fit.orders[1].order, 2);
  EXPECT_EQ(fit.orders.back().coefficients, 21);
  EXPECT_FALSE(fit.radial);
  EXPECT_NE(fit.reason.find("sip order " + std::to_string(fit.order)), std::string::npos)
      << fit.reason;
  // The noise-free sky of any pixel within a few tenths of the noise floor (the fit's own
  // coefficient noise), and AP/BP inverts the forward polynomial over the whole detector.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ux(0.0, 2047.0), uy(0.0, 1535.0);
  double sum2 = 0.0, back_px = 0.0;
  for (int i = 0; i < 500; ++i) {
    const double x = ux(rng), y = uy(rng);
    const Eigen::Vector3d d = fit.wcs.pixel_to_direction(x, y);
    sum2 += std::pow(rad_to_arcsec(angle_rad(d, *sky(x, y))), 2);
    const auto p = fit.wcs.direction_to_pixel(d);
    ASSERT_TRUE(p.has_value());
    back_px = std::max(back_px, std::hypot(p->x() - x, p->y() - y));
  }
  EXPECT_LT(std::sqrt(sum2 / 500.0), 0.5 * floor_arcsec);
  EXPECT_LE(back_px, 0.05);
  EXPECT_LE(fit.wcs.inverse_max_error_px, 0.05);
  std::printf(
      "distorted lens, 250 stars, sigma 0.1 px: %s; TAN %.2f\", SIP %.2f\" (held out %.2f\", "
      "noise floor %.2f\")\n",
      fit.reason.c_str(), fit.tan_rms_arcsec, fit.rms_arcsec, fit.held_out_rms_arcsec,
      floor_arcsec);
}

TEST(StarSip, UndistortedStarsKeepTan) {
  // Stars exactly on the pinhole, with noise: SIP can only fit the noise, its held-out RMS is
  // not below the TAN's, so TAN stays and says why.
  const Eigen::Matrix3d r = base_from_icrs_at(200.0, -40.0, 70.0);
  const calib::NominalGeometry g = wide_geometry();
  const PixelToSky sky = [&](double x, double y) -> std::optional<Eigen::Vector3d> {
    return Eigen::Vector3d(r.transpose() * *nominal_sensor().pixel_to_base_direction({x, y}));
  };
  const TanSipWcs tan = pinhole_tan(r);
  const auto stars = noisy_stars(sky, g.width_px, g.height_px, 150, 0.2, 5);
  const StarSipFit fit = fit_sip_to_stars(tan, stars);
  EXPECT_FALSE(fit.sip) << fit.reason;
  EXPECT_FALSE(fit.wcs.is_sip());
  EXPECT_EQ(fit.order, 0);
  EXPECT_DOUBLE_EQ(fit.wcs.crval1_deg, tan.crval1_deg);
  EXPECT_DOUBLE_EQ(fit.rms_arcsec, fit.tan_rms_arcsec);
  EXPECT_NEAR(fit.tan_rms_arcsec, noise_rms_arcsec(0.2), 0.15 * noise_rms_arcsec(0.2));
  EXPECT_NE(fit.reason.find("tan: SIP does not help"), std::string::npos) << fit.reason;
  EXPECT_FALSE(fit.orders.empty());  // scored, then refused
  for (const SipOrderScore& o : fit.orders) {
    EXPECT_GE(o.held_out_rms_arcsec, 0.95 * fit.tan_rms_arcsec) << o.order;
  }
}

TEST(StarSip, TheStarCountLimitsTheOrder) {
  const calib::SensorModel model = distorted_physical();
  const Eigen::Matrix3d r = base_from_icrs_at(10.0, 60.0, -20.0);
  const PixelToSky sky = [&](double x, double y) -> std::optional<Eigen::Vector3d> {
    return Eigen::Vector3d(r.transpose() * *model.pixel_to_base_direction({x, y}));
  };
  // 40 stars: 3 per coefficient allows order 3 (10 per axis: 30), not 4 (15: 45).
  const StarSipFit forty =
      fit_sip_to_stars(pinhole_tan(r), noisy_stars(sky, 2048, 1536, 40, 0.1, 3));
  ASSERT_EQ(forty.orders.size(), 3u);  // radial, 2, 3
  EXPECT_EQ(forty.orders.back().order, 3);
  EXPECT_TRUE(forty.sip) << forty.reason;
  // 17 stars: not order 2 (18), only the radial-only form (12).
  const StarSipFit some =
      fit_sip_to_stars(pinhole_tan(r), noisy_stars(sky, 2048, 1536, 17, 0.1, 3));
  ASSERT_EQ(some.orders.size(), 1u);
  EXPECT_TRUE(some.orders.front().radial);
  // 11 stars: nothing.
  const StarSipFit few = fit_sip_to_stars(pinhole_tan(r), noisy_stars(sky, 2048, 1536, 11, 0.1, 3));
  EXPECT_FALSE(few.sip);
  EXPECT_TRUE(few.orders.empty());
  EXPECT_NE(few.reason.find("11 matched stars; SIP (radial only) needs at least 12"),
            std::string::npos)
      << few.reason;
}

TEST(StarSip, StarsOnALineAreDegenerate) {
  const Eigen::Matrix3d r = base_from_icrs_at(10.0, 0.0, 0.0);
  const TanSipWcs tan = pinhole_tan(r);
  std::vector<SkyStar> line;
  for (int i = 0; i < 60; ++i) {
    const double x = 20.0 + 30.0 * i;
    // Along the centre row (v = 0): the radial stretch keeps them on it.
    line.push_back({x, 767.5, tan.pixel_to_direction(x + 0.3, 767.5)});
  }
  const StarSipFit fit = fit_sip_to_stars(tan, line);
  EXPECT_FALSE(fit.sip);
  EXPECT_NE(fit.reason.find("degenerate"), std::string::npos) << fit.reason;
}

TEST(StarSip, ABarrelLensWithFewStarsChoosesTheRadialForm) {
  // A centred barrel lens (k1 only) and 25 stars: order 2 (18 stars) cannot follow a cubic and
  // order 3 needs 30, so only the radial-only form describes it; it comes down to the noise.
  const calib::NominalGeometry g = wide_geometry();
  const calib::SensorModel barrel(calib::SensorModelType::kPhysical, g,
                                  {g.focal_length_px, g.focal_length_px, 1023.5, 767.5, -0.15, 0.0,
                                   0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
                                  "barrel");
  const Eigen::Matrix3d r = base_from_icrs_at(300.0, 45.0, 10.0);
  const PixelToSky sky = [&](double x, double y) -> std::optional<Eigen::Vector3d> {
    return Eigen::Vector3d(r.transpose() * *barrel.pixel_to_base_direction({x, y}));
  };
  const auto stars = noisy_stars(sky, g.width_px, g.height_px, 25, 0.1, 17);
  const StarSipFit fit = fit_sip_to_stars(pinhole_tan(r), stars);
  ASSERT_TRUE(fit.sip) << fit.reason;
  EXPECT_TRUE(fit.radial) << fit.reason;
  EXPECT_EQ(fit.order, 3);
  EXPECT_NE(fit.reason.find("radial only"), std::string::npos) << fit.reason;
  EXPECT_DOUBLE_EQ(fit.wcs.a(3, 0), fit.wcs.a(1, 2));
  EXPECT_DOUBLE_EQ(fit.wcs.a(3, 0), fit.wcs.b(2, 1));
  EXPECT_DOUBLE_EQ(fit.wcs.a(3, 0), fit.wcs.b(0, 3));
  EXPECT_EQ(fit.wcs.a(2, 0), 0.0);
  // 25 stars, 8 fitted numbers: held-out within 40 % of the noise floor, TAN far above it.
  EXPECT_GT(fit.tan_rms_arcsec, 5.0 * noise_rms_arcsec(0.1));
  EXPECT_LT(fit.held_out_rms_arcsec, 1.4 * noise_rms_arcsec(0.1)) << fit.reason;
  std::printf("barrel, 25 stars: %s; TAN %.2f\", radial SIP %.2f\" (noise floor %.2f\")\n",
              fit.reason.c_str(), fit.tan_rms_arcsec, fit.rms_arcsec, noise_rms_arcsec(0.1));
}

}  // namespace
}  // namespace startrack::solve
