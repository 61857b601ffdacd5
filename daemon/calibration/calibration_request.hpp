#pragma once
// The plain C++ side of the daemon's remote calibration (no DDS here): the request as the
// manager takes it, the status it publishes (mirroring idl/startrack.idl CalibrationStatus),
// the acceptance limits from the daemon's settings and the configured observing conditions.
// The DDS adapter converts CalibrationRequest / CalibrationStatus to and from these.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "core/astro/site.hpp"
#include "core/astro/time_scales.hpp"
#include "core/attitude/base_attitude_series.hpp"
#include "core/calib/multi_frame_fit.hpp"
#include "core/calib/sensor_model.hpp"
#include "core/solve/calibration_frames.hpp"
#include "core/solve/frame_solver.hpp"

namespace startrack::daemon {

// idl/startrack.idl CalibrationState, same order.
enum class CalibrationState {
  kIdle,
  kCollecting,  // progress = frames collected / frames wanted (or time / duration)
  kFitting,
  kValidating,
  kApplied,    // the new model is in use (calibration_id_in_use = calibration_id_new)
  kRejected,   // the request, or the fit at validation, failed acceptance: see reason
  kFailed,     // the fit could not run, collection timed out or was cancelled: see reason
  kDryRunDone  // fitted and validated, not applied and not made current
};
// "idle", "collecting", "fitting", "validating", "applied", "rejected", "failed",
// "dry_run_done".
const char* to_string(CalibrationState state);

// One calibration request (idl CalibrationRequest without the sensor id).
struct CalibrationRequestSpec {
  std::string request_id;  // chosen by the requester, echoed in every status
  std::string requester;   // person or system, for the log and the provenance
  calib::CalibrationMode mode = calib::CalibrationMode::kLeading;
  std::string model = "physical";  // "affine6", "poly14" or "physical"
  std::uint32_t frames = 0;        // frames to collect; 0 = by duration_s
  double duration_s = 0.0;         // collect for this long (frame time); 0 = by frames
  // (both given: whichever is reached first ends the collection)
  std::optional<astro::Site> site;        // instead of the configured site
  std::optional<astro::Weather> weather;  // instead of the configured weather
  std::optional<double> dut1_s;           // instead of the configured UT1 - UTC, s
  bool dry_run = false;                   // fit and validate only
  // Not empty: no fit; make the stored calibration <calibration_dir>/<rollback_id>.json
  // current again (`model` ignored), once it passes the same validation on the frames this
  // request collects (see CalibrationManager::submit).
  std::string rollback_id;
  // Leading mode with per-frame base attitudes: also fit a constant time offset of the base
  // attitudes (calib::MultiFrameOptions::estimate_time_offset).
  bool estimate_time_offset = false;
  // Leading mode, physical model: the installation angles only, the lens held
  // (calib::hold_all_but_installation).
  bool installation_only = false;
  // Which head: "" = the sensor (one head: that head; several heads: the whole set), else a
  // configured head's id, that head alone (CalibrationRouter routes by it).
  std::string head;
};

// The overrides a request gives, for the log, the status and the provenance: "site",
// "weather", "dut1" joined by ',' in that order, "" for none.
std::string overrides_of(const CalibrationRequestSpec& spec);

// True for a name calib::calibration_content_id makes ("cal-" and 16 lower-case hex digits):
// the only rollback ids taken (never a path).
bool is_calibration_id(const std::string& id);

// A collected frame with the request's own site, weather and DUT1 where it gives them.
solve::MatchedFrame with_request_overrides(solve::MatchedFrame frame,
                                           const CalibrationRequestSpec& spec);

// The calibration frame of the request's mode (leading or optical) from a collected frame,
// the request's overrides applied: the one conversion of every daemon calibration, a head's
// and the set's.
calib::CalibrationFrame request_calibration_frame(const solve::MatchedFrame& frame,
                                                  const CalibrationRequestSpec& spec);

// One published state (idl CalibrationStatus without the sensor id).
struct CalibrationStatusUpdate {
  std::string request_id;  // "" for the idle state at start-up
  CalibrationState state = CalibrationState::kIdle;
  double progress = 0.0;  // 0..1 while collecting; 1 after
  std::uint32_t frames_collected = 0;
  std::uint32_t frames_wanted = 0;  // the request's frames (0 when by duration only)
  std::uint32_t stars_used = 0;
  std::uint32_t stars_rejected = 0;            // outliers rejected by the fit
  double rms_in_sample_rad = 0.0;              // total RMS of the fitted frames' inlier stars
  double rms_out_of_sample_rad = 0.0;          // new model, held-out frames
  double rms_before_rad = 0.0;                 // model in use before, the same held-out frames
  std::string calibration_id_in_use;           // after this state
  std::string calibration_id_new;              // produced by this request ("" if none)
  std::string model;                           // the model type requested
  std::chrono::system_clock::time_point time;  // when the state was entered
  std::string reason;                          // why rejected/failed; warnings of the fit otherwise
  std::string requester;  // who asked (the request's requester; "" for the idle state)
  std::string overrides;  // overrides_of(the request): "" none, else e.g. "site,dut1"
  // What the state concerns: the head's id (its manager's calibration), "" the sensor (one
  // head's, or the set's with several heads).
  std::string head;
};

// The fields every state of a request carries (its id, state, frames wanted, model,
// requester and overrides); the manager adds the rest.
CalibrationStatusUpdate status_of(const CalibrationRequestSpec& spec, CalibrationState state);

// Limits and acceptance criteria, from the daemon's settings.
struct CalibrationLimits {
  std::uint32_t max_frames = 2000;  // larger requests: "huge frame count"
  double max_duration_s = 3600.0;   // larger duration_s rejected; the wall-clock bound of
                                    // a collection is the smaller of it and max_collection_s
  std::uint32_t min_frames = 8;     // fewer requested frames rejected; fewer collected: failed
  std::uint32_t holdout_every = 4;  // every n-th collected frame is held out (>= 2)
  std::uint32_t min_stars_per_frame = 5;  // a solved frame with fewer matched stars is skipped
  double accept_max_rms_out_of_sample_arcsec = 5.0;  // held-out total RMS bound
  // New held-out RMS must be below this times the old model's on the same frames (1.0:
  // strictly better; a little above 1 lets an equally good refit of a good model through).
  double accept_max_rms_ratio = 1.0;
  // Bound on the change of the installation (centre-ray tilt and roll) against the
  // COMMISSIONED installation (`commissioned` below), not the model in use: a chain of
  // requests cannot walk the installation away by this much each.
  double accept_max_installation_change_arcsec = 600.0;
  // The installation the operator commissioned: the configured sensor model (sensor_model
  // in the daemon's configuration). Null: the model in use when the manager starts.
  std::shared_ptr<const calib::SensorModel> commissioned;
  std::string commissioned_id;  // for messages and provenance ("" with commissioned null)
  // Leading mode: a request's own site, weather or DUT1 is refused unless this is set
  // (calibration.allow_request_overrides): the conditions of a leading fit decide the
  // installation it finds, so they come from the daemon's own configuration or sources.
  bool allow_request_overrides = false;
  // Wall-clock bound of any collection, s (calibration.max_collection_s): a request that has
  // not collected its frames or duration by then fails, and the manager is free again.
  double max_collection_s = 900.0;
  // Wall-clock bound of the whole fit (split over its rejection rounds); a fit stopped by it
  // is rejected as not converged.
  double max_fit_time_s = 60.0;
  // Flood control, per requester and by outcome: more than this many requests from one
  // requester in the last minute are rejected "flood" (that requester only); more than this
  // many ACCEPTED requests in the last minute, from anyone, too. Rejected requests of one
  // requester never lock out another.
  std::uint32_t max_requests_per_minute = 6;
  double progress_max_rate_hz = 5.0;      // collecting updates at most this often
  std::filesystem::path calibration_dir;  // where calibrations are written
};

// What the configuration promises about the frames' conditions, to check a request before
// any frame arrives. The conditions themselves come with each frame (FrameInfo).
struct CalibrationConditions {
  // A static site is configured, or position.from_dds gives one (ShipPosition): frames can
  // have a site, so a leading request without its own site is accepted.
  bool site_available = false;
  // The head's configured mounting (settings `mounting`): a leading calibration fits the
  // installation error on top of it (and reports a contradiction, calib::MultiFrameOptions).
  Eigen::Matrix3d base_from_head = Eigen::Matrix3d::Identity();
  // The base reference a collected leading frame is calibrated with: the INS samples smoothed
  // about its mid-exposure (UTC, POSIX ns; base_attitude.calibration_half_window_s), asked for
  // once the samples after it have arrived; nullopt = keep the frame's own (interpolated).
  // Empty: no base attitude source.
  std::function<std::optional<attitude::BaseReference>(std::int64_t utc_ns)>
      smoothed_base_reference{};
  double smoothing_half_window_s = 0.0;  // how long after a frame its samples are complete
};

// What the daemon knows of a frame besides its solution: its conditions exactly as the
// solver used them (time scales with the IERS table's or the configured DUT1, polar motion,
// the site current at that frame, the weather). A request's site, weather or DUT1 override
// them for its calibration.
struct FrameInfo {
  std::string name;                   // e.g. "frame 1234", for messages and provenance
  solve::FrameConditions conditions;  // no time: the frame is not used
};

// Wire strings: request_id is 1..40 characters of [A-Za-z0-9._:-]; requester 1..64
// printable ASCII characters (space to '~'). "" when `spec` satisfies both, else the reason
// (the offending value escaped by escape_for_log).
std::string identity_problem(const CalibrationRequestSpec& spec);

// A foreign string made safe for one log line: printable ASCII (space to '~') stays, a
// backslash is doubled, newline, carriage return and tab become \n \r \t, any other byte
// \xHH; cut after `max_chars` input bytes with "..." appended. The one function through
// which the daemon logs a string that came from the wire.
std::string escape_for_log(std::string_view text, std::size_t max_chars = 160);

// Why `spec` cannot be run with `limits` and `conditions` ("" = it can). Checks the content
// only (not whether another request runs, nor the request rate): identity_problem, unknown
// model (a rollback: a rollback_id that is not "cal-" and 16 hex digits; its model is not
// checked), neither frames nor duration, frames > max_frames ("huge frame count"), frames below
// min_frames, duration negative, non-finite or above max_duration_s, site or weather override
// non-finite or out of range, |dut1_s| > 0.9 s, leading mode without any site (neither the
// request's nor conditions.site_available), and last, a leading request with a (valid) site,
// weather or DUT1 override when limits.allow_request_overrides is off.
std::string request_problem(const CalibrationRequestSpec& spec, const CalibrationLimits& limits,
                            const CalibrationConditions& conditions);

// Throws InputError naming the field when the limits themselves are unusable (holdout_every
// < 2, min_frames < holdout_every, non-positive or non-finite bounds, empty calibration_dir).
void validate_limits(const CalibrationLimits& limits);

}  // namespace startrack::daemon
