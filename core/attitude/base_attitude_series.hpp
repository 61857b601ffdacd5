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

  // The base attitude at `utc_ns` smoothed over the samples stamped within +-half_window_s:
  // the calibration's base reference (leading mode: the daemon's collected frames and
  // `startrack calibrate --base-attitude`), where an INS's white noise, common to every star
  // of a frame, would otherwise enter each frame whole. A local fit on the rotation group:
  // each sample's rotation from the interpolated attitude at(utc_ns), v_i = log(R_c^T R_i)
  // (base axes, the right perturbation of the convention above), is fitted per axis with
  // a + b tau + c tau^2 + d tau^3 (tau = t_i - utc_ns, s; weights 1/sigma_i^2); the attitude
  // is R_c exp([a x]), the rate b, the covariance diag(var a) from the samples' sigmas,
  // scaled per axis by the fit's reduced chi-square when above 1 (an INS understating its
  // noise, or motion the cubic does not follow).
  // Accuracy on a rolling ship (10 deg, 9 s): the cubic term keeps a window that is not
  // centred on the frame (samples every 20 ms: up to 10 ms off) from turning the motion's
  // third derivative into an error (0.75" with a quadratic); the first neglected term
  // (tau^4) moves a by w^4 |theta''''| / 280: 0.12" at w = 0.25 s, of the sign of the roll
  // (it averages out over the frames). Noise: a's sigma is ~1.5 / sqrt(n) of one sample's
  // (n samples in the window: 0.3 for 25); the rate's no longer carries the frame's own
  // sample (at() differences two samples: sqrt(2) sigma / 20 ms at 50 Hz, correlated with
  // the attitude's error, which biases a fitted time offset).
  // ASSUMES WHITE sample noise: an INS whose errors are correlated from sample to sample
  // (a filtered output) gains less than the covariance says; half_window_s = 0 turns the
  // smoothing off. Falls back to at() (its result, unchanged) when half_window_s <= 0 or the
  // window holds fewer than 2 samples on either side of utc_ns (the ends of a file, a frame
  // younger than half_window_s in a live stream) or fewer than 6 in all. O(log n + n_window).
  LookupResult smoothed_at(std::int64_t utc_ns, double half_window_s) const;

  std::size_t size() const { return samples_.size(); }
  const BaseAttitudeLimits& limits() const { return limits_; }
  std::optional<std::int64_t> newest_ns() const;

 private:
  BaseAttitudeLimits limits_;
  std::deque<BaseAttitudeSample> samples_;
};

// The half window of smoothed_at for the calibration's base references (the daemon's
// base_attitude.calibration_half_window_s and `startrack calibrate --base-smoothing-s`
// default to it): 25 samples at 50 Hz (noise x0.3), 100 at 200 Hz; the quadratic's error on a
// rolling ship stays below 0.2" (above), and a live stream has the samples after a frame
// 0.25 s later.
inline constexpr double kCalibrationHalfWindowS = 0.25;

// The rotation vector (rad) of a rotation: exp([v x]) = R; |v| <= pi.
Eigen::Vector3d rotation_vector_of(const Eigen::Quaterniond& q);

}  // namespace startrack::attitude
