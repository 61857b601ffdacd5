// Unit tests of the solved-frame -> calibration-frame conversion (core/solve/calibration_frames):
// the references are computed with the frame's own conditions (time scales, polar motion,
// site, weather), nothing recomputed; with_dut1 replaces UT1 - UTC only.
#include <gtest/gtest.h>

#include <cmath>

#include "core/astro/places.hpp"
#include "core/attitude/frames.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/solve/calibration_frames.hpp"

namespace startrack::solve {
namespace {

const astro::TwoPartJd kUtc = astro::utc_from_calendar(2026, 12, 13, 20, 0, 0.0, "test");

// One star near the zenith of a site at 38.5 N.
MatchedFrame frame_with(const astro::EarthOrientation& eop) {
  MatchedFrame f;
  f.name = "test frame";
  f.conditions.time = astro::time_scales_from_utc(kUtc, eop.dut1_s, "test");
  f.conditions.eop = eop;
  f.conditions.site = astro::make_site_deg(121.394444, 38.522222, 50.0, "test");
  f.conditions.weather = astro::Weather{1013.0, 5.0, 0.5, 0.55};
  SolvedStar s;
  s.catalog_id = 7;
  s.ra_rad = deg_to_rad(144.0);  // near the local sidereal time (9.6 h): high up
  s.dec_rad = deg_to_rad(38.0);
  s.sigma_px = 0.1;
  f.stars.push_back(s);
  return f;
}

double angle_arcsec(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return rad_to_arcsec(std::atan2(a.cross(b).norm(), a.dot(b)));
}

TEST(CalibrationFrames, LeadingReferencesUseTheFramesOwnEarthOrientation) {
  const astro::EarthOrientation eop{0.8, arcsec_to_rad(0.4), arcsec_to_rad(-0.3)};
  const MatchedFrame m = frame_with(eop);
  const calib::CalibrationFrame f = leading_calibration_frame(m);
  ASSERT_EQ(f.stars.size(), 1u);
  EXPECT_EQ(f.dut1_s, 0.8);
  ASSERT_TRUE(f.weather.has_value());
  EXPECT_EQ(f.weather->pressure_hpa, 1013.0);
  // The same place as ObservedPlaces with the frame's time scales, site, weather and polar motion.
  astro::CatalogAstrometry a;
  a.ra_rad = m.stars[0].ra_rad;
  a.dec_rad = m.stars[0].dec_rad;
  const astro::ObservedPlaces places(*m.conditions.time, *m.conditions.site, *m.conditions.weather,
                                     eop, "test");
  EXPECT_LT(angle_arcsec(f.stars[0].reference_unit, astro::east_north_up(places.observe(a))), 1e-6);
  // Polar motion and UT1 both matter: without them the reference moves by about the Earth
  // rotation error (0.8 s x 15"/s x cos dec ~ 9.5") plus the polar motion (< 0.5").
  const calib::CalibrationFrame no_eop = leading_calibration_frame(frame_with({}));
  const double moved = angle_arcsec(f.stars[0].reference_unit, no_eop.stars[0].reference_unit);
  EXPECT_GT(moved, 5.0);
  EXPECT_LT(moved, 15.0);
  const calib::CalibrationFrame no_pm = leading_calibration_frame(frame_with({0.8, 0.0, 0.0}));
  const double pm = angle_arcsec(f.stars[0].reference_unit, no_pm.stars[0].reference_unit);
  EXPECT_GT(pm, 0.05);
  EXPECT_LT(pm, 0.6);
}

TEST(CalibrationFrames, WithDut1ReplacesUt1AndKeepsThePolarMotion) {
  const MatchedFrame m = frame_with({0.8, arcsec_to_rad(0.4), arcsec_to_rad(-0.3)});
  const FrameConditions c = with_dut1(m.conditions, -0.2, "the request's dut1_s");
  EXPECT_EQ(c.eop.dut1_s, -0.2);
  EXPECT_EQ(c.eop.xp_rad, m.conditions.eop.xp_rad);
  EXPECT_EQ(c.eop.yp_rad, m.conditions.eop.yp_rad);
  EXPECT_EQ(c.time->dut1_s, -0.2);
  EXPECT_EQ(c.time->utc.jd1, m.conditions.time->utc.jd1);
  EXPECT_EQ(c.time->utc.jd2, m.conditions.time->utc.jd2);
  EXPECT_THROW((void)with_dut1(m.conditions, 1.5, "the request's dut1_s"), InputError);
}

TEST(CalibrationFrames, MissingTimeOrSiteIsNamed) {
  MatchedFrame m = frame_with({});
  m.conditions.site.reset();
  try {
    (void)leading_calibration_frame(m);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("test frame"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("site"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW((void)optical_calibration_frame(m));
  m.conditions.time.reset();
  EXPECT_THROW((void)optical_calibration_frame(m), InputError);
}

// The frame's own base attitude (an INS, FrameConditions::base_reference) replaces the
// leveled base, with its rate (a zero rate is an unknown one); a base reference missing for a
// reason (an INS configured, its samples stale) refuses the frame, naming it and the reason.
TEST(CalibrationFrames, LeadingFrameTakesTheFramesOwnBaseAttitude) {
  MatchedFrame m = frame_with({});
  EXPECT_TRUE(leading_calibration_frame(m).ned_from_base->isIdentity(0.0));
  attitude::BaseReference b;
  b.ned_from_base = frames::ned_from_base_of({deg_to_rad(40.0), deg_to_rad(2.0), deg_to_rad(-8.0)});
  b.rate_base_rad_s = Eigen::Vector3d(0.1, -0.02, 0.01);
  b.source = "ins1";
  m.conditions.base_reference = b;
  const calib::CalibrationFrame f = leading_calibration_frame(m);
  EXPECT_TRUE(f.ned_from_base->isApprox(b.ned_from_base, 1e-15));
  ASSERT_TRUE(f.base_rate_rad_s);
  EXPECT_TRUE(f.base_rate_rad_s->isApprox(b.rate_base_rad_s, 1e-15));
  m.conditions.base_reference->rate_base_rad_s.setZero();
  EXPECT_FALSE(leading_calibration_frame(m).base_rate_rad_s);
  m.conditions.base_reference.reset();
  m.conditions.base_reference_missing_reason = "stale: the newest sample is 3.2 s old";
  try {
    (void)leading_calibration_frame(m);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("test frame"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("3.2 s old"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace startrack::solve
