// Tests of core/attitude/frames (owned with the simulator, which defines the conventions).
#include "core/attitude/frames.hpp"

#include <gtest/gtest.h>

#include <random>

#include "core/astro/gnomonic.hpp"
#include "core/astro/places.hpp"
#include "core/attitude/boresight.hpp"
#include "core/common/units.hpp"

namespace startrack::frames {
namespace {

// Boresight/roll -> rotation -> boresight/roll at random pointings (poles excluded).
TEST(Frames, SkyPointingRoundTrip) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    const SkyPointing p{kTwoPi * u(rng), std::asin(0.999 * (2.0 * u(rng) - 1.0)), kTwoPi * u(rng)};
    const Eigen::Matrix3d r = base_from_icrs_of(p);
    EXPECT_NEAR((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-15);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-15);
    const SkyPointing back = sky_pointing_of(r);
    // Round-trip through trigonometry: ~1e-15 rad; 1e-12 leaves room near the poles.
    EXPECT_NEAR(std::remainder(back.ra_rad - p.ra_rad, kTwoPi), 0.0, 1e-12);
    EXPECT_NEAR(back.dec_rad, p.dec_rad, 1e-12);
    EXPECT_NEAR(std::remainder(back.roll_rad - p.roll_rad, kTwoPi), 0.0, 1e-12);
  }
}

// Roll 0: the base tangent plane about -z is the standard coordinates (xi, eta) about the
// boresight (mu = xi towards east, nu = eta towards north), as docs/conventions.md states.
TEST(Frames, RollZeroBaseTangentPlaneIsStandardCoordinates) {
  const astro::RaDec centre{deg_to_rad(123.4), deg_to_rad(38.5)};
  const Eigen::Matrix3d r = base_from_icrs_of({centre.ra_rad, centre.dec_rad, 0.0});
  const astro::RaDec star{deg_to_rad(124.0), deg_to_rad(38.0)};
  const Eigen::Vector3d d = r * astro::unit_vector(star);
  const auto xy = astro::gnomonic_project(star, centre);
  ASSERT_TRUE(xy.has_value());
  EXPECT_NEAR(d.y() / -d.z(), xy->xi, 1e-15);
  EXPECT_NEAR(d.x() / -d.z(), xy->eta, 1e-15);
}

// Roll is the position angle of the detector +y axis: the same definition as the attitude
// solver's boresight_of (core/attitude/boresight.hpp) through the nominal mounting.
TEST(Frames, RollAgreesWithAttitudeBoresightConvention) {
  const SkyPointing p{deg_to_rad(10.0), deg_to_rad(-20.0), deg_to_rad(33.0)};
  const Eigen::Matrix3d detector_from_icrs =
      nominal_base_from_detector().transpose() * base_from_icrs_of(p);
  const attitude::Boresight b = attitude::boresight_of(detector_from_icrs);
  EXPECT_NEAR(b.ra_rad, p.ra_rad, 1e-12);
  EXPECT_NEAR(b.dec_rad, p.dec_rad, 1e-12);
  EXPECT_NEAR(b.roll_rad, p.roll_rad, 1e-12);
}

TEST(Frames, BaseAnglesRoundTripAndZeroIsLevelNorthAligned) {
  EXPECT_NEAR((ned_from_base_of({}) - Eigen::Matrix3d::Identity()).norm(), 0.0, 0.0);
  // Yaw 90 deg: base +x (forward) points east.
  const Eigen::Vector3d forward = ned_from_base_of({kPi / 2, 0.0, 0.0}) * Eigen::Vector3d::UnitX();
  EXPECT_NEAR((forward - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-15);
  // Pitch +10 deg: the nose goes up (NED z negative).
  const Eigen::Vector3d nose =
      ned_from_base_of({0.0, deg_to_rad(10.0), 0.0}) * Eigen::Vector3d::UnitX();
  EXPECT_LT(nose.z(), 0.0);
  // Roll +10 deg: starboard goes down.
  const Eigen::Vector3d starboard =
      ned_from_base_of({0.0, 0.0, deg_to_rad(10.0)}) * Eigen::Vector3d::UnitY();
  EXPECT_GT(starboard.z(), 0.0);
  const BaseAngles a{deg_to_rad(250.0), deg_to_rad(-7.0), deg_to_rad(12.0)};
  const BaseAngles back = base_angles_of(ned_from_base_of(a));
  EXPECT_NEAR(back.yaw_rad, a.yaw_rad, 1e-14);
  EXPECT_NEAR(back.pitch_rad, a.pitch_rad, 1e-14);
  EXPECT_NEAR(back.roll_rad, a.roll_rad, 1e-14);
}

TEST(Frames, EnuNedSwap) {
  const Eigen::Vector3d enu(1.0, 2.0, 3.0);
  EXPECT_EQ(ned_from_enu(enu), Eigen::Vector3d(2.0, 1.0, -3.0));
  EXPECT_EQ(enu_from_ned(ned_from_enu(enu)), enu);
}

// ned_from_icrs against ERFA's observed places (no refraction): they differ only by annual
// aberration (in both: the GCRS apparent direction is used here) and diurnal aberration,
// <= 0.32" x cos(latitude). Seed site and epoch (method.md): E 121 23'40", N 38 31'20".
TEST(Frames, NedFromIcrsAgreesWithObservedPlacesWithinDiurnalAberration) {
  const auto utc = astro::parse_utc_iso8601("2013-12-14T12:00:00Z", "test");
  const auto t = astro::time_scales_from_utc(utc, 0.0, "test");
  const astro::Site site{deg_to_rad(121.0 + 23.0 / 60 + 40.0 / 3600),
                         deg_to_rad(38.0 + 31.0 / 60 + 20.0 / 3600), 50.0};
  const astro::ObservedPlaces observed(t, site, astro::Weather{});
  const astro::ApparentPlaces apparent(t);
  const Eigen::Matrix3d ned_icrs = ned_from_icrs(t, site);
  double rc2i[3][3];
  eraC2i06a(t.tt.jd1, t.tt.jd2, rc2i);
  Eigen::Matrix3d cirs_from_gcrs;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) cirs_from_gcrs(i, j) = rc2i[i][j];
  const astro::RaDec zenith = observed.zenith(astro::ApparentConvention::kCioBased);
  for (int k = 0; k < 20; ++k) {
    astro::CatalogAstrometry star;
    // Stars within 10 deg of the zenith (CIRS positions taken back to GCRS axes).
    const Eigen::Vector3d z_cirs = astro::unit_vector(zenith);
    const Eigen::Vector3d offset(std::cos(k * 0.7), std::sin(k * 0.7), 0.0);
    const Eigen::Vector3d cirs = (z_cirs + 0.01 * k * offset).normalized();
    const astro::RaDec icrs = astro::ra_dec_of(cirs_from_gcrs.transpose() * cirs);
    star.ra_rad = icrs.ra_rad;
    star.dec_rad = icrs.dec_rad;
    const Eigen::Vector3d gcrs_apparent =
        cirs_from_gcrs.transpose() *
        astro::unit_vector(apparent.apparent(star, astro::ApparentConvention::kCioBased));
    const Eigen::Vector3d ned_frames = ned_icrs * gcrs_apparent;
    const Eigen::Vector3d ned_erfa = ned_from_enu(astro::east_north_up(observed.observe(star)));
    EXPECT_LT(rad_to_arcsec(angle_between_rad(ned_frames, ned_erfa)), 0.32) << "star " << k;
  }
}

TEST(Frames, QuaternionIsBaseFromIcrsScalarFirst) {
  const Eigen::Matrix3d r = base_from_icrs_of({1.0, 0.5, 2.0});
  const Eigen::Quaterniond q = attitude_quaternion(r);
  EXPECT_GE(q.w(), 0.0);
  const Eigen::Vector3d v(0.3, -0.4, 0.866);
  EXPECT_NEAR((q * v - r * v).norm(), 0.0, 1e-15);
  EXPECT_EQ(scalar_first(q)[0], q.w());
}

}  // namespace
}  // namespace startrack::frames
