#pragma once
// The daemon's calibration manager: a CalibrationRequest starts the collection of matched
// stars from the live solved frames, then the multi-frame fit (core/calib) on the manager's
// own thread, validation against the acceptance limits, atomic persistence in the
// calibration directory and the swap of the model in use (through the apply callback).
// Every step is published through the status callback. DDS-free: plain types in, callbacks
// out (docs/calibration.md, "Remote calibration in the daemon").
//
// Threads. The manager owns two threads: a worker (waits for a collection to complete, then
// fits, validates, persists, applies) and a status thread (calls the status callback, in
// order, from a queue; no caller ever blocks on a slow status writer). The callbacks are
// called from those threads only: the status callback from the status thread, the apply
// callback from the worker (before APPLIED is published). They must not call back into the
// manager's submit()/stop().
//
// A rollback (spec.rollback_id set) is a request like any other, without the fit: submit()
// refuses it unless <calibration_dir>/<rollback_id>.json exists, reads back with its content
// id (calib::read_calibration_file), is for the commissioned detector, within the
// installation bound of the commissioned one and not already in use; it then collects its
// frames as a refit does and, on all of them (none was fitted with that model), must pass the
// refit's acceptance: held-out RMS bound, below accept_max_rms_ratio x the model in use,
// installation bound. It is applied through the same path as a refit (apply(): current.json,
// the apply callback, the model in use), calibration_id_new = rollback_id.
//
// One request at a time: a request while another runs is REJECTED (not queued) with a reason
// naming the running request; the running one is not disturbed. cancel() ends it.
//
// Acceptance is against the COMMISSIONED installation (limits.commissioned: the configured
// sensor model), never against the model in use, so that a chain of accepted requests cannot
// walk the installation away. Flood control counts per requester (every request) and the
// accepted requests of all requesters; a rejected request never counts against another
// requester.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/calib/calibration_run.hpp"
#include "core/calib/sensor_model.hpp"
#include "core/calib/validation.hpp"
#include "core/solve/calibration_frames.hpp"
#include "core/solve/frame_solver.hpp"
#include "daemon/calibration/calibration_request.hpp"
#include "daemon/calibration/calibration_store.hpp"

namespace startrack::daemon {

class CalibrationManager {
 public:
  using StatusCallback = std::function<void(const CalibrationStatusUpdate& status)>;
  using ApplyCallback = std::function<void(std::shared_ptr<const calib::SensorModel> model,
                                           const std::string& calibration_id)>;

  // Throws InputError when the limits are unusable (validate_limits) or the model is null.
  // Publishes IDLE with the id in use.
  CalibrationManager(CalibrationLimits limits, CalibrationConditions conditions,
                     std::shared_ptr<const calib::SensorModel> model_in_use,
                     std::string calibration_id_in_use, StatusCallback on_status,
                     ApplyCallback on_apply);
  ~CalibrationManager();  // stop()
  CalibrationManager(const CalibrationManager&) = delete;
  CalibrationManager& operator=(const CalibrationManager&) = delete;

  // Returns at once. True: accepted (COLLECTING published). False: REJECTED published with
  // the reason (request_problem, "busy with request ...", "flood: ...", "stopping",
  // "rollback: ..." naming the id).
  bool submit(const CalibrationRequestSpec& spec);

  // Ends the running request `request_id` (collecting: at once; fitting: at the fit's next
  // iteration): it ends FAILED "cancelled by '<requester>'". True when it was running; else
  // a REJECTED status for `request_id` says "cancel: ..." and nothing else changes. Anyone
  // who may send a request may cancel one (the same channel); the log names who did.
  bool cancel(const std::string& request_id, const std::string& requester);

  // Called by the daemon for every solved frame, in frame order, from its publisher thread,
  // with the frame's conditions as the solver used them (FrameInfo). Cheap: copies the
  // matched stars and the conditions under a mutex while COLLECTING (nothing otherwise).
  // Counts only VALID or DEGRADED solutions with a time and >= min_stars_per_frame stars
  // (leading mode: and a site, the frame's or the request's).
  void on_frame(const solve::FrameSolution& solution, const FrameInfo& info);

  // Cancels a running collection or fit (FAILED "cancelled"; the Ceres solve is stopped at
  // its next iteration), publishes what is queued and joins the threads. Idempotent.
  void stop();

  bool busy() const;  // a request is collecting, fitting or validating
  // The running request's id and requester ("" when none runs).
  std::string running_request_id() const;
  std::string running_requester() const;
  // Publishes the running request's last state again (nothing when none runs): after a
  // refusal published by someone else (CalibrationRouter), the status topic, which keeps the
  // last sample per sensor, ends on the running request's state.
  void republish_running_state();
  CalibrationStatusUpdate last_status() const;
  std::shared_ptr<const calib::SensorModel> model_in_use() const;
  std::string calibration_id_in_use() const;

  // The model in use changed by someone else (the set calibration applied every head's):
  // later requests start from it and compare against it. Publishes nothing.
  void adopt(std::shared_ptr<const calib::SensorModel> model, const std::string& calibration_id);

  // The calibration current in `dir` (calibration_store.hpp), for start-up.
  static std::optional<StoredCalibration> load_current(const std::filesystem::path& dir);

 private:
  struct Active {
    CalibrationRequestSpec spec;
    CalibrationState state = CalibrationState::kCollecting;
    std::vector<solve::MatchedFrame> frames;
    std::size_t frames_without_site = 0;  // leading mode: solved, but no site known yet
    // Leading mode: solved, but the configured base attitude source gave none for it.
    std::size_t frames_without_base_attitude = 0;
    astro::TwoPartJd first_tai;
    double elapsed_s = 0.0;
    bool collection_done = false;
    // Leading mode: frames [0, smoothed) have their smoothed base reference (or kept theirs).
    std::size_t smoothed = 0;
    std::chrono::steady_clock::time_point started;
    std::chrono::steady_clock::time_point last_progress;
    std::string cancelled_by;  // set by cancel(): the requester who cancelled it
    std::shared_ptr<const calib::SensorModel> rollback_model;  // a rollback: the stored model
  };

  void worker_loop();
  void status_loop();
  // Leading mode: the collected frames whose samples are complete (their mid-exposure more
  // than the smoothing's half window before `newest_tai`; all when `all`) get the smoothed
  // base reference (CalibrationConditions::smoothed_base_reference). Mutex held.
  void smooth_base_references_locked(Active& a, const astro::TwoPartJd& newest_tai, bool all);
  // Fit, validate, persist, apply; publishes fitting and validating and returns the final
  // state (the worker publishes it). Runs on the worker, no lock held.
  CalibrationStatusUpdate process(const CalibrationRequestSpec& spec,
                                  std::vector<solve::MatchedFrame> frames);
  // A rollback's validation and apply, instead of process()'s fit (same worker, no lock).
  CalibrationStatusUpdate process_rollback(const CalibrationRequestSpec& spec,
                                           std::vector<solve::MatchedFrame> frames,
                                           std::shared_ptr<const calib::SensorModel> target);
  // The stored model of a rollback request, or the reason it is refused ("rollback: ...").
  std::string rollback_problem_locked(const CalibrationRequestSpec& spec,
                                      std::shared_ptr<const calib::SensorModel>& model) const;
  // The acceptance of a model on held-out statistics, shared by a refit and a rollback: the
  // problems found (empty: accepted). With held-out frames whose base attitude carries a
  // covariance (an INS; calib::HeldOutConsistency): the arcsecond bound applies to what the
  // stars alone measure (`lens`) and the residuals through the INS must agree with their
  // predicted spread (`consistency`, chi-square at calib::kHeldOutFalseRefusalRate).
  std::vector<std::string> acceptance_problems(
      const calib::Table1Statistics& out_of_sample, const calib::Table1Statistics& before,
      const calib::SensorModel& model,
      const std::optional<calib::Table1Statistics>& lens = std::nullopt,
      const std::optional<calib::HeldOutConsistency>& consistency = std::nullopt) const;
  // The one apply path: current.json -> <calibration_dir>/<file_name>, the apply callback,
  // then the model in use. Throws InputError when current.json cannot be replaced.
  void apply(const std::string& file_name, std::shared_ptr<const calib::SensorModel> model,
             const std::string& calibration_id);
  // "flood: ..." when `spec` is over its requester's or the accepted-request limit, else "".
  // Counts the request against its requester.
  std::string flood_problem_locked(const CalibrationRequestSpec& spec,
                                   std::chrono::steady_clock::time_point now);
  // keep_time: a re-publication of a state (its time stays when it was entered).
  void publish_locked(CalibrationStatusUpdate update, bool keep_time = false);
  void publish(CalibrationStatusUpdate update);
  void publish_progress_locked(const Active& active);

  const CalibrationLimits limits_;
  const CalibrationConditions conditions_;
  const StatusCallback on_status_;
  const ApplyCallback on_apply_;

  mutable std::mutex mutex_;
  std::condition_variable work_cv_;
  std::condition_variable status_cv_;
  bool stopping_ = false;
  std::atomic<bool> cancel_fit_{false};  // stop(): polled by the running Ceres solve
  bool status_done_ = false;
  std::optional<Active> active_;
  std::optional<CalibrationStatusUpdate> active_last_;  // last published state of active_
  std::string cancel_reason_;                           // why cancel_fit_ was set
  std::map<std::string, std::deque<std::chrono::steady_clock::time_point>> requests_by_requester_;
  std::deque<std::chrono::steady_clock::time_point> accepted_times_;
  std::shared_ptr<const calib::SensorModel> commissioned_;
  std::string commissioned_id_;
  std::deque<CalibrationStatusUpdate> status_queue_;
  CalibrationStatusUpdate last_status_;
  std::shared_ptr<const calib::SensorModel> model_;
  std::string calibration_id_;

  std::thread worker_;
  std::thread status_thread_;
};

}  // namespace startrack::daemon
