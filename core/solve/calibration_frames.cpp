#include "core/solve/calibration_frames.hpp"

#include "core/astro/places.hpp"
#include "core/astro/sidereal.hpp"
#include "core/attitude/apparent_directions.hpp"
#include "core/common/input_error.hpp"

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

const astro::TimeScales& time_of(const MatchedFrame& frame) {
  if (!frame.conditions.time) {
    throw InputError(frame.name + ": no time of exposure: not usable for calibration");
  }
  return *frame.conditions.time;
}

}  // namespace

calib::CalibrationFrame leading_calibration_frame(const MatchedFrame& frame,
                                                  const Eigen::Matrix3d& ned_from_base) {
  const astro::TimeScales& t = time_of(frame);
  const FrameConditions& c = frame.conditions;
  if (!c.site) throw InputError(frame.name + ": no site: not usable for a leading calibration");
  const astro::Weather weather = c.weather.value_or(astro::Weather{});
  const astro::ObservedPlaces places(t, *c.site, weather, c.eop, frame.name);
  calib::CalibrationFrame f;
  f.name = frame.name;
  f.reference_frame = calib::ReferenceFrame::kObservedEnu;
  f.utc = t.utc;
  f.dut1_s = t.dut1_s;
  f.site = c.site;
  f.weather = weather;
  f.ned_from_base = ned_from_base;
  if (c.base_reference) {
    // The base's own attitude at this frame (an INS), with its rate for a time-offset fit.
    f.ned_from_base = c.base_reference->ned_from_base;
    // A zero rate is an unknown one (FITS keywords carry none): left out of a time offset.
    if (!c.base_reference->rate_base_rad_s.isZero(0.0)) {
      f.base_rate_rad_s = c.base_reference->rate_base_rad_s;
    }
    // Its stated uncertainty (none = exact: the frame's attitude held).
    if (!c.base_reference->covariance_rad2.isZero(0.0)) {
      f.base_covariance_rad2 = c.base_reference->covariance_rad2;
    }
  } else if (!c.base_reference_missing_reason.empty()) {
    throw InputError(frame.name + ": no base attitude (" + c.base_reference_missing_reason +
                     "): not usable for a leading calibration");
  }
  f.local_era_rad = astro::earth_rotation_angle_rad(t) + c.site->longitude_rad;
  f.stars.reserve(frame.stars.size());
  for (const SolvedStar& s : frame.stars) {
    f.stars.push_back(matched_of(s, astro::east_north_up(places.observe(astrometry_of(s)))));
  }
  return f;
}

calib::CalibrationFrame optical_calibration_frame(const MatchedFrame& frame) {
  const astro::TimeScales& t = time_of(frame);
  const attitude::ApparentDirections apparent(t);
  calib::CalibrationFrame f;
  f.name = frame.name;
  f.reference_frame = calib::ReferenceFrame::kGcrsApparent;
  f.utc = t.utc;
  f.dut1_s = t.dut1_s;
  f.stars.reserve(frame.stars.size());
  for (const SolvedStar& s : frame.stars) {
    f.stars.push_back(matched_of(s, apparent.apparent(astrometry_of(s))));
  }
  return f;
}

FrameConditions with_dut1(FrameConditions conditions, double dut1_s, const std::string& source) {
  if (!conditions.time) throw InputError(source + ": the frame has no time to apply DUT1 to");
  conditions.time = astro::time_scales_from_utc(conditions.time->utc, dut1_s, source);
  conditions.eop.dut1_s = dut1_s;
  return conditions;
}

}  // namespace startrack::solve
