#include "core/sim/sky_scene.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <map>

#include "core/astro/gnomonic.hpp"
#include "core/astro/places.hpp"
#include "core/attitude/apparent_directions.hpp"
#include "core/attitude/mounting.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/image/opencv_interop.hpp"
#include "tests/unit/sim/sim_test_support.hpp"

namespace startrack::sim {
namespace {

using testing::seed_like_sensor;
using testing::synthetic_stars;

// The seed's experiment (method.md): E 121 23'40", N 38 31'20", 2013-12-14 12:00 UTC.
astro::Site seed_site() {
  return astro::make_site_deg(121.0 + 23.0 / 60 + 40.0 / 3600, 38.0 + 31.0 / 60 + 20.0 / 3600, 50.0,
                              "test");
}
astro::TwoPartJd seed_utc() {
  return astro::parse_utc_iso8601("2013-12-14T12:00:00Z", "test");
}

SitePointing seed_zenith(const frames::BaseAngles& base = {}) {
  SitePointing p;
  p.site = seed_site();
  p.utc = seed_utc();
  p.dut1_s = 0.1;
  p.weather = astro::Weather{1013.0, 5.0, 0.6, 0.6};
  p.base = base;
  return p;
}

std::vector<SceneSpec> every_pointing_mode() {
  std::vector<SceneSpec> specs(4);
  specs[0].pointing = IcrsPointing{{deg_to_rad(83.8), deg_to_rad(-5.4), deg_to_rad(30.0)}, {}, 0};
  specs[1].pointing =
      IcrsPointing{{deg_to_rad(250.0), deg_to_rad(60.0), deg_to_rad(300.0)}, seed_utc(), 0.1};
  specs[2].pointing = seed_zenith();
  specs[3].pointing = seed_zenith({deg_to_rad(40.0), deg_to_rad(-20.0), deg_to_rad(15.0)});
  return specs;
}

// Issue 3's "must show": every truth star position maps back to the sky with the true sensor
// model and forward again within 1e-6 px, and the back-mapped direction matches the star's
// computed place within 1e-6 arcsec. The place is recomputed here from the star's catalog
// astrometry, independently of the scene's bookkeeping, for each pointing mode.
TEST(SkyScene, TruthIsSelfConsistent) {
  const SensorDescription sensor = seed_like_sensor();
  const StarSource source = synthetic_stars();
  for (const SceneSpec& spec : every_pointing_mode()) {
    const SceneTruth truth = compute_scene(sensor, spec, source);
    ASSERT_GT(truth.stars.size(), 50u);
    std::map<std::uint32_t, SkyStar> by_id;
    for (const SkyStar& s : source(truth.base_from_icrs.transpose() * Eigen::Vector3d(0, 0, -1),
                                   deg_to_rad(3.0), 20.0)) {
      by_id[s.id] = s;
    }
    const calib::SensorModel model = truth.model();
    std::optional<attitude::ApparentDirections> apparent;
    std::optional<astro::ObservedPlaces> observed;
    Eigen::Matrix3d base_from_ned = Eigen::Matrix3d::Identity();
    if (truth.place == PlaceKind::kApparent) {
      apparent.emplace(astro::time_scales_from_utc(*truth.utc, truth.dut1_s, "test"));
    }
    if (truth.place == PlaceKind::kObserved) {
      observed.emplace(astro::time_scales_from_utc(*truth.utc, truth.dut1_s, "test"), *truth.site,
                       *truth.weather);
      base_from_ned = frames::ned_from_base_of(*truth.base_angles).transpose();
    }
    double worst_px = 0.0, worst_arcsec = 0.0;
    for (const TruthStar& t : truth.stars) {
      ASSERT_TRUE(by_id.count(t.id)) << "star " << t.id;
      const astro::CatalogAstrometry& a = by_id[t.id].astrometry;
      Eigen::Vector3d place;
      switch (truth.place) {
        case PlaceKind::kCatalog:
          place = truth.base_from_icrs * astro::unit_vector({a.ra_rad, a.dec_rad});
          break;
        case PlaceKind::kApparent:
          place = truth.base_from_icrs * apparent->apparent(a);
          break;
        case PlaceKind::kObserved:
          place = base_from_ned * frames::ned_from_enu(astro::east_north_up(observed->observe(a)));
          break;
      }
      const auto back = model.pixel_to_base_direction({t.x_px, t.y_px});
      ASSERT_TRUE(back.has_value());
      worst_arcsec = std::max(worst_arcsec, rad_to_arcsec(frames::angle_between_rad(*back, place)));
      const auto again = model.base_direction_to_pixel(*back);
      ASSERT_TRUE(again.has_value());
      worst_px =
          std::max({worst_px, std::fabs(again->x_px - t.x_px), std::fabs(again->y_px - t.y_px)});
    }
    std::printf("place %s: %zu stars, worst round trip %.2g px, worst direction %.2g arcsec\n",
                to_string(truth.place), truth.stars.size(), worst_px, worst_arcsec);
    EXPECT_LT(worst_px, 1e-6) << to_string(truth.place);
    EXPECT_LT(worst_arcsec, 1e-6) << to_string(truth.place);
  }
}

// Leveled and north-aligned: the boresight is at the zenith. The zenith's ICRS-axes
// direction is ERFA's CIRS zenith (ObservedPlaces::zenith) rotated back to GCRS axes; the two
// agree to rounding (both are pure geometry, no aberration, polar motion zero).
TEST(SkyScene, LeveledNorthAlignedBaseLooksAtTheZenith) {
  const SceneTruth truth =
      compute_scene(seed_like_sensor(), {seed_zenith(), {}, {}, 1}, synthetic_stars());
  const auto t = astro::time_scales_from_utc(seed_utc(), 0.1, "test");
  const astro::ObservedPlaces observed(t, seed_site(), astro::Weather{});
  double rc2i[3][3];
  eraC2i06a(t.tt.jd1, t.tt.jd2, rc2i);
  Eigen::Matrix3d cirs_from_gcrs;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) cirs_from_gcrs(i, j) = rc2i[i][j];
  const Eigen::Vector3d zenith_gcrs =
      cirs_from_gcrs.transpose() *
      astro::unit_vector(observed.zenith(astro::ApparentConvention::kCioBased));
  const Eigen::Vector3d boresight = truth.base_from_icrs.transpose() * Eigen::Vector3d(0, 0, -1);
  EXPECT_LT(rad_to_arcsec(frames::angle_between_rad(boresight, zenith_gcrs)), 1e-6);
  // Roll: base +x is north, so the position angle of north... is 0 on the sky of date; in
  // ICRS axes precession since J2000 (13.95 yr x 20"/yr x sin RA) turns it by < 0.1 deg.
  EXPECT_LT(std::fabs(std::remainder(truth.pointing.roll_rad, kTwoPi)), deg_to_rad(0.1));
}

// Refraction from the weather is in the observed places: with the base pitched so that the
// boresight is 30 deg from the zenith, turning the air on (1013 hPa, 5 C) lifts the stars by
// R = A tan z, A ~ 60" (the classic refraction constant at 5 C: 58.3" x (283/278); Meeus,
// Astronomical Algorithms ch. 16), i.e. about 35" = 5 px on the seed sensor, towards the zenith.
TEST(SkyScene, RefractionLiftsStarsTowardsTheZenith) {
  const SensorDescription sensor = seed_like_sensor();
  const frames::BaseAngles tilted{0.0, deg_to_rad(30.0), 0.0};  // nose up: boresight to the south
  SceneSpec with_air{seed_zenith(tilted), {}, {}, 1};
  SceneSpec no_air = with_air;
  std::get<SitePointing>(no_air.pointing).weather.pressure_hpa = 0.0;
  const SceneTruth a = compute_scene(sensor, with_air, synthetic_stars());
  const SceneTruth b = compute_scene(sensor, no_air, synthetic_stars());
  std::map<std::uint32_t, const TruthStar*> in_b;
  for (const TruthStar& t : b.stars) in_b[t.id] = &t;
  double sum_lift_arcsec = 0.0;
  int n = 0;
  for (const TruthStar& t : a.stars) {
    if (!in_b.count(t.id)) continue;
    const TruthStar& u = *in_b[t.id];
    // Lift = decrease of the zenith distance; expected A tan z with z the vacuum value.
    const double lift_arcsec = rad_to_arcsec(u.zenith_distance_rad - t.zenith_distance_rad);
    const double expected = 60.0 * std::tan(u.zenith_distance_rad);
    EXPECT_NEAR(lift_arcsec, expected, 0.1 * expected) << "star " << t.id;
    sum_lift_arcsec += lift_arcsec;
    ++n;
  }
  ASSERT_GT(n, 50);
  std::printf("refraction at z = 30 deg: mean lift %.2f\" over %d stars\n", sum_lift_arcsec / n, n);
}

// The camera's optical axis images at the principal point, and its +x axis along pixel +x.
TEST(SkyScene, CameraAttitudeIncludesTheInstallationRotation) {
  const SensorDescription sensor = seed_like_sensor();
  const SceneTruth truth = compute_scene(sensor, every_pointing_mode()[1], synthetic_stars());
  const Eigen::Matrix3d c = camera_from_icrs(truth);
  const calib::SensorModel model = truth.model();
  const auto to_pixel = [&](const Eigen::Vector3d& camera_direction) {
    return model.base_direction_to_pixel(truth.base_from_icrs * c.transpose() * camera_direction)
        .value();
  };
  const auto axis = to_pixel(Eigen::Vector3d(0.0, 0.0, 1.0));
  EXPECT_NEAR(axis.x_px, sensor.true_model_params[2], 1e-9);  // cx_px
  EXPECT_NEAR(axis.y_px, sensor.true_model_params[3], 1e-9);  // cy_px
  // A direction 0.005 rad along camera +x lands on the row of the principal point (the
  // distortion is radial about it, the tangential terms move it by < 1e-3 px).
  const auto along_x = to_pixel(Eigen::Vector3d(0.005, 0.0, 1.0).normalized());
  EXPECT_GT(along_x.x_px, axis.x_px + 100.0);
  EXPECT_NEAR(along_x.y_px, axis.y_px, 1e-3);
}

// A head bolted off the zenith (boresight 45 deg up, towards starboard = east on a leveled,
// north-aligned base, turned 20 deg about its boresight) sees the sky where its mounting
// points: every star it images is within the field's half diagonal (1.5 deg for the seed's
// 2 deg field) of azimuth 90 deg, elevation 45 deg (observed places, refraction included);
// each star's pixel maps back through the model and the mounting onto its base direction; the
// optical axis of camera_from_icrs still images at the principal point.
TEST(SkyScene, AMountedHeadLooksWhereItsMountingPoints) {
  SensorDescription sensor = seed_like_sensor();
  sensor.base_from_head =
      frames::base_from_head_of({deg_to_rad(45.0), deg_to_rad(90.0), deg_to_rad(20.0)}, "test");
  const SceneTruth truth = compute_scene(sensor, {seed_zenith(), {}, {}, 1}, synthetic_stars());
  const calib::SensorModel model = truth.model();
  int on_detector = 0;
  for (const TruthStar& t : truth.stars) {
    if (!t.on_detector) continue;
    ++on_detector;
    const double elevation_deg = 90.0 - rad_to_deg(t.zenith_distance_rad);
    const Eigen::Vector3d star = astro::unit_vector({t.azimuth_rad, deg_to_rad(elevation_deg)});
    const Eigen::Vector3d axis = astro::unit_vector({deg_to_rad(90.0), deg_to_rad(45.0)});
    EXPECT_LT(rad_to_deg(frames::angle_between_rad(star, axis)), 1.5) << "star " << t.id;
    const auto head = model.pixel_to_base_direction({t.x_px, t.y_px});
    ASSERT_TRUE(head);
    EXPECT_LT(
        rad_to_arcsec(frames::angle_between_rad(sensor.base_from_head * *head, t.base_direction)),
        1e-6);
  }
  EXPECT_GT(on_detector, 20);
  const Eigen::Matrix3d c = camera_from_icrs(truth);
  const auto axis_pixel =
      model
          .base_direction_to_pixel(sensor.base_from_head.transpose() * truth.base_from_icrs *
                                   c.transpose() * Eigen::Vector3d(0.0, 0.0, 1.0))
          .value();
  EXPECT_NEAR(axis_pixel.x_px, sensor.true_model_params[2], 1e-9);
  EXPECT_NEAR(axis_pixel.y_px, sensor.true_model_params[3], 1e-9);
}

TEST(SkyScene, DeterministicWithASeedAndDifferentWithAnother) {
  const SensorDescription sensor = seed_like_sensor();
  SceneSpec spec = every_pointing_mode()[1];
  spec.extras.false_stars = 2;
  spec.extras.missing_fraction = 0.1;
  spec.extras.cosmic_rays = 3;
  spec.seed = 42;
  const SceneTruth a = compute_scene(sensor, spec, synthetic_stars());
  const SceneTruth b = compute_scene(sensor, spec, synthetic_stars());
  ASSERT_EQ(a.stars.size(), b.stars.size());
  for (std::size_t i = 0; i < a.stars.size(); ++i) {
    EXPECT_EQ(a.stars[i].x_px, b.stars[i].x_px);
    EXPECT_EQ(a.stars[i].rendered, b.stars[i].rendered);
  }
  const cv::Mat fa = startrack::image::to_mat(render_scene(sensor, a)),
                fb = startrack::image::to_mat(render_scene(sensor, b));
  EXPECT_EQ(cv::norm(fa, fb, cv::NORM_INF), 0.0);
  spec.seed = 43;
  const SceneTruth c = compute_scene(sensor, spec, synthetic_stars());
  EXPECT_NE(a.false_objects[0].x_px, c.false_objects[0].x_px);
}

TEST(SkyScene, MissingStarsAndFalseObjectsAreInTheTruth) {
  const SensorDescription sensor = seed_like_sensor();
  SceneSpec spec = every_pointing_mode()[0];
  spec.extras.false_stars = 2;
  spec.extras.planet = true;
  spec.extras.streaks = 1;
  spec.extras.missing_fraction = 0.3;
  const SceneTruth truth = compute_scene(sensor, spec, synthetic_stars(200.0));
  std::size_t missing = 0;
  for (const TruthStar& t : truth.stars) missing += t.rendered ? 0 : 1;
  const double n = static_cast<double>(truth.stars.size());
  // Binomial(n, 0.3): within 5 sigma.
  EXPECT_NEAR(static_cast<double>(missing), 0.3 * n, 5.0 * std::sqrt(0.21 * n));
  ASSERT_EQ(truth.false_objects.size(), 4u);
  EXPECT_EQ(truth.false_objects[2].kind, "planet");
  EXPECT_EQ(point_sources(truth).size(), truth.stars.size() - missing + 3);
  EXPECT_EQ(exposure_spec(truth).streaks.size(), 1u);
  // Missing fraction 1: nothing rendered but false objects.
  spec.extras.missing_fraction = 1.0;
  EXPECT_EQ(point_sources(compute_scene(sensor, spec, synthetic_stars())).size(), 3u);
}

// Flux follows the zero point: V = 10 gives zp * 1e-4 * exposure electrons.
TEST(SkyScene, FluxFollowsMagnitudeAndExposure) {
  const SensorDescription sensor = seed_like_sensor();
  const SceneTruth truth = compute_scene(sensor, every_pointing_mode()[0], synthetic_stars());
  for (const TruthStar& t : truth.stars) {
    EXPECT_NEAR(t.flux_e, 1.5e7 * std::pow(10.0, -0.4 * t.vmag) * 0.2, 1e-9 * t.flux_e);
  }
}

TEST(SkyScene, RejectsBadExtras) {
  const SensorDescription sensor = seed_like_sensor();
  SceneSpec spec = every_pointing_mode()[0];
  spec.extras.missing_fraction = 1.5;
  EXPECT_THROW(compute_scene(sensor, spec, synthetic_stars()), InputError);
  spec.extras.missing_fraction = 0.0;
  spec.extras.false_stars = -1;
  EXPECT_THROW(compute_scene(sensor, spec, synthetic_stars()), InputError);
  spec.extras.false_stars = 0;
  spec.exposure_s = -1.0;
  EXPECT_THROW(compute_scene(sensor, spec, synthetic_stars()), InputError);
  SensorDescription bad = sensor;
  bad.optics.zero_point_e_per_s = std::nan("");
  EXPECT_THROW(compute_scene(bad, every_pointing_mode()[0], synthetic_stars()), InputError);
}

// The quick-look WCS reproduces the true positions to a few px over a 2 deg field (it is the
// linearised true model; the distortion at the corners is the difference).
TEST(SkyScene, LinearWcsPointsNearTheTruth) {
  const SceneTruth truth =
      compute_scene(seed_like_sensor(), every_pointing_mode()[0], synthetic_stars());
  const LinearWcs& w = truth.wcs;
  const astro::RaDec centre{deg_to_rad(w.crval1_deg), deg_to_rad(w.crval2_deg)};
  const double det = w.cd1_1 * w.cd2_2 - w.cd1_2 * w.cd2_1;
  for (const TruthStar& t : truth.stars) {
    if (!t.on_detector) continue;
    const auto xy = astro::gnomonic_project({t.ra_rad, t.dec_rad}, centre);
    ASSERT_TRUE(xy.has_value());
    const double xi = rad_to_deg(xy->xi), eta = rad_to_deg(xy->eta);
    const double dx = (w.cd2_2 * xi - w.cd1_2 * eta) / det;
    const double dy = (-w.cd2_1 * xi + w.cd1_1 * eta) / det;
    // Radial distortion k1 = 0.35 at r = 0.0247 (corner): 0.35 r^3 f ~ 6 px.
    EXPECT_NEAR(dx + w.crpix1 - 1.0, t.x_px, 8.0);
    EXPECT_NEAR(dy + w.crpix2 - 1.0, t.y_px, 8.0);
  }
}

}  // namespace
}  // namespace startrack::sim
