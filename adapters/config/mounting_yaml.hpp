#pragma once
// The one place a head's mounting on the base (core/attitude/mounting.hpp) is read from YAML:
// a sensor file's `mounting` (adapters/sim_output) and startrackd's settings read it here.
//
//   mounting:                      # the angles, degrees (any omitted: its nominal value)
//     boresight_elevation_deg: 60  # [-90, 90]; 90 = the base's zenith (nominal)
//     boresight_azimuth_deg: 135   # from the bow through starboard
//     rotation_deg: 37             # about the boresight, right-handed about head +z
// or
//   mounting:
//     base_from_head: [[r11, r12, r13], [r21, r22, r23], [r31, r32, r33]]  # rows, a rotation
//
// never both. An absent or empty section is the nominal mounting (the identity). A matrix
// that is not a proper rotation (1e-6) is refused, naming the key, the file and the line.

#include <string>

#include <Eigen/Core>

#include "adapters/config/yaml_reader.hpp"

namespace startrack::config {

// Reads the mounting held by the map `r` (the `mounting` section itself) and finishes `r`.
Eigen::Matrix3d read_mounting(MapReader& r);

// A command-line mounting (`startrack solve/calibrate --mounting`): "ELEV,AZ,ROT" (degrees,
// the angles above) or a YAML file whose `mounting` section is read as above (a sensor file
// or startrackd's settings serve as they are; other keys of the file are ignored). Throws
// InputError naming `flag`, the text or the file.
Eigen::Matrix3d read_mounting_option(const std::string& text, const std::string& flag);

}  // namespace startrack::config
