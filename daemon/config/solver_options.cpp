#include "daemon/config/solver_options.hpp"

#include "core/common/units.hpp"

namespace startrack::daemon {

solve::SolverOptions solver_options(const Settings& settings) {
  const SolverSettings& s = settings.solver;
  solve::SolverOptions o;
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
  o.tracking = settings.pipeline.tracking;
  o.centroid_sigma_px = s.centroid_sigma_px;
  o.extract.gain_e_per_adu = s.gain_e_per_adu;
  o.degraded_residual_ratio = s.degraded_residual_ratio;
  return o;
}

}  // namespace startrack::daemon
