#pragma once
// A simulated inertial navigation system (INS) on the base of a sky sequence: the ship's
// attitude to local NED as a navigation system publishes it, sampled at its own rate, with
// white noise, a constant bias and a latency, beside the exact truth. Pure and deterministic
// (same spec and seed, same samples); the source of the INS file of `startrack simulate`,
// the simulated BaseAttitude stream on DDS, and the calibration benches and tests.
//
// Sample k is stamped utc_ns = t0_ns + round(k / rate_hz) and carries
//   measured = truth(utc_ns - latency_s) + bias + noise_k      (yaw, pitch, roll, radians)
// with noise_k white Gaussian: N(0, heading_noise) on yaw, N(0, roll_pitch_noise) on pitch
// and roll. The latency is the INS's: its time stamps are late, a sample stamped t describes
// the ship at t - latency_s (so a consumer that takes the stamps at face value sees the
// attitude latency_s late; a calibration that estimates the time offset finds +latency_s).
// The angles are frames::BaseAngles (ned_from_base = Rz(yaw) Ry(pitch) Rx(roll)); yaw in
// [0, 2pi).
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/attitude/frames.hpp"
#include "core/sim/sky_sequence.hpp"

namespace startrack::sim {

struct InsSpec {
  double rate_hz = 50.0;              // (0, 2000]
  double roll_pitch_noise_rad = 0.0;  // 1-sigma white noise of roll and pitch, >= 0
  double heading_noise_rad = 0.0;     // 1-sigma white noise of yaw (heading), >= 0
  frames::BaseAngles bias;            // constant error added to each angle, radians
  double latency_s = 0.0;             // [0, 1] s
  std::uint64_t seed = 1;
};

struct InsSample {
  std::int64_t utc_ns = 0;      // the time stamp the INS writes, UTC as POSIX nanoseconds
  frames::BaseAngles measured;  // what the INS reports (above)
  // 1-sigma of (roll, pitch, yaw) as the INS states it: its noise (the bias is unknown to it).
  Eigen::Vector3d sigma_rad = Eigen::Vector3d::Zero();
  frames::BaseAngles truth_at_stamp;  // the true angles at utc_ns (for tests and benches)
};

// The samples stamped in [t0_ns, t1_ns]. Throws InputError for a sequence without a site
// (no base attitude to NED), t1_ns < t0_ns, more than 10^7 samples, or a spec out of range
// (each naming the value).
std::vector<InsSample> simulate_ins(const SkySequence& sequence, const InsSpec& spec,
                                    std::int64_t t0_ns, std::int64_t t1_ns);

}  // namespace startrack::sim
