#pragma once
// Calibration of a set of camera heads on one base (issue 16 item 3, docs/calibration.md,
// "Several heads: the set calibration"). Pure: no threads, no I/O, no clock.
//
// Frames: each head's calib::SensorModel maps pixels into its HEAD frame; v_base =
// base_from_head v_head (core/attitude/mounting.hpp). The set calibration estimates each
// head's installation as base_from_head = nominal_base_from_head * exp([c_h x]): c_h, the
// MOUNTING CORRECTION, a small rotation vector in the head frame (the sense of the simulator's
// "nominal mounting x misalignment").
//
// One joint Ceres fit over the simultaneous frames of all heads (epoch k = frames[k] of
// every head, taken at one instant):
//   optical mode  references in an apparent frame, one base attitude per epoch SHARED by all
//                 heads (no external reference: the stars of each head tie its installation
//                 to the others'), each head's lens and its mounting correction. Gauge: a
//                 rotation of every epoch's attitude is a rotation of all installations, so
//                 the REFERENCE HEAD's installation is held at its nominal (c_ref = 0); the
//                 other heads' corrections are their alignment RELATIVE to it.
//   leading mode  references in observed ENU with each epoch's known ned_from_base
//                 (leveled north-aligned, or a per-frame base attitude: CalibrationFrame::
//                 ned_from_base): the epoch attitudes are known, so every head's correction
//                 is free, the installation of the whole set on the base.
// Per head the physical model's detector rotation (rx, ry, rz) and principal point are held
// in both modes (they are the mounting correction again, to first order: the correction
// carries the installation); free by default: fx, fy, k1, k2, p1, p2 (k3 held as in
// multi_frame_fit.hpp). Residuals, robust loss, outlier rejection and parameter scaling as
// multi_frame_fit.hpp; the covariance (ceres::Covariance of the model and correction blocks,
// scaled by the reduced chi-square when above 1) gives the relative alignment's covariance.
//
// The relative alignment of head b to head a is compared gauge-free, as
// validation.hpp's installation angles: each head's CENTRE-RAY FRAME is the base direction of
// its detector-centre pixel's ray (z) and of the detector +x axis there (x); the alignment
// is the rotation taking b's centre-ray frame into a's, and its error a small rotation
// in b's centre-ray frame (tilt_x, tilt_y: the ray displaced towards b's +x, +y; roll: about
// the ray). With the principal point held at the detector centre (the default) that frame
// depends on the installation alone, so its covariance is the corrections'.
//
// run_head_set_calibration: the per-head optical calibration as today (calibration_run per
// head, on that head's fitted frames), then the joint fit started from those models, the same
// split of epochs into fitted and held-out ones for every head (CalibrationRunOptions::
// holdout_every on the epoch index), in- and out-of-sample statistics per head with the joint
// models, and ONE set record (head_set_record_json) that holds every head's calibration
// under one id: it applies as one unit or not at all.

#include <chrono>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/calib/calibration_data.hpp"
#include "core/calib/calibration_run.hpp"
#include "core/calib/multi_frame_fit.hpp"
#include "core/calib/sensor_model.hpp"
#include "core/calib/validation.hpp"

namespace startrack::calib {

struct HeadSetHead {
  std::string id;  // the head's id, named in every message
  Eigen::Matrix3d nominal_base_from_head = Eigen::Matrix3d::Identity();  // the design
  SensorModel initial = SensorModel::nominal(SensorModelType::kPhysical, {1, 1, 1.0});
  // One frame per epoch (index = epoch, the same count for every head); a frame with fewer
  // than min_stars_per_frame stars leaves the head out of that epoch.
  std::vector<CalibrationFrame> frames;
};

struct HeadSetOptions {
  // mode, loss, outlier rejection, min_stars_per_frame, solver time, cancellation; its
  // `initial` is ignored (each head has its own) and fixed_params apply to every head
  // (empty = the set defaults above).
  MultiFrameOptions fit;
  std::size_t reference_head = 0;  // optical mode: the head whose installation is held
};

struct HeadSetHeadFit {
  std::string id;
  SensorModel model = SensorModel::nominal(SensorModelType::kPhysical, {1, 1, 1.0});
  std::vector<bool> param_free;
  Eigen::MatrixXd covariance;  // of the model parameters (their units); 0 where held
  Eigen::Vector3d correction_rad = Eigen::Vector3d::Zero();      // c_h, head frame
  Eigen::Matrix3d base_from_head = Eigen::Matrix3d::Identity();  // nominal * exp([c_h x])
  std::vector<std::vector<bool>> inlier;  // per epoch, per star (false: outlier or unused)
  int stars_used = 0;
  double rms_px = 0.0;  // in-sample, per axis, inliers
};

struct HeadSetFit {
  CalibrationMode mode = CalibrationMode::kOptical;
  std::size_t reference_head = 0;
  std::vector<HeadSetHeadFit> heads;
  // Per epoch: its base attitude (optical: fitted; leading: the known one of its first
  // usable frame) and whether any head used it.
  std::vector<Eigen::Matrix3d> base_from_reference;
  std::vector<bool> epoch_used;
  // Covariance of all corrections (3 per head, head order; rad^2, head frames); the
  // reference head's rows are zero in optical mode.
  Eigen::MatrixXd correction_covariance;
  bool covariance_ok = false;
  int stars_used = 0;
  int outliers_rejected = 0;
  double rms_px = 0.0;
  double chi_square = 0.0;
  int degrees_of_freedom = 0;
  bool converged = true;
  std::vector<std::string> warnings;
};

// Throws InputError naming the head or frame: no heads (one head is allowed: in leading mode
// it is a single head's installation fit), heads with different epoch counts, a nominal
// installation that is not a proper rotation, a model that is not physical, frames that do not fit
// the mode, a reference head out of range, a head sharing no epoch with the reference head
// (optical), too few stars for the free parameters, solver failure, cancellation.
HeadSetFit fit_head_set(std::span<const HeadSetHead> heads, const HeadSetOptions& options);

// The centre-ray frame of a head (see above): columns x, y, z in the BASE frame.
Eigen::Matrix3d centre_ray_frame(const SensorModel& model, const Eigen::Matrix3d& base_from_head);

// The relative alignment of head b to head a: centre_ray_a^T centre_ray_b (a rotation).
Eigen::Matrix3d relative_alignment(const HeadSetFit& fit, std::size_t a, std::size_t b);
// Its covariance, rad^2, as a small rotation in b's centre-ray frame (tilt_x, tilt_y, roll),
// from the corrections' covariance (the components of alignment_error_rad).
Eigen::Matrix3d relative_alignment_covariance(const HeadSetFit& fit, std::size_t a, std::size_t b);
// The small rotation taking `truth` into `estimate` (both a-from-b alignments): estimate =
// truth exp([e x]), e in b's centre-ray frame (about its x and y axes: tilts of the ray;
// about the ray: roll), rad.
Eigen::Vector3d alignment_error_rad(const Eigen::Matrix3d& estimate, const Eigen::Matrix3d& truth);

// A leading-mode frame seen from a head mounted base_from_head: its known attitude made the
// head's (ned_from_head = ned_from_base base_from_head), as the set calibration validates a
// head on it; an optical frame is returned as it is.
CalibrationFrame frame_in_head(CalibrationFrame frame, const Eigen::Matrix3d& base_from_head);

// A head's set calibration as one sensor model for a head mounted at its NOMINAL
// installation: the physical `model` whose directions are turned by the mounting correction
// nominal_base_from_head^T base_from_head (its rx, ry, rz take it; every other parameter
// kept), so that nominal_base_from_head * result(pixel) = base_from_head * model(pixel). This
// is how the daemon, whose heads keep their configured mounting, applies a set record (the
// installation in the model's rotation, as a single head's leading calibration carries it).
// Throws InputError when `model` is not physical or a matrix is not a proper rotation.
SensorModel model_with_mounting(const SensorModel& model,
                                const Eigen::Matrix3d& nominal_base_from_head,
                                const Eigen::Matrix3d& base_from_head);

struct HeadSetRun {
  std::vector<std::size_t> fitted;          // epoch indices
  std::vector<std::size_t> held_out;        // epoch indices
  std::vector<CalibrationRun> per_head;     // each head's own calibration_run (fitted epochs)
  HeadSetFit fit;                           // the joint fit on the fitted epochs
  std::vector<Table1Statistics> in_sample;  // per head, the joint model, fitted epochs
  std::vector<std::optional<Table1Statistics>> out_of_sample;  // per head, held-out epochs
};

struct HeadSetRunOptions {
  HeadSetOptions set;
  std::size_t holdout_every = 0;  // on the epoch index, as CalibrationRunOptions
};

HeadSetRun run_head_set_calibration(std::span<const HeadSetHead> heads,
                                    const HeadSetRunOptions& options);

// The set record: {"format": "startrack-head-set-calibration-1", "id" (calibration_content_id
// of the rest), created_utc, software_version, mode, reference_head, heads: [{id, model,
// params (name: value), param_free, covariance, base_from_head (3 rows),
// mounting_correction_arcsec, in_sample, out_of_sample (Table 1 sets)}], relative_alignment:
// [{head, to, tilt_x/tilt_y/roll arcsec and their 1-sigma}], joint: {stars_used, rms_px,
// chi_square, degrees_of_freedom, outliers_rejected, covariance_ok}, warnings}.
nlohmann::json head_set_record_json(const HeadSetRun& run,
                                    std::chrono::system_clock::time_point created,
                                    const std::string& software_version);

// A set record read back: what applying it installs, every head or none.
struct HeadSetRecordHead {
  std::string id;
  SensorModel model = SensorModel::nominal(SensorModelType::kPhysical, {1, 1, 1.0});
  Eigen::Matrix3d base_from_head = Eigen::Matrix3d::Identity();
};
struct HeadSetRecord {
  std::string id;
  std::string mode;
  std::string reference_head;
  std::vector<HeadSetRecordHead> heads;
};

// Parses and validates a set record as a whole: throws InputError naming `source` and the
// first problem (format, missing field, a head's model or parameters, an installation that
// is not a proper rotation, two heads with one id, an id that does not match the content),
// so a set record is taken entirely or not at all.
HeadSetRecord head_set_record_from_json(const nlohmann::json& document, const std::string& source);

}  // namespace startrack::calib
