#pragma once
// The frame solver's settings in user units, and the ONE table of their names, ranges,
// defaults and help that `startrack solve` (flags) and startrackd (`solver.*` keys) both
// read: one validate(), one to_options(). Adding a setting = one field + one table row.
//
// One range per setting (the table in solver_settings.cpp): where the CLI and the daemon
// used to disagree the wider range was kept when the solver supports it, so no value either
// accepted before is refused now (match radius: (0, 100] px, the daemon's; fov: [0, 120) deg,
// the daemon's), and the narrower one where the solver itself refuses the rest
// (degraded_residual_ratio > 1, FrameSolver's own check) or where a bound on time needs a
// bound (max_verifications <= 100000, the daemon's).

#include <span>
#include <string>
#include <string_view>

#include "core/solve/frame_solver.hpp"

namespace startrack::solve {

struct SolverSettings {
  double fov_deg = 0.0;             // FOV estimate across the larger dimension; 0 = unknown/model's
  double fov_tolerance = 0.1;       // relative tolerance of the FOV estimate
  double match_radius_px = 3.0;     // largest star-to-prediction distance, px
  double false_match_bound = 1e-9;  // accept an identification only below this probability
  int max_stars = 60;               // brightest point sources used
  double min_snr = 5.0;             // detections below this signal-to-noise ratio are dropped
  double max_fwhm_ratio = 2.5;      // detections wider than this times the median are dropped
  // Detections the PSF fits better than one hot pixel by less than this chi-square are
  // dropped (core/image/sharpness.hpp); -1000 = no shape test.
  double min_psf_chi2 = 0.0;
  int pattern_stars = 12;          // brightest image stars combined into patterns
  int max_verifications = 300;     // bound on verifications per frame (bounded time)
  double centroid_sigma_px = 0.0;  // centroid noise per axis, px; 0 = the extractor's estimate
  // Detector gain, e-/ADU, for the extractor's photon-noise centroid errors; 0 = unknown (the
  // errors then omit the stars' own photon noise and the solver leans on its variance factor).
  double gain_e_per_adu = 0.0;
  // DEGRADED when the residual RMS exceeds the stated noise by this factor.
  double degraded_residual_ratio = 3.0;
};

// One row of the table. Exactly one of `real` and `whole` is set.
struct SolverSettingSpec {
  const char* key;        // YAML key under `solver.` (the daemon), e.g. "match_radius_px"
  const char* flag;       // `startrack solve` flag, e.g. "--match-radius"
  const char* what;       // for messages, e.g. "match radius"
  double lo, hi;          // the range
  bool lo_open, hi_open;  // (lo or [lo, hi) or hi]
  const char* unit;       // "px", "deg", "" ...
  const char* help;       // one line for --help and docs/operations.md
  double SolverSettings::*real = nullptr;
  int SolverSettings::*whole = nullptr;

  bool integer() const { return whole != nullptr; }
  double get(const SolverSettings& s) const;
  void set(SolverSettings& s, double value) const;  // an integer row truncates: check() first
  std::string range_text() const;                   // "(0, 100] px", "4..40"
};

std::span<const SolverSettingSpec> solver_setting_specs();
// The row of a YAML key; nullptr when there is none.
const SolverSettingSpec* find_solver_setting(std::string_view key);

// Throws InputError "<what> <value> (from <source>) is outside <range>" (or "is not an
// integer") when `value` does not fit `spec`.
void check(const SolverSettingSpec& spec, double value, std::string_view source);

// Checks every field; `source_of(spec)` names where it came from (the flag, or the key path
// with file and line).
template <typename SourceOf>
void validate(const SolverSettings& settings, const SourceOf& source_of) {
  for (const SolverSettingSpec& spec : solver_setting_specs()) {
    check(spec, spec.get(settings), source_of(spec));
  }
}

// The solver's options (validate() first). `tracking`: try tracking from the prior first.
SolverOptions to_options(const SolverSettings& settings, bool tracking);

}  // namespace startrack::solve
