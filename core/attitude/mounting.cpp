#include "core/attitude/mounting.hpp"

#include <cmath>
#include <sstream>

#include <Eigen/Geometry>

#include "core/common/input_error.hpp"

namespace startrack::frames {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kHalfPi = kPi / 2.0;

double wrap_two_pi(double a) {
  a = std::fmod(a, 2.0 * kPi);
  if (a < 0.0) a += 2.0 * kPi;
  return a >= 2.0 * kPi ? 0.0 : a;
}

Eigen::Matrix3d rz(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).matrix();
}
Eigen::Matrix3d ry(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).matrix();
}

}  // namespace

Eigen::Matrix3d base_from_head_of(const MountingAngles& angles, std::string_view source) {
  const auto check = [&](std::string_view what, double value) {
    if (!std::isfinite(value)) throw_bad_value(what, value, source, "must be a finite angle");
  };
  check("mounting boresight elevation (rad)", angles.boresight_elevation_rad);
  check("mounting boresight azimuth (rad)", angles.boresight_azimuth_rad);
  check("mounting rotation (rad)", angles.rotation_rad);
  if (std::abs(angles.boresight_elevation_rad) > kHalfPi + 1e-12) {
    throw_bad_value("mounting boresight elevation (rad)", angles.boresight_elevation_rad, source,
                    "must be within [-pi/2, pi/2] (-90 to 90 deg)");
  }
  return rz(angles.boresight_azimuth_rad) * ry(angles.boresight_elevation_rad - kHalfPi) *
         rz(angles.rotation_rad);
}

Eigen::Vector3d boresight_in_base(const Eigen::Matrix3d& base_from_head) {
  return -base_from_head.col(2);
}

MountingAngles mounting_angles_of(const Eigen::Matrix3d& base_from_head) {
  const Eigen::Vector3d b = boresight_in_base(base_from_head);
  MountingAngles angles;
  const double horizontal = std::hypot(b.x(), b.y());
  angles.boresight_elevation_rad = std::atan2(-b.z(), horizontal);
  angles.boresight_azimuth_rad = horizontal > 1e-12 ? wrap_two_pi(std::atan2(b.y(), b.x())) : 0.0;
  const Eigen::Matrix3d turn = ry(angles.boresight_elevation_rad - kHalfPi).transpose() *
                               rz(angles.boresight_azimuth_rad).transpose() * base_from_head;
  angles.rotation_rad = wrap_two_pi(std::atan2(turn(1, 0), turn(0, 0)));
  return angles;
}

std::string rotation_defect(const Eigen::Matrix3d& m, double tolerance) {
  if (!m.allFinite()) return "has a non-finite entry";
  const double orthonormal =
      (m.transpose() * m - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double det = m.determinant();
  std::ostringstream message;
  if (det < 0.0) {
    message << "is a reflection, not a rotation: its determinant is " << det
            << " (one axis is flipped)";
  } else if (orthonormal > tolerance || std::abs(det - 1.0) > tolerance) {
    message << "is not a rotation: M^T M differs from the identity by " << orthonormal
            << " and det M = " << det << " (tolerance " << tolerance << ")";
  }
  return message.str();
}

Eigen::Matrix3d checked_rotation(const Eigen::Matrix3d& m, std::string_view source,
                                 double tolerance) {
  const std::string defect = rotation_defect(m, tolerance);
  if (!defect.empty()) throw InputError(std::string(source) + ": the matrix " + defect);
  // Nearest rotation (polar decomposition through the quaternion of the matrix).
  return Eigen::Quaterniond(m).normalized().toRotationMatrix();
}

}  // namespace startrack::frames
