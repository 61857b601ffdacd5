#pragma once
// Multi-frame calibration with Ceres: one joint robust least-squares fit over many frames.
//
//   optical mode  frames at any pointing, references in an apparent frame (kGcrsApparent or
//                 kCirsApparent): a shared sensor model and one attitude per frame
//                 (base_from_reference, a rotation vector). Gauge: a global rotation of all
//                 attitudes is the same as a rotation of the model, so for the physical model
//                 the detector-to-base rotation (rx, ry, rz) and the principal point are held
//                 at their starting values; for affine6/poly14 the first frame's attitude is
//                 held at its Wahba start.
//   leading mode  frames from a base whose attitude to local NED is known (kObservedEnu): the
//                 shared sensor model alone; the physical model's (rx, ry, rz) are then the
//                 installation angles of the detector on the base. Gauge: the principal point
//                 is held (a principal-point shift and a tilt are the same to first order in
//                 a small field); the installation angles that matter are the gauge-free
//                 centre-ray angles of validation.hpp.
//                 Mounting: the model maps pixels into the HEAD frame (core/attitude/
//                 mounting.hpp); a frame's base directions are taken into it by the head's
//                 mounting, head = base_from_head^T base, so (rx, ry, rz) stay the small
//                 installation error on top of the mounting. Bootstrap: before the fit, each
//                 frame's stars through the starting model against its base directions give
//                 (Wahba) the mounting that frame implies; their mean on SO(3) (the chordal
//                 mean: the sum of the rotations projected onto SO(3)) is the MEASURED
//                 mounting. Within `mounting_bound_rad` of the configured one the configured
//                 one is kept and the physical model's (rx, ry, rz) start from the
//                 difference; beyond it the configured mounting contradicts the frames: the
//                 measured one is used instead, with a warning naming both (angles in
//                 degrees), when at least two frames agree on it within the bound and it keeps
//                 the configured boresight within the bound (a turn about the boresight,
//                 any angle). One frame, frames that disagree, or a boresight of its own
//                 (which a wrong site or time cannot be told from over a short run) leave
//                 the contradiction an error that names the measured mounting. So a head
//                 turned by any angle about its boresight converges from lost-in-space
//                 solutions, and any other mounting once its boresight is configured.
//                 Time offset (estimate_time_offset): frames with a base rate get their base
//                 directions turned by the rate times a shared offset dt (first order:
//                 b' = b - dt rate x b; dt > 0 = the INS time stamps are late by dt); the
//                 neglected terms are (|rate| dt)^2 / 2 and |d rate/dt| dt^2 / 2, e.g. 0.5"
//                 and 3" at 6 deg/s, 0.7 rad/s^2 and dt = 20 ms, averaging out over a
//                 rolling ship's frames.
//                 Per-frame base attitudes with their uncertainty (base_covariance_rad2,
//                 an INS's stated sigmas): each such frame's attitude is a free block fitted
//                 to its stars under the prior of the stated one (a whitened rotation
//                 residual, L^-1 log(R R0^T), C = L L^T in head axes); the installation is
//                 then what the frames agree on, weighted by the INS's and the stars'
//                 uncertainties, and its covariance includes the INS noise (Schur
//                 elimination of the frame blocks). Per-frame attitudes WITHOUT an
//                 uncertainty (FITS keywords) are held; their errors are common to a
//                 frame's stars, so the covariance is then the frame-clustered sandwich
//                 H^-1 (sum_f g_f g_f^T) H^-1 when larger (trace) than the stars' one
//                 (MultiFrameResult::frame_clustered_covariance).
// k3 is held at its start by default (r^6 is below 3e-11 in a 2 deg field).
//
// Residuals, per star: physical model: predicted minus measured pixel, over sigma_px; affine6
// and poly14: (model tangent of the measured pixel minus reference tangent) x f0 / sigma_px.
// Each free parameter is fitted as p = p_start + s q, with s the change that moves a star at
// the edge of the field by 1 px, so q (and its covariance) is in pixels of effect: the
// observability test is then "sigma_q > 1 px" (the data do not pin the parameter down to a
// pixel at the field edge).
//
// Robust loss (Huber or Cauchy, scale in sigmas), then outlier rejection rounds: stars with a
// normalised residual above `outlier_sigma` times the robust scale of all residuals are
// removed and the fit repeated. Covariance: ceres::Covariance (sparse QR) of the free
// parameters, scaled by the reduced chi-square when it exceeds 1.

#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/calib/calibration_data.hpp"
#include "core/calib/sensor_model.hpp"

namespace startrack::calib {

enum class CalibrationMode { kOptical, kLeading };
const char* to_string(CalibrationMode mode);  // "optical", "leading"
CalibrationMode calibration_mode_from_string(const std::string& text, const std::string& source);

enum class RobustLoss { kNone, kHuber, kCauchy };

struct MultiFrameOptions {
  CalibrationMode mode = CalibrationMode::kLeading;
  // Starting model: its type is the model fitted; its parameters the start (the design:
  // nominal focal length, mounting angles of the channel on the base).
  SensorModel initial = SensorModel::nominal(SensorModelType::kPhysical, {1, 1, 1.0});
  // Parameter names held at their starting values. Empty = the defaults of the mode (above).
  std::vector<std::string> fixed_params;
  bool use_default_fixed = true;  // when fixed_params is empty
  RobustLoss loss = RobustLoss::kHuber;
  double loss_scale_sigma = 2.0;  // where the loss turns from quadratic, in sigmas
  double outlier_sigma = 5.0;     // rejection threshold, times the robust residual scale
  int max_rejection_rounds = 4;
  int min_stars_per_frame = 3;  // optical mode; fewer: the frame is dropped with a warning
  bool compute_covariance = true;
  double unobservable_px = 1.0;  // warn when a parameter's 1-sigma effect exceeds this
  // Leading mode: the head's configured (nominal) mounting on the base, and the largest
  // angle by which the mounting the frames imply may differ from it before it is replaced
  // (see above). 1 deg: six times the largest installation error of a bolted head (10'), and
  // well inside the capture range of the fit; a nominal off by more is a different mounting
  // (a wrong drawing, a head turned on its bracket), not an installation error.
  Eigen::Matrix3d base_from_head = Eigen::Matrix3d::Identity();
  double mounting_bound_rad = 0.017453292519943295;
  bool bootstrap_mounting = true;
  // Leading mode: also fit a constant time offset between the base attitudes and the frame
  // times (frames without base_rate_rad_s do not constrain it).
  bool estimate_time_offset = false;
  // Wall-clock bound of each Ceres solve (one per rejection round), s; 0 = none. A solve
  // stopped by it leaves MultiFrameResult::converged false.
  double max_solver_time_s = 0.0;
  // Polled between solver iterations and rounds; true = stop: fit_multi_frame throws
  // InputError "calibration: cancelled". Empty = never.
  std::function<bool()> cancelled;
};

struct FrameFit {
  std::string name;
  bool used = true;  // false: dropped (too few stars)
  Eigen::Matrix3d base_from_reference = Eigen::Matrix3d::Identity();
  std::vector<bool> inlier;  // per star of the frame
  int stars_used = 0;
  int stars_rejected = 0;
};

struct MultiFrameResult {
  SensorModel model = SensorModel::nominal(SensorModelType::kPhysical, {1, 1, 1.0});
  std::vector<bool> param_free;         // per model parameter
  Eigen::MatrixXd covariance;           // of the model parameters (their units); 0 where fixed
  bool covariance_ok = false;           // false: not computed or rank deficient
  std::vector<double> sigma_effect_px;  // per parameter: 1-sigma effect at the field edge, px
  std::vector<FrameFit> frames;
  int stars_used = 0;
  int outliers_rejected = 0;
  int rejection_rounds = 0;
  double rms_px = 0.0;      // in-sample RMS of the residual per axis, px (inliers)
  double chi_square = 0.0;  // of the inliers, with the given sigmas
  int degrees_of_freedom = 0;
  int solver_iterations = 0;
  bool converged = true;  // the last Ceres solve met a convergence tolerance
  std::vector<std::string> warnings;
  // Leading mode: the mounting the model was fitted with (the configured one, or the
  // measured one when the configured one contradicted the frames), the measured one (the
  // bootstrap; nullopt when not made) and the angle between measured and configured, rad.
  Eigen::Matrix3d base_from_head = Eigen::Matrix3d::Identity();
  std::optional<Eigen::Matrix3d> measured_base_from_head;
  double mounting_discrepancy_rad = 0.0;
  bool mounting_replaced = false;  // the configured mounting contradicted the frames
  // With estimate_time_offset: dt (s, > 0 = the base attitudes are late) and its 1-sigma.
  std::optional<double> time_offset_s;
  double time_offset_sigma_s = 0.0;
  // Leading frames with per-frame base attitudes (a rate, or not the identity): the covariance is
  // the frame-clustered (sandwich) one when that is larger (trace) than the one from the stars'
  // sigmas: an INS's error is common to the stars of a frame, which the star sigmas miss.
  bool frame_clustered_covariance = false;
};

// The mounting the leading frames imply for a model (see the header: Wahba per frame of the
// model's head directions against the frames' base directions, chordal mean over frames).
// nullopt when no frame has 2 stars with an image.
std::optional<Eigen::Matrix3d> measured_mounting(std::span<const CalibrationFrame> frames,
                                                 const SensorModel& model);

// Leading frames taken into the head frame of a head mounted by `base_from_head`: each
// ned_from_base becomes ned_from_head = ned_from_base base_from_head (so base_from_enu gives
// head_from_enu) and the base rate is expressed in head axes. What the fit, the statistics
// and the reports of a leading calibration see (MultiFrameResult::base_from_head).
std::vector<CalibrationFrame> frames_in_head(std::span<const CalibrationFrame> frames,
                                             const Eigen::Matrix3d& base_from_head);

// Throws InputError when no frame is usable, a frame does not fit the mode, the model is
// affine6/poly14 in leading mode with a non-identity nominal... (never: all models work), or
// there are fewer residuals than free parameters.
MultiFrameResult fit_multi_frame(std::span<const CalibrationFrame> frames,
                                 const MultiFrameOptions& options);

// The parameters held by default for a model in a mode (see the header comment).
std::vector<std::string> default_fixed_params(CalibrationMode mode, SensorModelType type);

// The attitude base_from_reference of one frame given a calibrated model (Wahba on the
// model's base directions of the measured pixels against the references). Optical frames.
Eigen::Matrix3d solve_frame_attitude(const CalibrationFrame& frame, const SensorModel& model);

// Per parameter of `model`: the change that moves a point at the field edge by 1 px (the
// scaling of every fit's parameters, above; also the set calibration's, head_set_fit.hpp).
std::vector<double> parameter_effect_scales(const SensorModel& model);

}  // namespace startrack::calib
