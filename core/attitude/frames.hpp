#pragma once
// Rotation and frame conventions of startrack, in one place (docs/conventions.md).
//
// Frames:
//   ICRS      catalog frame (GCRS axes are parallel to it); unit direction vectors.
//   base      x forward, y starboard, z down: the ship's body frame, to which the sensor is
//             bolted. The sensor boresight is nominally along base -z.
//   detector  (= sensor frame of core/attitude/boresight.hpp) x along increasing column
//             index, y along increasing row index, z along the boresight. Nominal mounting:
//             detector x = base y, detector y = base x, detector z = base -z (a proper
//             rotation: y_b x x_b = -z_b).
//   NED       local north, east, down at a site (geodetic vertical); ENU = east, north, up.
//
// Rotation matrices are named a_from_b: v_a = a_from_b * v_b.
// Quaternions: Eigen::Quaterniond, written scalar first (w, x, y, z) in files; the attitude
// quaternion q of a base rotates ICRS vectors into the base frame, v_base = q v_icrs q^-1,
// i.e. its rotation matrix is base_from_icrs; sign chosen with w >= 0.

#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/astro/earth_orientation.hpp"
#include "core/astro/site.hpp"
#include "core/astro/time_scales.hpp"

namespace startrack::frames {

// Boresight and roll of a base attitude on the sky.
struct SkyPointing {
  double ra_rad = 0.0;    // right ascension of the boresight (base -z), [0, 2pi)
  double dec_rad = 0.0;   // declination of the boresight, [-pi/2, pi/2]
  double roll_rad = 0.0;  // position angle on the sky of the nominal detector +y axis
                          // (= base +x), measured from north through east, [0, 2pi)
};

// The nominal rotation taking detector-frame vectors into the base frame:
// [[0, 1, 0], [1, 0, 0], [0, 0, -1]].
Eigen::Matrix3d nominal_base_from_detector();

// base_from_icrs of a boresight (ra, dec) and roll. With roll 0, base +x points north and
// base +y east on the sky, so the base tangent plane (mu, nu) is the standard coordinates
// (xi, eta) about the boresight.
Eigen::Matrix3d base_from_icrs_of(const SkyPointing& pointing);

// The inverse. At the celestial poles (|dec| within 1e-9 rad of 90 deg) north is undefined;
// the roll is then measured from the direction of RA 0 (documented degenerate case).
SkyPointing sky_pointing_of(const Eigen::Matrix3d& base_from_icrs);

// East-north-up <-> north-east-down.
Eigen::Vector3d ned_from_enu(const Eigen::Vector3d& enu);
Eigen::Vector3d enu_from_ned(const Eigen::Vector3d& ned);

// The rotation taking ICRS (GCRS-axes) vectors into the NED frame of `site` at `t`:
// IAU 2006/2000A celestial-to-terrestrial matrix (ERFA eraC2t06a: precession-nutation, Earth
// rotation angle, TIO locator, polar motion from `eop`), then ITRS to local NED with the
// geodetic longitude and latitude. A pure rotation: aberration and refraction are not in it
// (they move the stars, not the frame).
Eigen::Matrix3d ned_from_icrs(const astro::TimeScales& t, const astro::Site& site,
                              const astro::EarthOrientation& eop = {});

// Attitude of the base relative to local NED as aerospace z-y-x Euler angles:
// ned_from_base = Rz(yaw) Ry(pitch) Rx(roll). Leveled and north-aligned = (0, 0, 0), with the
// boresight (base -z) at the zenith.
struct BaseAngles {
  double yaw_rad = 0.0;    // heading of base +x from north through east
  double pitch_rad = 0.0;  // base +x above the horizon positive, [-pi/2, pi/2]
  double roll_rad = 0.0;   // starboard (base +y) down positive
};
Eigen::Matrix3d ned_from_base_of(const BaseAngles& angles);
BaseAngles base_angles_of(const Eigen::Matrix3d& ned_from_base);  // yaw in [0, 2pi)

// The covariance of a small rotation error given in frame a, expressed in frame b: the
// error vector turns as any vector, dtheta_b = b_from_a dtheta_a, so
// C_b = b_from_a C_a b_from_a^T (rad^2). The one place a covariance changes frame (the
// native Attitude and the ROS 2 Imu both go through it).
Eigen::Matrix3d covariance_in_frame(const Eigen::Matrix3d& b_from_a,
                                    const Eigen::Matrix3d& covariance_a_rad2);

// ENU from NED as a matrix: [[0, 1, 0], [1, 0, 0], [0, 0, -1]] (a reflection of axes that is
// a proper rotation: 180 deg about the north-east bisector).
Eigen::Matrix3d enu_from_ned_matrix();

// REP-103's body frame FLU (x forward, y left, z up) from the base's forward-starboard-down:
// 180 deg about x, base_from_flu = flu_from_base = diag(1, -1, -1).
Eigen::Matrix3d base_from_flu();

// A local-level attitude with its covariance, as one value: the rotation base_from_ned and the
// covariance of dtheta in the base frame (the convention of core/attitude/wahba.hpp:
// base_from_ned_estimated = exp(-[dtheta x]) base_from_ned_true).
struct LocalLevelAttitude {
  Eigen::Matrix3d base_from_ned = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d covariance_rad2 = Eigen::Matrix3d::Zero();
};

// The same attitude in the other frames the outputs use, each with its covariance:
//   native  q_base_from_ned (w >= 0), covariance of dtheta in the base frame (identity turn);
//   ROS     REP-103/REP-145: orientation of the FLU body in ENU, q_enu_from_flu (w >= 0;
//           v_enu = q v_flu q^-1), enu_from_flu = enu_from_ned ned_from_base base_from_flu;
//           the covariance of the small rotation about the body's own x, y, z (FLU) axes,
//           enu_from_flu_estimated = enu_from_flu_true exp([delta x]), delta = flu_from_base
//           dtheta (a leveled base heading east reads the identity, heading north yaw +90 deg).
struct OrientationWithCovariance {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Matrix3d covariance_rad2 = Eigen::Matrix3d::Zero();
};
OrientationWithCovariance native_base_from_ned(const LocalLevelAttitude& level);
OrientationWithCovariance ros_enu_from_flu(const LocalLevelAttitude& level);

// The mean angular velocity of the base (inertial: relative to ICRS, what a gyro measures)
// between two attitudes base_from_icrs_0 at t0 and base_from_icrs_1 at t1 = t0 + dt_s, in the
// base frame, rad/s, with its covariance from the two attitude covariances (dtheta, base
// frame, errors taken as independent: conservative when they are correlated, as two frames
// of the same stars are). First order in the rotation between the frames (a ship turning
// 10 deg/s at 10 Hz moves 1 deg per frame: 1e-4 relative). Throws InputError for dt_s <= 0.
struct AngularVelocity {
  Eigen::Vector3d base_rad_s = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance_rad2_s2 = Eigen::Matrix3d::Zero();
};
AngularVelocity mean_angular_velocity(const Eigen::Matrix3d& base_from_icrs_0,
                                      const Eigen::Matrix3d& covariance_0_rad2,
                                      const Eigen::Matrix3d& base_from_icrs_1,
                                      const Eigen::Matrix3d& covariance_1_rad2, double dt_s);

// The attitude quaternion of base_from_icrs (w >= 0), and scalar-first components.
Eigen::Quaterniond attitude_quaternion(const Eigen::Matrix3d& base_from_icrs);
std::array<double, 4> scalar_first(const Eigen::Quaterniond& q);

// The angle between two directions (need not be unit), radians, accurate at any angle
// (atan2 of the cross and dot products).
double angle_between_rad(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

}  // namespace startrack::frames
