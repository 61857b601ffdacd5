#pragma once
// The frame solver's options (core/solve/frame_solver.hpp) from the daemon's settings, so
// that every `solver.*` and `pipeline.tracking` key reaches the solver in one place.

#include "core/solve/frame_solver.hpp"
#include "daemon/config/settings.hpp"

namespace startrack::daemon {

// identify: fov (deg -> rad; 0 = the model's), fov_tolerance, match_radius_px,
// false_match_bound, pattern_stars, max_verifications; track: match_radius_px,
// false_match_bound; points: max_stars, min_snr, max_fwhm_ratio; tracking,
// centroid_sigma_px, degraded_residual_ratio; extract: gain_e_per_adu. Everything else keeps the solver's defaults.
solve::SolverOptions solver_options(const Settings& settings);

}  // namespace startrack::daemon
