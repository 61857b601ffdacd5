#pragma once
// Observation metadata from FITS header keywords: the time, the site, the weather and DUT1
// of a frame, for `startrack calibrate` (and `startrack solve`) on FITS files. Command-line
// options override keywords (resolve_observation).
//
// Keywords read (absent = not known; present but malformed = InputError naming the file, the
// keyword and its value):
//   DATE-AVG         UTC of mid-exposure, ISO 8601 (FITS: no zone letter; "Z" accepted)
//   DATE-OBS         UTC of the START of the exposure (the FITS standard's convention),
//                    ISO 8601; without DATE-AVG the mid-exposure time is DATE-OBS + EXPTIME/2
//                    (DATE-OBS alone when there is no EXPTIME/EXPOSURE). When both DATE-AVG
//                    and DATE-OBS + EXPTIME/2 are there they must agree within 1 s.
//   EXPTIME          exposure, s (EXPOSURE accepted when EXPTIME is absent)
//   TIMESYS          must be UTC when present (the only time scale accepted)
//   DUT1             UT1 - UTC, s (|DUT1| <= 0.9 s)
//   OBSGEO-B/-L/-H   geodetic latitude (deg), east longitude (deg), height above the WGS84
//                    ellipsoid (m): what `startrack simulate` writes
//   SITELAT/SITELONG latitude and EAST longitude, deg as a number or sexagesimal text
//                    ("+38 31 20", "121:23:40"); SITEELEV height, m (MaxIm DL / ASCOM usage)
//                    Both sets present: they must agree within 2" (and 10 m), else an error
//                    naming both.
//   PRESSURE         air pressure, hPa
//   TEMPERAT         air temperature, deg C
//   RELHUM           relative humidity as a FRACTION 0..1 (what `startrack simulate` writes)
//   HUMIDITY         relative humidity in PERCENT 0..100 (ASCOM usage); RELHUM wins if both
//   WAVELENG         effective wavelength, um
//   BASEYAW/BASEPIT/BASEROL  the base's attitude to local NED at mid-exposure, deg
//                    (frames::BaseAngles: yaw = heading N through E, pitch bow up, roll
//                    starboard down; ned_from_base = Rz(yaw) Ry(pitch) Rx(roll)): a camera
//                    on a ship that records its INS writes them, and `startrack simulate`
//                    writes its truth; all three or none. Leading calibration takes them as
//                    the frame's base attitude unless --base-attitude gives an INS file.
// OBSGEO-X/Y/Z (geocentric cartesian) are not read.

#include <optional>
#include <string>

#include "adapters/fits/image_io.hpp"
#include "core/astro/site.hpp"
#include "core/astro/time_scales.hpp"
#include "core/attitude/frames.hpp"

namespace startrack::adapters {

struct ObservationKeywords {
  std::optional<astro::TwoPartJd> utc_mid;  // mid-exposure UTC (quasi-JD)
  std::string time_source;                  // e.g. "DATE-AVG", "DATE-OBS + EXPTIME/2"
  std::optional<double> exposure_s;
  std::optional<double> dut1_s;
  std::optional<astro::Site> site;
  std::string site_source;  // "OBSGEO-B/-L/-H" or "SITELAT/SITELONG/SITEELEV"
  std::optional<double> pressure_hpa;
  std::optional<double> temperature_c;
  std::optional<double> relative_humidity;  // 0..1
  std::optional<double> wavelength_um;
  std::optional<frames::BaseAngles> base_angles;  // BASEYAW/BASEPIT/BASEROL
};

// Reads the keywords above from a loaded image's header (nothing for non-FITS images).
// `file` names the image in messages. Throws InputError for a malformed or impossible value
// ("FILE: keyword DATE-OBS = 'xyz': not an ISO 8601 UTC time"), TIMESYS other than UTC,
// inconsistent DATE-AVG and DATE-OBS, and conflicting site keywords.
ObservationKeywords read_observation_keywords(const LoadedImage& image, const std::string& file);

// What the user gave on the command line; each given value replaces the keyword's.
struct ObservationOverrides {
  std::optional<astro::TwoPartJd> utc_mid;
  std::optional<astro::Site> site;
  std::optional<double> dut1_s;
  std::optional<double> pressure_hpa;
  std::optional<double> temperature_c;
  std::optional<double> relative_humidity;  // 0..1
  std::optional<double> wavelength_um;
};

// The conditions of one frame, each value with where it came from.
struct Observation {
  std::optional<astro::TimeScales> time;  // mid-exposure
  std::string time_source;                // "--time", "DATE-AVG", ... ("" when unknown)
  std::optional<astro::Site> site;
  std::string site_source;
  double dut1_s = 0.0;
  std::string dut1_source;  // "--dut1", "DUT1", or "default 0"
  // Weather: each field from the override, else the keyword, else astro::Weather's default;
  // pressure_known false = no PRESSURE anywhere (pressure 0: refraction off).
  astro::Weather weather{};
  bool pressure_known = false;
  std::string weather_source;  // e.g. "PRESSURE, TEMPERAT, RELHUM" or "--pressure, ..."
};

// Overrides first, then keywords. Validates the weather (astro::validate_weather) and DUT1,
// naming `file` and the source of each value.
Observation resolve_observation(const ObservationKeywords& keywords,
                                const ObservationOverrides& overrides, const std::string& file);

}  // namespace startrack::adapters
