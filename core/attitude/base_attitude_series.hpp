#pragma once
// The attitude of the base (the ship) relative to local level as an external source (an INS)
// reports it: a bounded series of time-stamped samples, and its interpolation ON THE ROTATION
// GROUP (slerp) to a frame's mid-exposure. Pure: no threads, no clock (the caller passes
// "now"), no I/O. One series per source; not thread-safe (the daemon guards it).
//
// Conventions (docs/attitude.md, docs/conventions.md):
//   q_ned_from_base   v_ned = q v_base q^-1, i.e. its matrix is ned_from_base (the transpose of
//                     frames::LocalLevelAttitude::base_from_ned); the same rotation as
//                     frames::ned_from_base_of(BaseAngles).
//   sigma_rad         1-sigma of the attitude error dtheta about the BASE x, y, z axes (rad),
//                     in the convention of core/attitude/wahba.hpp:
//                       base_from_ned_reported = exp(-[dtheta x]) base_from_ned_true,
//                     i.e. ned_from_base_reported = ned_from_base_true exp([dtheta x]). For a
//                     ship near level, x ~ roll, y ~ pitch, z ~ heading: an INS's stated
//                     roll/pitch/heading sigmas are taken as these (the heading axis is NED
//                     down, base z tilted by the roll/pitch: a second-order difference).
//   covariance_rad2   of the same dtheta, base frame: diag(sigma^2) for a sample.
//   rate_base_rad_s   angular rate of the base relative to NED, in the base frame:
//                     ned_from_base(t + dt) = ned_from_base(t) exp([rate dt x]).

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace startrack::attitude {

struct BaseAttitudeSample {
  std::int64_t utc_ns = 0;  // POSIX ns (UTC) of the instant the attitude describes, as stamped
  Eigen::Quaterniond q_ned_from_base = Eigen::Quaterniond::Identity();
  Eigen::Vector3d sigma_rad = Eigen::Vector3d::Zero();  // about base x, y, z (see above)
  std::string source;  // the source's name (e.g. "ins1"), carried to the output
};

// An interpolated base attitude at a frame's mid-exposure.
struct BaseReference {
  Eigen::Matrix3d ned_from_base = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d covariance_rad2 = Eigen::Matrix3d::Zero();  // dtheta, base frame (above)
  Eigen::Vector3d rate_base_rad_s = Eigen::Vector3d::Zero();  // between the bracketing samples
  std::string source;
};

// Why a sample was refused (counted per reason in health).
enum class SampleRefusal {
  kNone,
  kNonFinite,    // a NaN or infinite time, quaternion or sigma component
  kNotRotation,  // |q| further than max_norm_error from 1: an impossible attitude
  kBadSigma,     // a sigma <= 0
  kOutOfOrder,   // time stamp not after the newest sample (late or duplicate)
  kFuture,       // time stamp more than max_future_s after "now"
};
// "non_finite", "not_rotation", "bad_sigma", "out_of_order", "future" ("none" for kNone).
const char* to_string(SampleRefusal refusal);

// Why no base reference could be given for a frame.
enum class LookupRefusal {
  kNone,
  kNoSamples,     // nothing received (yet)
  kStale,         // the newest sample is more than max_age_s before the frame
  kBeyondNewest,  // the frame is after the newest sample by more than max_hold_s
  kBeforeOldest,  // the frame precedes every sample kept
  kGap,           // the bracketing samples are more than max_gap_s apart
};
// "no_samples", "stale", "beyond_newest", "before_oldest", "gap" ("none" for kNone).
const char* to_string(LookupRefusal refusal);

struct BaseAttitudeLimits {
  // Kept: samples no older than max_span_s before the newest, at most max_samples of them
  // (a burst drops the oldest: memory and time per sample stay bounded).
  double max_span_s = 10.0;
  std::size_t max_samples = 4096;
  double max_norm_error = 1e-3;  // | |q| - 1 | allowed (the sample is then normalised)
  double max_future_s = 1.0;     // a time stamp further ahead of "now" is refused
  double max_age_s = 1.0;        // newest sample this long before the frame: stale
  double max_hold_s = 0.05;      // the frame may be this far after the newest sample (held, not
                                 // extrapolated, covariance grown by (|rate| dt)^2 per axis)
  double max_gap_s = 0.25;       // bracketing samples further apart: refused
};

struct SampleResult {
  SampleRefusal refusal = SampleRefusal::kNone;
  std::string reason;  // empty when accepted, else names the value and the source
};

struct LookupResult {
  std::optional<BaseReference> reference;
  LookupRefusal refusal = LookupRefusal::kNone;
  std::string reason;  // why `reference` is missing, naming the times involved
};

class BaseAttitudeSeries {
 public:
  // Throws InputError for a limit that is not positive and finite (max_samples >= 2).
  explicit BaseAttitudeSeries(BaseAttitudeLimits limits = {});

  // Adds `sample` (refused with the reason otherwise; the series is then unchanged).
  // `now_ns`: the receiver's clock (POSIX ns) for the future check. O(1) amortised.
  SampleResult add(const BaseAttitudeSample& sample, std::int64_t now_ns);

  // The base attitude at `utc_ns` (a frame's mid-exposure): slerp between the bracketing
  // samples, covariance blended linearly ((1-s) C0 + s C1, each turned into the interpolated
  // base frame: INS errors are mostly correlated from sample to sample, so not reduced), the
  // rate from the two samples. O(log n).
  LookupResult at(std::int64_t utc_ns) const;

  std::size_t size() const { return samples_.size(); }
  const BaseAttitudeLimits& limits() const { return limits_; }
  std::optional<std::int64_t> newest_ns() const;

 private:
  BaseAttitudeLimits limits_;
  std::deque<BaseAttitudeSample> samples_;
};

// The rotation vector (rad) of a rotation: exp([v x]) = R; |v| <= pi.
Eigen::Vector3d rotation_vector_of(const Eigen::Quaterniond& q);

}  // namespace startrack::attitude
