#pragma once
// One head's solved frame (FrameSolver, through the head's own sensor model) as the input of
// the multi-head fusion (core/attitude/fusion.hpp): its matched stars' head-frame directions
// and reference directions, each star's sigma (its centroid sigma over the focal length the
// directions went through, as FrameSolver weighted it), the head's installation on the base
// and the frame's mid-exposure. A frame without an attitude becomes an unavailable head
// (its status and reason), so the fusion reports it and goes on with the others.

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "core/attitude/fusion.hpp"
#include "core/solve/frame_solver.hpp"

namespace startrack::solve {

// `solution` is the head's FrameSolution and `base_from_head` the rotation from the frame of
// its matched stars' measured_unit into the base: the head's installation when the solver
// ran with the identity SolverOptions::base_from_head (its base_from_icrs is then
// head_from_icrs), the identity when the solver already turned the stars into the base
// frame by the mounting (the daemon). `installation_covariance_rad2`: that rotation's
// uncertainty (base frame, rad^2).
attitude::HeadObservation head_observation_of(
    const FrameSolution& solution, std::string head, const Eigen::Matrix3d& base_from_head,
    std::int64_t utc_mid_exposure_ns,
    const Eigen::Matrix3d& installation_covariance_rad2 = Eigen::Matrix3d::Zero());

}  // namespace startrack::solve
