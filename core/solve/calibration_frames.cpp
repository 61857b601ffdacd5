#include "core/solve/calibration_frames.hpp"

#include "core/astro/places.hpp"
#include "core/astro/sidereal.hpp"
#include "core/attitude/apparent_directions.hpp"

namespace startrack::solve {

namespace {

astro::CatalogAstrometry astrometry_of(const SolvedStar& s) {
  astro::CatalogAstrometry a;
  a.ra_rad = s.ra_rad;
  a.dec_rad = s.dec_rad;
  a.pm_ra_rad_per_yr = s.pm_ra_rad_per_yr;
  a.pm_dec_rad_per_yr = s.pm_dec_rad_per_yr;
  a.parallax_arcsec = s.parallax_arcsec;
  return a;
}

calib::MatchedStar matched_of(const SolvedStar& s, const Eigen::Vector3d& reference) {
  calib::MatchedStar m;
  m.catalog_id = s.catalog_id;
  m.vmag = s.vmag;
  m.x_px = s.x_px;
  m.y_px = s.y_px;
  m.sigma_px = s.sigma_px;
  m.reference_unit = reference;
  return m;
}

}  // namespace

calib::CalibrationFrame leading_calibration_frame(const MatchedFrame& frame,
                                                  const astro::Site& site,
                                                  const astro::Weather& weather, double dut1_s,
                                                  const Eigen::Matrix3d& ned_from_base) {
  const astro::TimeScales t =
      astro::time_scales_from_utc(frame.time.utc, dut1_s, "calibration DUT1");
  const astro::ObservedPlaces places(t, site, weather, {}, frame.name);
  calib::CalibrationFrame f;
  f.name = frame.name;
  f.reference_frame = calib::ReferenceFrame::kObservedEnu;
  f.utc = frame.time.utc;
  f.dut1_s = dut1_s;
  f.site = site;
  f.weather = weather;
  f.ned_from_base = ned_from_base;
  f.local_era_rad = astro::earth_rotation_angle_rad(t) + site.longitude_rad;
  f.stars.reserve(frame.stars.size());
  for (const SolvedStar& s : frame.stars) {
    f.stars.push_back(matched_of(s, astro::east_north_up(places.observe(astrometry_of(s)))));
  }
  return f;
}

calib::CalibrationFrame optical_calibration_frame(const MatchedFrame& frame, double dut1_s) {
  const astro::TimeScales t =
      astro::time_scales_from_utc(frame.time.utc, dut1_s, "calibration DUT1");
  const attitude::ApparentDirections apparent(t);
  calib::CalibrationFrame f;
  f.name = frame.name;
  f.reference_frame = calib::ReferenceFrame::kGcrsApparent;
  f.utc = frame.time.utc;
  f.dut1_s = dut1_s;
  f.stars.reserve(frame.stars.size());
  for (const SolvedStar& s : frame.stars) {
    f.stars.push_back(matched_of(s, apparent.apparent(astrometry_of(s))));
  }
  return f;
}

}  // namespace startrack::solve
