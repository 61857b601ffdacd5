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
};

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
