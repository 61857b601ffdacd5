#pragma once
// The daemon's calibration of the whole head set (issue 16 item 3; docs/calibration.md,
// "Remote requests of one head or of the set"): a request with head "" on a sensor of two
// heads or more. It collects SIMULTANEOUS frames of all heads (epochs, pair_epochs), runs the
// one set calibration of core/calib (run_head_set_calibration: each head's own calibration,
// then the joint fit of the heads' relative alignment, optical mode, or of the whole set on
// the base, leading mode), validates every head on the held-out epochs as the core splits
// them, writes the ONE set record (head_set_record_json plus the request's provenance) and
// applies every head's new model AS ONE UNIT: one call of the apply callback with all models
// (the daemon swaps them under one lock) or none at all.
//
// A head's new model is its set calibration at the head's configured (nominal) mounting
// (calib::model_with_mounting): the head keeps its configured mounting, its model's rotation
// carries the installation the set found, as a single head's leading calibration does.
//
// Acceptance, every head (any head refused refuses the set, naming the head and why): the
// held-out RMS bound, below accept_max_rms_ratio x that head's model in use on the same
// held-out frames, its installation within accept_max_installation_change_arcsec of its
// COMMISSIONED (configured) model; the joint fit converged with a full-rank covariance.
//
// Files: <set dir>/<id>.json (every set record, dry runs included, the id its content's),
// <set dir>/current.json -> the set record in use (make_current: one rename is the commit
// point), <set dir>/current.history. A rollback (spec.rollback_id) of a set record validates
// every head's stored model on the collected epochs (all of them: none was fitted with it)
// and restores all heads together.
//
// Threads: one worker (waits for the collection, fits, validates, persists, applies); the
// status callback is called, under the manager's mutex, from the worker, from
// submit()/cancel()'s caller and from on_frame() (progress; the daemon's status publisher is
// thread-safe); on_frame() from each head's publisher thread. The callbacks must not call
// back into this manager.
//
// Not served for the set (refused by name): installation_only, estimate_time_offset, models
// other than physical. No flood count of its own: one request at a time (the router refuses
// a set request while a head's runs and the reverse).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include "core/calib/head_set_fit.hpp"
#include "core/calib/sensor_model.hpp"
#include "core/solve/calibration_frames.hpp"
#include "core/solve/frame_solver.hpp"
#include "daemon/calibration/calibration_manager.hpp"
#include "daemon/calibration/calibration_request.hpp"

namespace startrack::daemon {

// Frames of several heads paired into epochs of simultaneous frames. times_s[h]: head h's
// frame times (s, one origin for all heads, ascending). In the order of head 0's frames,
// each is paired with the nearest not yet used frame of every other head whose time is
// within tolerance_s of it; an epoch needs a frame of every head (head 0's frame is left
// out otherwise). Returns, per epoch, the index of its frame in each head's list.
std::vector<std::vector<std::size_t>> pair_epochs(const std::vector<std::vector<double>>& times_s,
                                                  double tolerance_s);

// The pairing tolerance of collected frames: half the shortest frame period of the heads
// (each head's median interval between its frames); `fallback_s` while a head has fewer than
// two frames. Frames of different heads that close in time are taken as one instant.
double epoch_tolerance_s(const std::vector<std::vector<double>>& times_s, double fallback_s);

class HeadSetManager {
 public:
  struct Head {
    std::string id;
    Eigen::Matrix3d nominal_base_from_head = Eigen::Matrix3d::Identity();  // its `mounting`
    std::shared_ptr<const calib::SensorModel> commissioned;                // its configured model
    std::string commissioned_id;
  };
  struct HeadModel {
    std::shared_ptr<const calib::SensorModel> model;
    std::string calibration_id;
  };
  using StatusCallback = CalibrationManager::StatusCallback;
  // Every head's model in use now (head order), from the heads' own managers.
  using ModelsInUse = std::function<std::vector<HeadModel>()>;
  // Installs every head's model (head order) under the one set id. Must not throw.
  using ApplyCallback =
      std::function<void(const std::vector<std::shared_ptr<const calib::SensorModel>>& models,
                         const std::string& set_id)>;

  // limits: acceptance and collection bounds as a head's (limits.calibration_dir = the set
  // dir; limits.commissioned unused: each head's own). Throws InputError for fewer than two
  // heads, a head without its commissioned model, or unusable limits.
  HeadSetManager(CalibrationLimits limits, CalibrationConditions conditions,
                 std::vector<Head> heads, std::string set_id_in_use, ModelsInUse models_in_use,
                 StatusCallback on_status, ApplyCallback on_apply);
  ~HeadSetManager();  // stop()
  HeadSetManager(const HeadSetManager&) = delete;
  HeadSetManager& operator=(const HeadSetManager&) = delete;

  // Returns at once: true accepted (COLLECTING published), false REJECTED published with the
  // reason (request_problem, "set calibration: ..." for what a set cannot do, "busy ...",
  // "rollback: ...").
  bool submit(const CalibrationRequestSpec& spec);
  // As CalibrationManager::cancel.
  bool cancel(const std::string& request_id, const std::string& requester);
  // A solved frame of head `head_index`; copied while collecting (usable as for a head:
  // VALID or DEGRADED, a time, >= min_stars_per_frame stars; leading: a site).
  void on_frame(std::size_t head_index, const solve::FrameSolution& solution,
                const FrameInfo& info);
  void stop();  // idempotent

  bool busy() const;
  std::string running_request_id() const;
  std::string running_requester() const;
  void republish_running_state();
  std::string set_id_in_use() const;

 private:
  struct Collected {
    double t_s = 0.0;  // TAI seconds since the first frame of the request, any head
    solve::MatchedFrame frame;
  };
  struct Active {
    CalibrationRequestSpec spec;
    CalibrationState state = CalibrationState::kCollecting;
    std::vector<std::vector<Collected>> frames;  // per head
    std::size_t epochs = 0;                      // paired so far
    bool have_origin = false;
    astro::TwoPartJd origin_tai;
    double elapsed_s = 0.0;
    bool collection_done = false;
    std::chrono::steady_clock::time_point started;
    std::chrono::steady_clock::time_point last_progress;
    std::string cancelled_by;
    std::optional<calib::HeadSetRecord> rollback;  // a rollback: the stored set record
  };
  // The epochs of the collected frames: per epoch, per head, the frame's index; the pairing
  // tolerance used in `tolerance_s` (when given). Mutex held.
  std::vector<std::vector<std::size_t>> epochs_locked(const Active& a, double* tolerance_s) const;
  void worker_loop();
  CalibrationStatusUpdate process(const CalibrationRequestSpec& spec,
                                  std::vector<std::vector<solve::MatchedFrame>> epochs,
                                  double tolerance_s);
  CalibrationStatusUpdate process_rollback(const CalibrationRequestSpec& spec,
                                           std::vector<std::vector<solve::MatchedFrame>> epochs,
                                           const calib::HeadSetRecord& record);
  // The acceptance problems of head h's new model (empty: accepted).
  std::vector<std::string> head_problems(std::size_t h, const calib::Table1Statistics& t_out,
                                         const calib::Table1Statistics& t_before,
                                         const calib::SensorModel& model) const;
  // Makes the set record current and applies every model (the one apply path).
  void apply(const std::string& id, std::vector<std::shared_ptr<const calib::SensorModel>> models);
  std::string rollback_problem(const CalibrationRequestSpec& spec,
                               std::optional<calib::HeadSetRecord>& record) const;
  void publish_locked(CalibrationStatusUpdate update, bool keep_time = false);
  void publish(CalibrationStatusUpdate update);
  void publish_progress_locked(const Active& a);

  const CalibrationLimits limits_;
  const CalibrationConditions conditions_;
  const std::vector<Head> heads_;
  const ModelsInUse models_in_use_;
  const StatusCallback on_status_;
  const ApplyCallback on_apply_;

  mutable std::mutex mutex_;
  std::condition_variable work_cv_;
  bool stopping_ = false;
  std::atomic<bool> cancel_fit_{false};
  std::string cancel_reason_;
  std::optional<Active> active_;
  std::optional<CalibrationStatusUpdate> active_last_;
  std::string set_id_;
  std::thread worker_;
};

}  // namespace startrack::daemon
