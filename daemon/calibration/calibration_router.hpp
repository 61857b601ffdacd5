#pragma once
// The daemon's remote calibration of one head or of the set (issue 16 item 3;
// docs/calibration.md, "Remote requests of one head or of the set"): one CalibrationManager per
// head, each with that head's own limits (its commissioned model), conditions (its own
// mounting, base_from_head), model in use, calibration directory and apply callback (that
// head's model slot only), and a router that gives each request to the head it names.
//
// CalibrationRequestSpec::head:
//   a configured head's id  that head alone (its manager);
//   ""                      the sensor: with one head that head; with several heads the whole
//                           SET (HeadSetManager: simultaneous frames of all heads, one joint
//                           fit, every head's model applied as one unit). Without a set
//                           (Set::dir empty) it is refused naming the heads, so that a request
//                           without a head never calibrates one head by surprise.
// An unknown head is refused with its name and the configured ids. One request at a time for
// the whole sensor: a request while any head's request runs is refused naming the running
// request and its head (not queued), as the manager refuses its own second request.
//
// Statuses: every state a head's manager publishes carries the head's id
// (CalibrationStatusUpdate::head; "" for the implicit head of a configuration without a
// `heads:` list); the router's own refusals carry the request's head.
//
// Threads: submit() and cancel() from one thread (the daemon's wire thread); on_frame() from
// each head's publisher thread (a head's frames in its order); the callbacks as
// CalibrationManager says (the status callback from the managers' status threads and from
// the submit()/cancel() caller).

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/calib/sensor_model.hpp"
#include "core/solve/frame_solver.hpp"
#include "daemon/calibration/calibration_manager.hpp"
#include "daemon/calibration/calibration_request.hpp"
#include "daemon/calibration/head_set_manager.hpp"

namespace startrack::daemon {

class CalibrationRouter {
 public:
  struct Head {
    std::string id;                    // the head's id; "" for the implicit head (no `heads:` list)
    CalibrationLimits limits;          // its own calibration_dir and commissioned model
    CalibrationConditions conditions;  // its own base_from_head
    std::shared_ptr<const calib::SensorModel> model_in_use;
    std::string calibration_id_in_use;
    CalibrationManager::ApplyCallback on_apply;  // swaps THAT head's model in use
  };

  // The set of two heads or more (HeadSetManager).
  struct Set {
    std::filesystem::path dir;  // its records and current.json; empty: no set calibration
    std::string id_in_use;      // the set record in use at start-up ("" none)
    // Installs every head's model (head order) under the set's id, all at once; the router
    // then tells each head's manager (CalibrationManager::adopt).
    HeadSetManager::ApplyCallback on_apply;
  };

  // Throws InputError as CalibrationManager does (naming the head), or for no heads or two
  // heads with one id.
  CalibrationRouter(std::vector<Head> heads, CalibrationManager::StatusCallback on_status,
                    Set set = {});
  ~CalibrationRouter();  // stop()
  CalibrationRouter(const CalibrationRouter&) = delete;
  CalibrationRouter& operator=(const CalibrationRouter&) = delete;

  // As CalibrationManager::submit, routed by spec.head (see above).
  bool submit(const CalibrationRequestSpec& spec);
  // The head whose manager runs `request_id` cancels it; none: the first head's manager
  // refuses the cancel ("cancel: ... is not running").
  bool cancel(const std::string& request_id, const std::string& requester);
  // A solved frame of head `head_index` (settings.heads order).
  void on_frame(std::size_t head_index, const solve::FrameSolution& solution,
                const FrameInfo& info);
  void stop();  // every manager's stop(); idempotent

  std::size_t head_count() const { return managers_.size(); }
  const std::string& head_id(std::size_t index) const { return ids_.at(index); }
  // The manager of head `index`, for its model and status (tests, the daemon's log).
  const CalibrationManager& manager(std::size_t index) const { return *managers_.at(index); }
  const HeadSetManager* set_manager() const { return set_.get(); }
  // The calibration in use of what a request names: a head's, the only head's, the set
  // record's (with several heads: "" when none is); "" for an unknown head.
  std::string calibration_id_in_use(const std::string& head) const;

  // "" when `head` names what this sensor has (see above), else why not: the unknown head
  // with the configured ids, or the set that is not served.
  std::string head_problem(const std::string& head) const;

 private:
  // The manager index a request's head selects; head_count() when none (head_problem).
  std::size_t index_of(const std::string& head) const;
  void reject(const CalibrationRequestSpec& spec, const std::string& reason);

  std::vector<std::string> ids_;
  CalibrationManager::StatusCallback on_status_;
  std::vector<std::unique_ptr<CalibrationManager>> managers_;
  std::unique_ptr<HeadSetManager> set_;  // two heads or more, Set::dir given
};

}  // namespace startrack::daemon
