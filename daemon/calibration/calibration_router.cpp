#include "daemon/calibration/calibration_router.hpp"

#include <algorithm>
#include <chrono>
#include <utility>

#include "core/common/input_error.hpp"

namespace startrack::daemon {

namespace {

std::string quoted_ids(const std::vector<std::string>& ids) {
  std::string out;
  for (const std::string& id : ids) out += (out.empty() ? "'" : ", '") + id + "'";
  return out;
}

}  // namespace

CalibrationRouter::CalibrationRouter(std::vector<Head> heads,
                                     CalibrationManager::StatusCallback on_status, Set set)
    : on_status_(std::move(on_status)) {
  if (heads.empty()) throw InputError("calibration: no heads to calibrate");
  for (const Head& h : heads) {
    if (std::find(ids_.begin(), ids_.end(), h.id) != ids_.end())
      throw InputError("calibration: two heads with the id '" + h.id + "'");
    ids_.push_back(h.id);
  }
  // The set's view of the heads, before the heads' own parts move into their managers.
  std::vector<HeadSetManager::Head> set_heads;
  for (const Head& h : heads) {
    // As CalibrationManager: no commissioned model given = the model in use at start.
    set_heads.push_back(
        {h.id, h.conditions.base_from_head,
         h.limits.commissioned ? h.limits.commissioned : h.model_in_use,
         h.limits.commissioned ? h.limits.commissioned_id : h.calibration_id_in_use});
  }
  CalibrationLimits set_limits = heads.front().limits;
  CalibrationConditions set_conditions = heads.front().conditions;
  for (Head& h : heads) {
    const std::string id = h.id;
    // Every state of this head's manager says which head it concerns.
    auto stamped = [this, id](const CalibrationStatusUpdate& u) {
      CalibrationStatusUpdate v = u;
      v.head = id;
      if (on_status_) on_status_(v);
    };
    try {
      managers_.push_back(std::make_unique<CalibrationManager>(
          std::move(h.limits), std::move(h.conditions), std::move(h.model_in_use),
          std::move(h.calibration_id_in_use), std::move(stamped), std::move(h.on_apply)));
    } catch (const InputError& e) {
      stop();
      throw InputError((id.empty() ? std::string("calibration: ") : "head '" + id + "': ") +
                       e.what());
    }
  }
  if (managers_.size() >= 2 && !set.dir.empty()) {
    set_limits.calibration_dir = set.dir;
    set_limits.commissioned = nullptr;                 // each head's own (set_heads)
    set_conditions.smoothed_base_reference = nullptr;  // the set keeps each frame's own
    set_conditions.base_from_head = Eigen::Matrix3d::Identity();
    auto models_in_use = [this] {
      std::vector<HeadSetManager::HeadModel> out;
      for (const auto& m : managers_)
        out.push_back({m->model_in_use(), m->calibration_id_in_use()});
      return out;
    };
    auto on_apply = [this, apply = std::move(set.on_apply)](
                        const std::vector<std::shared_ptr<const calib::SensorModel>>& models,
                        const std::string& set_id) {
      if (apply) apply(models, set_id);
      for (std::size_t i = 0; i < managers_.size() && i < models.size(); ++i)
        managers_[i]->adopt(models[i], set_id);
    };
    try {
      set_ = std::make_unique<HeadSetManager>(
          std::move(set_limits), std::move(set_conditions), std::move(set_heads), set.id_in_use,
          std::move(models_in_use), on_status_, std::move(on_apply));
    } catch (const InputError& e) {
      stop();
      throw InputError(std::string("set calibration: ") + e.what());
    }
  }
}

CalibrationRouter::~CalibrationRouter() {
  stop();
}

void CalibrationRouter::stop() {
  if (set_) set_->stop();
  for (const auto& m : managers_) m->stop();
}

std::size_t CalibrationRouter::index_of(const std::string& head) const {
  if (head.empty()) return managers_.size() == 1 ? 0 : managers_.size();
  const auto it = std::find(ids_.begin(), ids_.end(), head);
  return it == ids_.end() ? managers_.size() : static_cast<std::size_t>(it - ids_.begin());
}

std::string CalibrationRouter::head_problem(const std::string& head) const {
  if (index_of(head) < managers_.size()) return "";
  if (head.empty()) {
    if (set_) return "";
    return "the set calibration of heads " + quoted_ids(ids_) +
           " is not configured here: request one head (CalibrationRequest.head, --head ID)";
  }
  const std::string shown = escape_for_log(head, 16);
  if (managers_.size() == 1 && ids_.front().empty())
    return "head '" + shown + "': this sensor has one head and no `heads:` list (give head \"\")";
  return "head '" + shown + "' is not configured (heads: " + quoted_ids(ids_) + ")";
}

std::string CalibrationRouter::calibration_id_in_use(const std::string& head) const {
  if (head.empty() && set_) return set_->set_id_in_use();
  const std::size_t i = head.empty() ? 0 : index_of(head);
  return i < managers_.size() ? managers_[i]->calibration_id_in_use() : std::string();
}

void CalibrationRouter::reject(const CalibrationRequestSpec& spec, const std::string& reason) {
  CalibrationStatusUpdate u;
  u.request_id = spec.request_id;
  u.state = CalibrationState::kRejected;
  u.frames_wanted = spec.frames;
  u.model = spec.model;
  u.requester = spec.requester;
  u.overrides = overrides_of(spec);
  u.head = spec.head;
  u.calibration_id_in_use = calibration_id_in_use(spec.head);
  u.time = std::chrono::system_clock::now();
  u.reason = reason;
  if (on_status_) on_status_(u);
  // The status topic keeps the last sample per sensor: end on the running request's state.
  for (const auto& m : managers_) m->republish_running_state();
  if (set_) set_->republish_running_state();
}

bool CalibrationRouter::submit(const CalibrationRequestSpec& spec) {
  if (const std::string problem = identity_problem(spec); !problem.empty()) {
    reject(spec, problem);
    return false;
  }
  if (const std::string problem = head_problem(spec.head); !problem.empty()) {
    reject(spec, problem);
    return false;
  }
  const std::size_t target = index_of(spec.head);  // managers_.size(): the set
  // One request at a time for the sensor: another head's (or the set's) running request
  // refuses this one (the target's own running request is refused by its manager).
  if (set_ && target < managers_.size()) {
    const std::string running = set_->running_request_id();
    if (!running.empty()) {
      reject(spec, "busy with request '" + running + "' from '" + set_->running_requester() +
                       "' of the head set: rejected, not queued");
      return false;
    }
  }
  for (std::size_t i = 0; i < managers_.size(); ++i) {
    if (i == target) continue;
    const std::string running = managers_[i]->running_request_id();
    if (running.empty()) continue;
    reject(spec, "busy with request '" + running + "' from '" + managers_[i]->running_requester() +
                     "' of head '" + ids_[i] + "': rejected, not queued");
    return false;
  }
  return target < managers_.size() ? managers_[target]->submit(spec) : set_->submit(spec);
}

bool CalibrationRouter::cancel(const std::string& request_id, const std::string& requester) {
  if (set_ && set_->running_request_id() == request_id) return set_->cancel(request_id, requester);
  for (const auto& m : managers_) {
    if (m->running_request_id() == request_id) return m->cancel(request_id, requester);
  }
  return managers_.front()->cancel(request_id, requester);
}

void CalibrationRouter::on_frame(std::size_t head_index, const solve::FrameSolution& solution,
                                 const FrameInfo& info) {
  if (head_index < managers_.size()) managers_[head_index]->on_frame(solution, info);
  if (set_) set_->on_frame(head_index, solution, info);
}

}  // namespace startrack::daemon
