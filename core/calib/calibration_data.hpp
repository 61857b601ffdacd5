#pragma once
// Calibration data: the matched stars of each frame with their reference directions, in an
// EXPLICIT reference frame, and the conditions of the frame (time, site, weather, known
// base attitude). This is what every fit in core/calib consumes, whether the stars came from
// `startrack solve` on real images, from a match/truth JSON file, or from the simulator.
//
// Reference frames (never mixed; every frame of data names its own):
//   kGcrsApparent  geocentric apparent direction at the frame's epoch (proper motion,
//                  parallax, light deflection, annual aberration) in ICRS-parallel (GCRS)
//                  axes: attitude::ApparentDirections. Optical mode: the fit estimates the
//                  base attitude of the frame in these axes.
//   kCirsApparent  CIO-based apparent place (CIRS axes): the same directions rotated by
//                  precession-nutation. Optical mode as well.
//   kObservedEnu   topocentric observed place (diurnal aberration, Earth rotation and, when
//                  the weather has pressure > 0, refraction) as a unit vector in the site's
//                  local east-north-up frame (core/astro ObservedPlaces). Leading mode: with
//                  the known base attitude relative to local NED, base direction =
//                  base_from_ned * ned_from_enu(enu).
// The seed's Table 1 "true" coordinates were J2000 catalog positions, not apparent places
// (/work/shared/docs/catalog-notes.md): kGcrsApparent is what a sensor really sees.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/astro/site.hpp"
#include "core/astro/time_scales.hpp"
#include "core/calib/sensor_model.hpp"

namespace startrack::calib {

enum class ReferenceFrame { kGcrsApparent, kCirsApparent, kObservedEnu };

// "gcrs_apparent", "cirs_apparent", "observed_enu"; and back (throws InputError naming the
// text and `source`).
const char* to_string(ReferenceFrame frame);
ReferenceFrame reference_frame_from_string(const std::string& text, const std::string& source);

// One identified star in one frame.
struct MatchedStar {
  std::uint32_t catalog_id = 0;  // HIP number or the catalog's synthetic id
  double vmag = 0.0;             // V magnitude
  double x_px = 0.0;             // measured centroid, pixel convention of sensor_models.hpp
  double y_px = 0.0;
  double sigma_px = 0.1;  // 1-sigma centroid noise per axis, px (> 0)
  // Unit reference direction in the frame's ReferenceFrame.
  Eigen::Vector3d reference_unit = Eigen::Vector3d::UnitZ();
};

struct CalibrationFrame {
  std::string name;  // where the frame came from (file name, "sim frame 3"), for messages
  ReferenceFrame reference_frame = ReferenceFrame::kGcrsApparent;
  std::optional<astro::TwoPartJd> utc;  // mid-exposure UTC (quasi-JD)
  double dut1_s = 0.0;                  // UT1 - UTC used for the reference directions, s
  std::optional<astro::Site> site;
  std::optional<astro::Weather> weather;  // as used for the reference (pressure 0 = no refraction)
  // Leading mode: the known attitude of the base relative to local NED (ned_from_base).
  std::optional<Eigen::Matrix3d> ned_from_base;
  // Leading mode, with a per-frame base attitude (an INS): the angular rate of the base
  // relative to NED at the frame, rad/s, in base axes (d/dt ned_from_base = ned_from_base
  // [rate]x), for the fit of a constant time offset between the INS clock and the frame
  // times (MultiFrameOptions::estimate_time_offset). nullopt = the base at rest.
  std::optional<Eigen::Vector3d> base_rate_rad_s;
  // Leading mode, with a per-frame base attitude: its error covariance (dtheta about the base
  // axes, rad^2; core/attitude/base_attitude_series.hpp). Given, the fit estimates the frame's
  // attitude from its stars with this prior (MultiFrameOptions, "per-frame base attitudes");
  // nullopt = exact (held).
  std::optional<Eigen::Matrix3d> base_covariance_rad2;
  // Leading mode: local sidereal angle of the site (Earth rotation angle + east longitude),
  // rad, to express observed ENU directions as observed (CIO-based) RA/Dec in reports.
  std::optional<double> local_era_rad;
  std::vector<MatchedStar> stars;
};

// Throws InputError naming the frame and star when a value is unusable: non-finite pixel,
// sigma <= 0, reference not a unit vector (1e-6), a leading-mode frame (kObservedEnu)
// without ned_from_base, or ned_from_base not a rotation.
void validate_frame(const CalibrationFrame& frame);

// Reference direction of `star` in the base frame: for kObservedEnu with the frame's known
// base attitude; for the apparent frames with `base_from_reference` (the frame's attitude).
Eigen::Vector3d base_direction_of(const CalibrationFrame& frame, const MatchedStar& star,
                                  const Eigen::Matrix3d& base_from_reference);

// base_from_reference of a leading-mode frame: base_from_ned * ned_from_enu.
Eigen::Matrix3d base_from_enu(const CalibrationFrame& frame);

// The rotation taking east-north-up vectors into CIO-based equatorial (HA/Dec-like, RA from
// the CIO) axes, for a site at astronomical latitude `latitude_rad` whose meridian has right
// ascension `local_era_rad`: columns = east, north, up in equatorial coordinates. Polar
// motion is ignored (<= 1").
Eigen::Matrix3d equatorial_from_enu(double latitude_rad, double local_era_rad);

}  // namespace startrack::calib
