#pragma once
// The issue 15 ship scenario on the seed's sensor (seed_scenario.hpp), shared by
// bench/calib/ship_leading (the figures) and tests/unit/calib (a short run):
//
//   ship   at the seed's site, heading 30 deg, roll +-10 deg (9 s), pitch +-3 deg (7 s), two
//          turns of 90 deg (60 s each, raised-cosine rate) at 1/3 and 2/3 of the run
//          (core/sim/sky_sequence ship profile);
//   INS    50 Hz, 0.01 deg roll/pitch and 0.05 deg heading white noise (times noise_scale),
//          latency_s late (core/sim/ins_stream), seeded by `seed`, smoothed to each frame's
//          mid-exposure over +-half_window_s (core/attitude/base_attitude_series smoothed_at;
//          0 = interpolated);
//   head   the seed's 2 deg sensor (~20 stars at V 4.7 on the synthetic sky, 0.05 px centroid
//          noise drawn from `seed` too, distortion) mounted at boresight elevation 60, azimuth
//          135, rotated 37 deg about the boresight, plus an unknown installation error of
//          (6', -5', 8') about the head's x, y, z (the true model's rx, ry, rz).
// Frames every 1 / rate_hz s from 1 s after the start, each with the INS's reference (rate and
// covariance), those with fewer than 3 stars left out.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/calib/calibration_data.hpp"
#include "core/sim/sensor_description.hpp"

namespace startrack::calib::seed {

struct ShipSpec {
  int frames = 3000;
  double rate_hz = 5.0;
  std::uint64_t seed = 1;
  double noise_scale = 1.0;  // times the INS noise above
  double latency_s = 0.020;
  double half_window_s = 0.25;
};

struct ShipScenario {
  sim::SensorDescription sensor;                           // its true model and mounting: the truth
  Eigen::Matrix3d mounting = Eigen::Matrix3d::Identity();  // base_from_head, as configured
  std::vector<CalibrationFrame> frames;
  double largest_rate_rad_s = 0.0;  // of the base references
};

// Throws InputError for a spec the simulation refuses or a frame without a reference.
ShipScenario ship_scenario(const ShipSpec& spec_in);

}  // namespace startrack::calib::seed
