#pragma once
// Several camera heads on one base, one attitude: the matched stars of every head, turned into
// the base frame by each head's installation and brought to one instant at the body rate,
// solved as ONE weighted Wahba problem (core/attitude/wahba.hpp), with the full 3x3
// covariance (docs/attitude.md, "Several heads: the fused attitude"). Pure: no threads, no
// clocks (the caller chooses the fusion time), no I/O.
//
// Frames:
//   head   the frame a head's sensor model maps pixels into: the single-head solver's "base"
//          (core/solve/frame_solver.hpp), boresight along head -z. A head's FrameSolution
//          gives head_from_icrs and head-frame star directions.
//   base   the ship's base (x forward, y starboard, z down, core/attitude/frames.hpp).
//          base_from_head is the head's installation (a proper rotation).
// A star i of head h measured at the head's mid-exposure t_h is b_i(t_h) = base_from_head
// * head_unit_i in the base. The base turning at omega (rad/s, base axes; what
// frames::mean_angular_velocity estimates) gives base_from_icrs(t_f) =
// exp(-[omega dt x]) base_from_icrs(t_h) with dt = t_f - t_h, so the star's direction at the
// fusion time is b_i(t_f) = exp(-[omega dt x]) b_i(t_h). Motion within an exposure is not
// modelled (as in the single-head solver).
//
// Covariance (convention of wahba.hpp: base_from_icrs_estimated = exp(-[dtheta x])
// base_from_icrs_true, dtheta in the base frame):
//   P = P_stars + sum_h J_h Q_h J_h^T + J_w C_w J_w^T,
//   P_stars = (sum_h I_h)^-1, I_h = sum_{i in h} (I - b_i b_i^T) / sigma_i^2 (Wahba's),
//   J_h = P_stars I_h        (a coherent small rotation of head h's directions moves the
//                             least-squares attitude by J_h times it),
//   Q_h                      the installation covariance of head h (base frame),
//   J_w = P_stars sum_h dt_h I_h, C_w the body rate's covariance (rad^2/s^2): one rate error
//                             turns every head by dt_h times it (correlated across heads).
// The rate is taken as independent of the stars of this fusion (true when it comes from
// earlier fused attitudes or a gyro; conservative otherwise).
//
// Per-head a-posteriori variance factor (as FrameSolver): each head's star sigmas are scaled
// by sqrt(max(1, chi2_h / (2 n_h - 3))) of the head's own fit, so one head alone fuses to
// exactly its FrameSolution's attitude and covariance (turned into the base frame).
//
// Drop-out: a head contributes unless it is unavailable (no attitude this frame, with the
// caller's reason), has fewer than min_stars stars, is stale (|dt| > max_age_s), has no body
// rate to be brought to the fusion time (|dt| > simultaneous_s without a rate), references
// of another kind than the others (catalog J2000 against apparent), residuals of its own fit
// above max_residual_ratio x its stated noise, or an attitude that disagrees with the other
// heads' (the difference of the head's own attitude and the fusion of the others, against
// their summed covariances, is chi-square with 3 dof; above disagreement_chi2 the worst head
// drops and the test repeats; of two heads that disagree the one with the larger own
// residuals drops). The fusion goes on with the rest; each head's outcome says why.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/attitude/frames.hpp"
#include "core/attitude/wahba.hpp"

namespace startrack::attitude {

// One head's frame: its matched stars and where and when they were measured.
struct HeadObservation {
  std::string head;  // the head's id, named in every reason
  // Installation: v_base = base_from_head v_head (a proper rotation, checked to 1e-9).
  Eigen::Matrix3d base_from_head = Eigen::Matrix3d::Identity();
  // Covariance of the small rotation error of base_from_head, base frame, rad^2 (zero =
  // known exactly; the set calibration's result otherwise).
  Eigen::Matrix3d installation_covariance_rad2 = Eigen::Matrix3d::Zero();
  std::int64_t utc_mid_exposure_ns = 0;  // the frame's mid-exposure, UTC POSIX ns
  // true: references are geocentric apparent directions (time known); false: catalog J2000.
  bool apparent_references = true;
  // body = the star's unit direction in the HEAD frame, reference = its ICRS-axes unit
  // direction, sigma_rad = its 1-sigma noise per axis (wahba.hpp).
  std::vector<VectorObservation> stars;
  // Non-empty: the head has no attitude for this fusion (lost, not identified, camera down):
  // it drops out with this reason. stars are then ignored.
  std::string unavailable;
};

struct FusionOptions {
  int min_stars = 3;             // fewer stars: the head drops out (the solver's own minimum)
  double max_age_s = 0.5;        // |fusion time - frame time| above this: stale
  double simultaneous_s = 1e-3;  // without a body rate, frames this close are taken as is
  // A head's own residual RMS above this multiple of its stated noise (sqrt(chi2 / dof)):
  // it drops out (FrameSolver's degraded_residual_ratio default).
  double max_residual_ratio = 3.0;
  // Chi-square (3 dof) of a head's attitude against the others' above this: it disagrees.
  // 21.1 = probability 1e-4 for a head that agrees.
  double disagreement_chi2 = 21.1;
  bool scale_by_residuals = true;  // per-head a-posteriori variance factor (above)

  // Throws InputError naming the first value out of range (min_stars >= 2, times >= 0,
  // ratios > 0).
  void validate() const;
};

enum class HeadOutcome {
  kUsed,
  kUnavailable,    // the caller's reason
  kTooFewStars,    // < min_stars
  kStale,          // |dt| > max_age_s
  kNoRate,         // |dt| > simultaneous_s and no body rate
  kReferenceKind,  // catalog references among apparent ones
  kNotDetermined,  // its stars do not determine an attitude (all (anti)parallel)
  kResiduals,      // own residuals above max_residual_ratio x the noise
  kDisagrees,      // its attitude disagrees with the other heads'
};
// "used", "unavailable", "too_few_stars", "stale", "no_rate", "reference_kind",
// "not_determined", "residuals", "disagrees"
const char* to_string(HeadOutcome outcome);

struct HeadContribution {
  std::string head;
  HeadOutcome outcome = HeadOutcome::kUnavailable;
  std::string reason;  // empty when used
  int stars = 0;
  double dt_s = 0.0;               // fusion time - the head's frame time, s
  double variance_factor = 1.0;    // chi2 / dof of the head's own fit (before max(1, .))
  double residual_ratio = 0.0;     // sqrt(variance_factor): own RMS residual / stated noise
  double disagreement_chi2 = 0.0;  // against the other heads' fusion (0: not tested)
  // The head's own attitude of the base at the fusion time, and its covariance (star noise
  // scaled as above, plus its installation and rate terms), base frame; set from the
  // alignment on (identity/zero for a head that dropped out before it).
  Eigen::Matrix3d base_from_icrs = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d covariance_rad2 = Eigen::Matrix3d::Zero();
  double residual_rms_arcsec = 0.0;  // its stars against the FUSED attitude (used heads)
};

struct FusedAttitude {
  bool valid = false;               // at least one head contributed
  std::string reason;               // why not valid: every head's reason
  std::int64_t utc_ns = 0;          // the fusion time
  bool apparent_references = true;  // of the heads used
  Eigen::Matrix3d base_from_icrs = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d covariance_rad2 = Eigen::Matrix3d::Zero();       // total (above), base frame
  Eigen::Matrix3d star_covariance_rad2 = Eigen::Matrix3d::Zero();  // P_stars alone
  int heads_used = 0;
  int stars = 0;
  double residual_rms_arcsec = 0.0;     // all stars used against the fused attitude
  double chi_square = 0.0;              // with the scaled sigmas; ~ chi2(2 n - 3) when consistent
  std::vector<HeadContribution> heads;  // one per input head, in input order

  std::vector<std::string> contributing() const;  // ids of the heads used, input order
};

// Fuses `heads` at `fusion_utc_ns` (UTC POSIX ns; e.g. newest_frame_utc_ns). `rate`: the
// body's angular velocity (base frame) and its covariance; nullopt = unknown (only frames
// within simultaneous_s of the fusion time can then be used). Never throws for a head that
// cannot be used (its outcome says why). Throws InputError (naming the head) for a
// base_from_head that is not a proper rotation, an installation covariance that is not
// symmetric, finite and positive semi-definite, a star that is not a unit vector or has a
// non-positive sigma, a non-finite rate, or options out of range.
FusedAttitude fuse_heads(std::span<const HeadObservation> heads, std::int64_t fusion_utc_ns,
                         const std::optional<frames::AngularVelocity>& rate,
                         const FusionOptions& options = {});

// The newest mid-exposure among the heads that are not unavailable (nullopt: none), the
// natural fusion time (the newest head needs no propagation).
std::optional<std::int64_t> newest_frame_utc_ns(std::span<const HeadObservation> heads);

// A base attitude at an instant with its covariance (dtheta, base frame, rad^2): a fused
// attitude, or one head's solution turned into the base frame.
struct TimedAttitude {
  std::int64_t utc_ns = 0;
  Eigen::Matrix3d base_from_icrs = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d covariance_rad2 = Eigen::Matrix3d::Zero();
};

// The body rate for the time alignment from tracking: the MEAN angular velocity (base frame,
// the convention of frames::mean_angular_velocity) over [from_utc_ns, to_utc_ns], from two or
// three attitudes of a track (distinct times, any order). The rotation vectors phi_k of each
// attitude relative to the newest (base_from_icrs_k = exp(-[phi_k x]) base_from_icrs_newest)
// are joined by the polynomial through them (linear for two: a constant rate; quadratic for
// three: a constant angular acceleration, which removes the lag of a rate measured before
// the interval on a rolling ship), and rate = (phi(to) - phi(from)) / (to - from). Its
// covariance goes through the same linear weights c_k: C = sum c_k^2 C_k (the attitudes'
// errors taken as independent). First order in the rotation over the track (a 1 deg/s turn
// over 0.2 s: 1e-5 relative). Throws InputError for another count, equal times or from == to.
frames::AngularVelocity mean_rate_between(std::span<const TimedAttitude> track,
                                          std::int64_t from_utc_ns, std::int64_t to_utc_ns);

// exp(-[omega dt x]): turns base-frame directions (and base_from_icrs) measured at t over
// dt_s = t' - t at the body rate omega (rad/s, base axes) to t'.
Eigen::Matrix3d base_motion(const Eigen::Vector3d& omega_base_rad_s, double dt_s);

}  // namespace startrack::attitude
