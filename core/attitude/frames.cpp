#include "core/attitude/frames.hpp"

#include <erfa.h>

#include <cmath>
#include <string>

#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::frames {
namespace {

double wrap_two_pi(double angle_rad) {
  double a = std::fmod(angle_rad, kTwoPi);
  if (a < 0.0) a += kTwoPi;
  return a;
}

}  // namespace

Eigen::Matrix3d nominal_base_from_detector() {
  Eigen::Matrix3d r;
  r << 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0;
  return r;
}

Eigen::Matrix3d base_from_icrs_of(const SkyPointing& p) {
  const double sa = std::sin(p.ra_rad), ca = std::cos(p.ra_rad);
  const double sd = std::sin(p.dec_rad), cd = std::cos(p.dec_rad);
  const Eigen::Vector3d boresight(cd * ca, cd * sa, sd);
  const Eigen::Vector3d east(-sa, ca, 0.0);
  const Eigen::Vector3d north(-sd * ca, -sd * sa, cd);
  // base +x on the sky at position angle roll from north through east; base +z = -boresight;
  // base +y = z x x (= east for roll 0).
  const Eigen::Vector3d x = std::cos(p.roll_rad) * north + std::sin(p.roll_rad) * east;
  const Eigen::Vector3d z = -boresight;
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.row(0) = x.transpose();
  r.row(1) = y.transpose();
  r.row(2) = z.transpose();
  return r;
}

SkyPointing sky_pointing_of(const Eigen::Matrix3d& base_from_icrs) {
  const Eigen::Vector3d boresight = -base_from_icrs.row(2).transpose();
  const Eigen::Vector3d x = base_from_icrs.row(0).transpose();
  SkyPointing p;
  p.ra_rad = wrap_two_pi(std::atan2(boresight.y(), boresight.x()));
  p.dec_rad = std::atan2(boresight.z(), std::hypot(boresight.x(), boresight.y()));
  if (std::fabs(p.dec_rad) > kPi / 2 - 1e-9) p.ra_rad = 0.0;  // north undefined: RA 0
  const double sa = std::sin(p.ra_rad), ca = std::cos(p.ra_rad);
  const double sd = std::sin(p.dec_rad), cd = std::cos(p.dec_rad);
  const Eigen::Vector3d east(-sa, ca, 0.0);
  const Eigen::Vector3d north(-sd * ca, -sd * sa, cd);
  p.roll_rad = wrap_two_pi(std::atan2(x.dot(east), x.dot(north)));
  return p;
}

Eigen::Vector3d ned_from_enu(const Eigen::Vector3d& enu) {
  return {enu.y(), enu.x(), -enu.z()};
}
Eigen::Vector3d enu_from_ned(const Eigen::Vector3d& ned) {
  return {ned.y(), ned.x(), -ned.z()};
}

Eigen::Matrix3d ned_from_icrs(const astro::TimeScales& t, const astro::Site& site,
                              const astro::EarthOrientation& eop) {
  double rc2t[3][3];
  eraC2t06a(t.tt.jd1, t.tt.jd2, t.ut1.jd1, t.ut1.jd2, eop.xp_rad, eop.yp_rad, rc2t);
  Eigen::Matrix3d itrs_from_gcrs;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) itrs_from_gcrs(i, j) = rc2t[i][j];
  }
  const double sl = std::sin(site.longitude_rad), cl = std::cos(site.longitude_rad);
  const double sp = std::sin(site.latitude_rad), cp = std::cos(site.latitude_rad);
  Eigen::Matrix3d ned_from_itrs;
  ned_from_itrs.row(0) << -sp * cl, -sp * sl, cp;   // north
  ned_from_itrs.row(1) << -sl, cl, 0.0;             // east
  ned_from_itrs.row(2) << -cp * cl, -cp * sl, -sp;  // down
  return ned_from_itrs * itrs_from_gcrs;
}

Eigen::Matrix3d ned_from_base_of(const BaseAngles& a) {
  return (Eigen::AngleAxisd(a.yaw_rad, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(a.pitch_rad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(a.roll_rad, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

BaseAngles base_angles_of(const Eigen::Matrix3d& r) {
  // r = Rz(y) Ry(p) Rx(r): r(2,0) = -sin p, r(1,0)/r(0,0) = tan y, r(2,1)/r(2,2) = tan roll.
  BaseAngles a;
  a.pitch_rad = std::atan2(-r(2, 0), std::hypot(r(0, 0), r(1, 0)));
  a.yaw_rad = wrap_two_pi(std::atan2(r(1, 0), r(0, 0)));
  a.roll_rad = std::atan2(r(2, 1), r(2, 2));
  return a;
}

Eigen::Quaterniond attitude_quaternion(const Eigen::Matrix3d& base_from_icrs) {
  Eigen::Quaterniond q(base_from_icrs);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return q;
}

std::array<double, 4> scalar_first(const Eigen::Quaterniond& q) {
  return {q.w(), q.x(), q.y(), q.z()};
}

Eigen::Matrix3d covariance_in_frame(const Eigen::Matrix3d& b_from_a,
                                    const Eigen::Matrix3d& covariance_a_rad2) {
  const Eigen::Matrix3d c = b_from_a * covariance_a_rad2 * b_from_a.transpose();
  return 0.5 * (c + c.transpose());  // exactly symmetric, as the input should be
}

Eigen::Matrix3d enu_from_ned_matrix() {
  Eigen::Matrix3d r;
  r << 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0;
  return r;
}

Eigen::Matrix3d base_from_flu() {
  return Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
}

OrientationWithCovariance native_base_from_ned(const LocalLevelAttitude& level) {
  return {attitude_quaternion(level.base_from_ned),
          covariance_in_frame(Eigen::Matrix3d::Identity(), level.covariance_rad2)};
}

OrientationWithCovariance ros_enu_from_flu(const LocalLevelAttitude& level) {
  const Eigen::Matrix3d flu_from_base = base_from_flu().transpose();
  const Eigen::Matrix3d enu_from_flu =
      enu_from_ned_matrix() * level.base_from_ned.transpose() * base_from_flu();
  // attitude_quaternion only normalises and picks w >= 0: any rotation matrix will do.
  return {attitude_quaternion(enu_from_flu),
          covariance_in_frame(flu_from_base, level.covariance_rad2)};
}

AngularVelocity mean_angular_velocity(const Eigen::Matrix3d& base_from_icrs_0,
                                      const Eigen::Matrix3d& covariance_0_rad2,
                                      const Eigen::Matrix3d& base_from_icrs_1,
                                      const Eigen::Matrix3d& covariance_1_rad2, double dt_s) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) {
    throw InputError("mean_angular_velocity: time step " + std::to_string(dt_s) +
                     " s is not positive");
  }
  // A base turning at omega (base axes): d(base_from_icrs)/dt = -[omega x] base_from_icrs,
  // so base_from_icrs_1 = exp(-[phi x]) base_from_icrs_0 with phi = omega dt.
  const Eigen::AngleAxisd step(base_from_icrs_1 * base_from_icrs_0.transpose());
  const Eigen::Vector3d phi = -step.angle() * step.axis();
  return {phi / dt_s, (covariance_0_rad2 + covariance_1_rad2) / (dt_s * dt_s)};
}

double angle_between_rad(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace startrack::frames
