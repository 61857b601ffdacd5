#include "core/attitude/base_comparison.hpp"

#include <cmath>

#include <Eigen/Geometry>

#include "core/common/units.hpp"

namespace startrack::attitude {
namespace {

double wrap_pi(double angle_rad) {
  return std::remainder(angle_rad, kTwoPi);
}

Eigen::Vector3d angles_of(const Eigen::Matrix3d& ned_from_base) {
  const frames::BaseAngles a = frames::base_angles_of(ned_from_base);
  return {a.yaw_rad, a.pitch_rad, a.roll_rad};
}

Eigen::Vector3d wrapped(const Eigen::Vector3d& d) {
  return {wrap_pi(d.x()), wrap_pi(d.y()), wrap_pi(d.z())};
}

}  // namespace

Eigen::Matrix3d base_angles_covariance_rad2(const Eigen::Matrix3d& base_from_ned,
                                            const Eigen::Matrix3d& covariance_rad2) {
  const Eigen::Vector3d a0 = angles_of(base_from_ned.transpose());
  constexpr double kStep = 1e-6;
  Eigen::Matrix3d jacobian;
  for (int k = 0; k < 3; ++k) {
    // base_from_ned_perturbed = exp(-[step e_k x]) base_from_ned (wahba.hpp's dtheta).
    const Eigen::Matrix3d perturbed =
        Eigen::AngleAxisd(-kStep, Eigen::Vector3d::Unit(k)).toRotationMatrix() * base_from_ned;
    jacobian.col(k) = wrapped(angles_of(perturbed.transpose()) - a0) / kStep;
  }
  return jacobian * covariance_rad2 * jacobian.transpose();
}

StarMinusBase star_minus_base(const frames::LocalLevelAttitude& star, const BaseReference& base) {
  StarMinusBase d;
  d.yaw_pitch_roll_rad =
      wrapped(angles_of(star.base_from_ned.transpose()) - angles_of(base.ned_from_base));
  // The INS's dtheta is in its own base frame; turned into the stars' (they differ by d).
  const Eigen::Matrix3d c_base =
      frames::covariance_in_frame(star.base_from_ned * base.ned_from_base, base.covariance_rad2);
  const Eigen::Matrix3d c =
      base_angles_covariance_rad2(star.base_from_ned, star.covariance_rad2 + c_base);
  d.sigma_rad = c.diagonal().cwiseMax(0.0).cwiseSqrt();
  return d;
}

}  // namespace startrack::attitude
