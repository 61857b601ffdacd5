#pragma once
// One calibration run: the split of the calibration frames into fitted and held-out ones,
// the multi-frame fit (multi_frame_fit.hpp), the in- and out-of-sample statistics
// (validation.hpp) and the calibration record with its statistics under ONE set of keys.
// `startrack calibrate` and the daemon's remote calibration both calibrate through it; the
// CLI keeps its files, options and printing, the daemon its thread, limits, acceptance and
// persistence. Pure: no threads, no I/O, no clock (the creation time is given).
//
// Statistics of a record (docs/calibration.md, "Calibration file"):
//   in_sample            the inlier stars of the fitted frames, with each frame's fitted
//                        attitude (leading: the known base attitude)
//   out_of_sample        the held-out frames (optical: each frame's attitude solved from its
//                        own stars with the calibrated model); only when frames are held out
//   before_out_of_sample the model in use before, on the same held-out frames (when given)
//   installation_change_arcsec      the calibrated installation relative to the model before
//   installation_vs_nominal_arcsec  relative to the nominal model, with 1-sigma (physical
//                                   model, covariance computed)
//   rms_px, stars_used, outliers_rejected, chi_square, degrees_of_freedom, covariance_ok
// Each Table 1 set: label, count, ra / dec / ra_cosdec / angle {largest_abs_arcsec,
// mean_abs_arcsec, rms_arcsec}, total_sigma_arcsec (seed eq. 10), total_true_rms_arcsec.
// Files written before this key set (the CLI's `stars`, `largest_arcsec`,
// `total_sigma_arcsec_eq10`) are still read by table1_statistics_from_json.

#include <chrono>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/calib/calibration_data.hpp"
#include "core/calib/calibration_file.hpp"
#include "core/calib/multi_frame_fit.hpp"
#include "core/calib/sensor_model.hpp"
#include "core/calib/validation.hpp"

namespace startrack::calib {

// Held-out leading frames whose base attitude carries a covariance (an INS's stated sigmas):
// their residuals scored through the INS's attitude are dominated by the INS's noise, so
// they are judged against their predicted spread instead of an arcsecond bound. Per frame,
// the residual of each star (the model's head direction of its pixel minus the reference's
// head direction through the frame's base attitude, the fitted time offset applied, in the
// tangent plane of the reference: 2 components, rad) has the covariance
//   S = sigma^2 I  +  J (C_base + C_fit) J^T,   sigma = sigma_px / focal_length_px,
// J_i = E_i^T [h_i]x (a rotation of the head's attitude moves every star of the frame
// together), C_base the frame's base covariance in head axes, C_fit the fitted
// installation's rotation covariance (from the parameter covariance; zero when there is none:
// a stored model); sigma is scaled up by star_noise_scale when the stars' own scatter exceeds
// it (their scatter is the arcsecond bound's, on held_out_lens_statistics: so a wrong lens is
// refused there, a wrong installation here). chi_square = sum over frames of r^T S^-1 r with 2 n
// degrees of freedom; a calibration agreeing with the INS within the stated noise stays below the
// (1 - kHeldOutFalseRefusalRate) quantile (Wilson-Hilferty) but for that rate. A wrong
// installation adds its error to every frame's attitude: chi_square beyond the bound.
inline constexpr double kHeldOutFalseRefusalRate = 1e-3;
struct HeldOutConsistency {
  int frames = 0;
  int stars = 0;
  double chi_square = 0.0;
  int degrees_of_freedom = 0;
  double normalised_rms = 0.0;    // sqrt(chi_square / degrees_of_freedom)
  double chi_square_bound = 0.0;  // the (1 - kHeldOutFalseRefusalRate) quantile
  // sigma's factor: sqrt of the stars' own reduced chi-square (each frame's best rotation
  // removed) when above 1, else 1
  double star_noise_scale = 1.0;
  bool consistent() const { return chi_square <= chi_square_bound; }
};

// The (1 - rate) quantile of the chi-square distribution with `dof` degrees of freedom
// (Wilson-Hilferty; within 0.5 % for dof >= 10), rate clamped to [1e-6, 0.02].
double chi_square_quantile(int dof, double rate);

struct CalibrationRunOptions {
  MultiFrameOptions fit;  // mode, starting model (its type is fitted), held parameters, ...
  // Every holdout_every-th frame (index k with k % n == n - 1) is held out; 0 or 1 = none.
  std::size_t holdout_every = 0;
  // The model in use before: its held-out statistics and the installation change.
  std::optional<SensorModel> before;
};

// The installation of a calibrated physical model against another, with its 1-sigma
// (propagated from the parameter covariance), rad.
struct InstallationComparison {
  InstallationAngles angles;
  Eigen::Vector3d sigma_rad = Eigen::Vector3d::Zero();  // tilt_x, tilt_y, roll
};

struct CalibrationRun {
  std::vector<std::size_t> fitted;    // indices into the input frames, in order
  std::vector<std::size_t> held_out;  // likewise
  MultiFrameResult fit;               // fit.frames[i] is frames[fitted[i]]
  Table1Statistics in_sample;
  std::optional<Table1Statistics> out_of_sample;          // when frames are held out
  std::optional<Table1Statistics> before_out_of_sample;   // with a model before and held-out frames
  std::optional<InstallationAngles> installation_change;  // fit.model vs the model before
  std::optional<InstallationComparison> installation_vs_nominal;  // physical, covariance ok
  // With held-out frames whose base attitude carries a covariance (held_out_lens_statistics,
  // held_out_consistency): what the stars alone measure, and the agreement with the INS.
  std::optional<Table1Statistics> out_of_sample_lens;
  std::optional<HeldOutConsistency> out_of_sample_consistency;
  std::optional<Table1Statistics> before_out_of_sample_lens;  // the model before, likewise
};

// Installation only (`startrack calibrate --installation-only`, CalibrationRequest
// installation_only): every parameter but the physical model's installation angles (rx, ry,
// rz) added to fit.fixed_params, the lens held at its starting values. Throws InputError
// naming `option` unless fit.mode is leading and `type` the physical model.
void hold_all_but_installation(MultiFrameOptions& fit, SensorModelType type,
                               const std::string& option);

// True when frame `index` is held out (see CalibrationRunOptions::holdout_every).
bool is_held_out(std::size_t index, std::size_t holdout_every);

// Splits, fits and evaluates. Throws InputError as fit_multi_frame does (no usable frame,
// too few stars, cancelled, solver failure).
CalibrationRun run_calibration(std::span<const CalibrationFrame> frames,
                               const CalibrationRunOptions& options);

// The Table 1 statistics of `model` on `frames` (optical frames: each frame's attitude solved
// from its own stars with `model`; leading frames: their known base attitude).
Table1Statistics held_out_statistics(std::span<const CalibrationFrame> frames,
                                     const SensorModel& model);

// As held_out_statistics, but each leading frame whose base attitude carries a covariance is
// scored with its attitude from its own stars (Wahba with `model`, starting from the base
// attitude): what the stars alone measure, the lens, free of the INS's noise. Other frames
// as held_out_statistics.
Table1Statistics held_out_lens_statistics(std::span<const CalibrationFrame> frames,
                                          const SensorModel& model);

// The consistency (above) of the leading frames among `frames` (in the head frame:
// frames_in_head, the fitted time offset applied: frames_with_time_offset) that carry a base
// covariance; nullopt when none does. fit_rotation_rad2: C_fit in head axes
// (installation_rotation_covariance).
std::optional<HeldOutConsistency> held_out_consistency(std::span<const CalibrationFrame> frames,
                                                       const SensorModel& model,
                                                       const Eigen::Matrix3d& fit_rotation_rad2);

// Leading frames with a base rate, their base attitude moved by a time offset (s, > 0 = the
// base attitudes' time stamps late) as the fit moves it (multi_frame_fit.hpp, "Time offset",
// here as a rotation): run_calibration scores every frame so when the offset was fitted.
std::vector<CalibrationFrame> frames_with_time_offset(std::span<const CalibrationFrame> frames,
                                                      double time_offset_s);

// The fitted installation's covariance as a rotation vector in head axes (rad^2), from
// installation_covariance: tilt_x = w_y, tilt_y = -w_x, roll = w_z. Zero for a model other
// than the physical one or without a covariance.
Eigen::Matrix3d installation_rotation_covariance(const MultiFrameResult& fit);

// The record of a run: model, free parameters, covariance, warnings and the statistics
// above; created_utc from `created` (format_created_utc). The caller adds the provenance,
// then calls finalize_record.
CalibrationRecord calibration_record(const CalibrationRun& run, CalibrationMode mode,
                                     std::chrono::system_clock::time_point created,
                                     const std::string& software_version);

// "2026-12-21T23:14:05.123Z": the one format of a record's creation time (UTC, ms).
std::string format_created_utc(std::chrono::system_clock::time_point t);

// One Table 1 set as JSON (the keys above), labelled in-sample or out-of-sample by the caller.
nlohmann::json to_json(const Table1Statistics& statistics, const std::string& label);

// Reads a Table 1 set written with the current keys or with the CLI's former keys
// (`stars`, `largest_arcsec`, `total_sigma_arcsec_eq10`; no `angle`, left zero). Throws
// InputError naming `source` and the missing key.
Table1Statistics table1_statistics_from_json(const nlohmann::json& j, const std::string& source);

// Per frame, its conditions as recorded in the provenance: the calibration-frames JSON of the
// frame (frames_json.hpp) without its stars, with "stars" (count) and "held_out".
nlohmann::json frames_provenance(std::span<const CalibrationFrame> frames,
                                 std::size_t holdout_every);

}  // namespace startrack::calib
