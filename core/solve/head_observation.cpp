#include "core/solve/head_observation.hpp"

#include <utility>

namespace startrack::solve {

attitude::HeadObservation head_observation_of(const FrameSolution& solution, std::string head,
                                              const Eigen::Matrix3d& base_from_head,
                                              std::int64_t utc_mid_exposure_ns,
                                              const Eigen::Matrix3d& installation_covariance_rad2) {
  attitude::HeadObservation out;
  out.head = std::move(head);
  out.base_from_head = base_from_head;
  out.installation_covariance_rad2 = installation_covariance_rad2;
  out.utc_mid_exposure_ns = utc_mid_exposure_ns;
  out.apparent_references = solution.true_attitude;
  if (!has_attitude(solution) || !(solution.focal_px > 0.0)) {
    out.unavailable = std::string(to_string(solution.status)) +
                      (solution.reason.empty() ? "" : ": " + solution.reason);
    return out;
  }
  out.stars.reserve(solution.matched.size());
  for (const SolvedStar& s : solution.matched) {
    out.stars.push_back({s.measured_unit, s.reference_unit, s.sigma_px / solution.focal_px});
  }
  return out;
}

}  // namespace startrack::solve
