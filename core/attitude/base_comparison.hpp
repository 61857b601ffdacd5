#pragma once
// Star minus INS: the local-level attitude the stars give (frames::LocalLevelAttitude) compared
// with the base reference an INS gives at the same instant (attitude::BaseReference), per
// Euler angle (docs/attitude.md, "Live comparison"). Pure.
//
// The difference is taken per aerospace z-y-x angle of ned_from_base (frames::BaseAngles):
//   d = (yaw_star - yaw_ins, pitch_star - pitch_ins, roll_star - roll_ins), each in (-pi, pi],
// so an INS whose heading reads 0.1 deg too much gives d_yaw = -0.1 deg at any roll and pitch
// (a rotation vector in the base frame would share a heading error between z and y when the
// ship rolls). Its covariance: J (C_star + C_ins) J^T, J the Jacobian of the three angles with
// respect to dtheta (base frame, core/attitude/wahba.hpp's convention) at the stars' attitude,
// the two errors taken as independent (the stars and the INS share no error source).

#include <Eigen/Core>

#include "core/attitude/base_attitude_series.hpp"
#include "core/attitude/frames.hpp"

namespace startrack::attitude {

struct StarMinusBase {
  Eigen::Vector3d yaw_pitch_roll_rad = Eigen::Vector3d::Zero();  // star minus INS, (-pi, pi]
  Eigen::Vector3d sigma_rad = Eigen::Vector3d::Zero();           // 1-sigma of each
};

StarMinusBase star_minus_base(const frames::LocalLevelAttitude& star, const BaseReference& base);

// The covariance (rad^2) of yaw, pitch, roll of `base_from_ned` given the covariance of dtheta
// in the base frame, by a numerical Jacobian (step 1e-6 rad). Near pitch +-90 deg yaw and roll
// are undefined and their variances grow without bound.
Eigen::Matrix3d base_angles_covariance_rad2(const Eigen::Matrix3d& base_from_ned,
                                            const Eigen::Matrix3d& covariance_rad2);

}  // namespace startrack::attitude
