#pragma once
// The mounting of a sensor head on the base: the rotation base_from_head.
//
// Frames (docs/conventions.md):
//   base  x forward, y starboard, z down (core/attitude/frames.hpp).
//   head  the frame a head's sensor model maps pixels into (calib::SensorModel's "base"
//         directions): boresight along head -z; the model's nominal detector mounting
//         (frames::nominal_base_from_detector) relates detector to head, and its small
//         installation angles (the physical model's rx, ry, rz) are on top of it.
// The identity is the nominal mounting: boresight at the base's zenith (-z), detector +y
// towards the bow. A head bolted elsewhere has base_from_head != identity; every direction a
// head's model produces is turned into the base frame by it: v_base = base_from_head v_head,
// so head_from_icrs = base_from_head^T base_from_icrs.
//
// A mounting is given either as a rotation matrix (checked to be one) or as three angles:
//   boresight_elevation_rad  the boresight above the base's x-y deck plane (towards -z),
//                            [-pi/2, pi/2]; pi/2 = the base's zenith (nominal)
//   boresight_azimuth_rad    the boresight's direction in the deck plane, from the bow (+x)
//                            through starboard (+y), like a heading; any value
//   rotation_rad             a turn of the head about its boresight, counterclockwise as seen
//                            from behind the head looking out along the boresight (a
//                            right-handed turn about head +z); any value
//   base_from_head = Rz(azimuth) Ry(elevation - pi/2) Rz(rotation)
// At elevation +-pi/2 azimuth and rotation both turn about the boresight (only their sum
// matters); mounting_angles_of then reports azimuth 0.

#include <string>
#include <string_view>

#include <Eigen/Core>

namespace startrack::frames {

struct MountingAngles {
  double boresight_elevation_rad = 1.5707963267948966;  // pi/2: the nominal mounting
  double boresight_azimuth_rad = 0.0;
  double rotation_rad = 0.0;
};

// Throws InputError naming `source` for non-finite angles or |elevation| > pi/2 (+1e-12).
Eigen::Matrix3d base_from_head_of(const MountingAngles& angles, std::string_view source);

// The inverse: elevation in [-pi/2, pi/2], azimuth and rotation in [0, 2pi).
MountingAngles mounting_angles_of(const Eigen::Matrix3d& base_from_head);

// The head's boresight as a base-frame unit vector: base_from_head * (0, 0, -1).
Eigen::Vector3d boresight_in_base(const Eigen::Matrix3d& base_from_head);

// Why `m` is not a proper rotation ("has a non-finite entry", "is a reflection: its
// determinant is -1 ...", "is not orthonormal: ..."), or "" when it is one within `tolerance`.
std::string rotation_defect(const Eigen::Matrix3d& m, double tolerance = 1e-6);

// `m` when it is a proper rotation (|m^T m - I| and |det m - 1| within `tolerance`), re-
// orthonormalised to double precision; otherwise throws InputError naming `source` and the
// defect (not orthonormal by X, or a reflection: det -1).
Eigen::Matrix3d checked_rotation(const Eigen::Matrix3d& m, std::string_view source,
                                 double tolerance = 1e-6);

}  // namespace startrack::frames
