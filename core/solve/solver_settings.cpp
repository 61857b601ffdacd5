#include "core/solve/solver_settings.hpp"

#include <array>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::solve {

namespace {

using S = SolverSettings;

// The one table (ranges: see the header comment). Defaults are SolverSettings{}'s.
const std::array<SolverSettingSpec, 13> kSpecs{{
    {"fov_deg", "--fov", "field of view", 0.0, 120.0, false, true, "deg",
     "field-of-view estimate across the larger image dimension (0 = unknown: the sensor "
     "model's when there is one)",
     &S::fov_deg, nullptr},
    {"fov_tolerance", "--fov-tolerance", "field-of-view tolerance", 0.0, 1.0, true, true, "",
     "relative tolerance of the field-of-view estimate", &S::fov_tolerance, nullptr},
    {"match_radius_px", "--match-radius", "match radius", 0.0, 100.0, true, false, "px",
     "largest star-to-prediction distance", &S::match_radius_px, nullptr},
    {"false_match_bound", "--false-match-bound", "false-match bound", 0.0, 1.0, true, true, "",
     "accept an identification only below this false-match probability", &S::false_match_bound,
     nullptr},
    {"max_stars", "--max-stars", "max stars", 4.0, 1000.0, false, false, "",
     "brightest extracted point sources used", nullptr, &S::max_stars},
    {"min_snr", "--min-snr", "minimum SNR", 0.0, 1000.0, false, false, "",
     "drop detections below this signal-to-noise ratio", &S::min_snr, nullptr},
    {"max_fwhm_ratio", "--max-fwhm-ratio", "max FWHM ratio", 1.0, 100.0, false, false, "",
     "drop detections wider than this times the median FWHM (not point sources)",
     &S::max_fwhm_ratio, nullptr},
    {"min_psf_chi2", "--min-psf-chi2", "minimum PSF chi-square", -1000.0, 1000.0, false, false, "",
     "drop detections the PSF fits better than a single hot pixel by less than this "
     "chi-square (hot pixels, spikes: < 0; -1000 = no shape test)",
     &S::min_psf_chi2, nullptr},
    {"pattern_stars", "--pattern-stars", "pattern stars", 4.0, 40.0, false, false, "",
     "brightest image stars combined into 4-star patterns", nullptr, &S::pattern_stars},
    {"max_verifications", "--max-verifications", "max verifications", 1.0, 100000.0, false, false,
     "", "bound on full verifications per frame (bounds the time of an unsolvable frame)", nullptr,
     &S::max_verifications},
    {"centroid_sigma_px", "--centroid-sigma", "centroid sigma", 0.0, 10.0, false, false, "px",
     "centroid noise per axis (0 = the extractor's estimate)", &S::centroid_sigma_px, nullptr},
    {"gain_e_per_adu", "--gain", "gain", 0.0, 1000.0, false, false, "e-/ADU",
     "detector gain: centroid errors with the stars' photon noise (0 = unknown)",
     &S::gain_e_per_adu, nullptr},
    {"degraded_residual_ratio", "--degraded-residual-ratio", "degraded residual ratio", 1.0, 1000.0,
     true, false, "",
     "status degraded when the residual RMS exceeds the centroid noise by this factor",
     &S::degraded_residual_ratio, nullptr},
}};

std::string number_text(double value) {
  std::ostringstream out;
  out << std::setprecision(12) << value;
  return out.str();
}

}  // namespace

double SolverSettingSpec::get(const SolverSettings& s) const {
  return real != nullptr ? s.*real : static_cast<double>(s.*whole);
}

void SolverSettingSpec::set(SolverSettings& s, double value) const {
  if (real != nullptr) {
    s.*real = value;
  } else {
    s.*whole = static_cast<int>(value);
  }
}

std::string SolverSettingSpec::range_text() const {
  std::string text = integer() ? number_text(lo) + ".." + number_text(hi)
                               : std::string(lo_open ? "(" : "[") + number_text(lo) + ", " +
                                     number_text(hi) + (hi_open ? ")" : "]");
  if (unit[0] != '\0') text += std::string(" ") + unit;
  return text;
}

std::span<const SolverSettingSpec> solver_setting_specs() {
  return kSpecs;
}

const SolverSettingSpec* find_solver_setting(std::string_view key) {
  for (const SolverSettingSpec& spec : kSpecs) {
    if (key == spec.key) return &spec;
  }
  return nullptr;
}

void check(const SolverSettingSpec& spec, double value, std::string_view source) {
  if (spec.integer() && !(std::isfinite(value) && value == std::round(value))) {
    throw_bad_value(spec.what, number_text(value), source, "is not an integer");
  }
  const bool above_lo = spec.lo_open ? value > spec.lo : value >= spec.lo;
  const bool below_hi = spec.hi_open ? value < spec.hi : value <= spec.hi;
  if (!(above_lo && below_hi)) {
    throw_bad_value(spec.what, number_text(value), source, "is outside " + spec.range_text());
  }
}

SolverOptions to_options(const SolverSettings& s, bool tracking) {
  SolverOptions o;
  o.identify.fov_estimate_rad = deg_to_rad(s.fov_deg);
  o.identify.fov_tolerance = s.fov_tolerance;
  o.identify.match_radius_px = s.match_radius_px;
  o.identify.false_match_bound = s.false_match_bound;
  o.identify.pattern_image_stars = s.pattern_stars;
  o.identify.max_verifications = s.max_verifications;
  o.track.match_radius_px = s.match_radius_px;
  o.track.false_match_bound = s.false_match_bound;
  o.points.max_stars = s.max_stars;
  o.points.min_snr = s.min_snr;
  o.points.max_fwhm_ratio = s.max_fwhm_ratio;
  o.points.min_psf_chi2 =
      s.min_psf_chi2 <= -1000.0 ? -std::numeric_limits<double>::infinity() : s.min_psf_chi2;
  o.centroid_sigma_px = s.centroid_sigma_px;
  o.extract.gain_e_per_adu = s.gain_e_per_adu;
  o.degraded_residual_ratio = s.degraded_residual_ratio;
  o.tracking = tracking;
  return o;
}

}  // namespace startrack::solve
