#include "daemon/calibration/calibration_manager.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <sstream>
#include <utility>

#include <nlohmann/json.hpp>

#include "core/astro/posix_time.hpp"
#include "core/calib/calibration_file.hpp"
#include "core/calib/calibration_run.hpp"
#include "core/calib/validation.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/common/version.hpp"

namespace startrack::daemon {

namespace {

using Clock = std::chrono::steady_clock;

// Frame times are two-part Julian dates: a duration is reached to within a millisecond.
constexpr double kDurationSlack_s = 1e-3;

std::string join(const std::vector<std::string>& parts, const char* separator) {
  std::string out;
  for (const std::string& p : parts) {
    if (!out.empty()) out += separator;
    out += p;
  }
  return out;
}

// Per collected frame, the conditions its references were computed with (the frame's own,
// or the request's overrides): the calibration-frames JSON without the stars, plus the polar
// motion and the source of the conditions.
nlohmann::json frames_provenance(const std::vector<solve::MatchedFrame>& collected,
                                 const std::vector<calib::CalibrationFrame>& frames,
                                 std::size_t holdout_every) {
  nlohmann::json out = calib::frames_provenance(frames, holdout_every);
  for (std::size_t k = 0; k < collected.size(); ++k) {
    const astro::EarthOrientation& eop = collected[k].conditions.eop;
    out[k]["polar_motion_arcsec"] = {rad_to_arcsec(eop.xp_rad), rad_to_arcsec(eop.yp_rad)};
  }
  return out;
}

// What a request overrode, with the values, for the provenance ("none" when nothing).
nlohmann::json overrides_json(const CalibrationRequestSpec& spec) {
  nlohmann::json out = nlohmann::json::object();
  if (spec.site) {
    out["site"] = {{"longitude_deg", rad_to_deg(spec.site->longitude_rad)},
                   {"latitude_deg", rad_to_deg(spec.site->latitude_rad)},
                   {"height_m", spec.site->height_m}};
  }
  if (spec.weather) {
    out["weather"] = {{"pressure_hpa", spec.weather->pressure_hpa},
                      {"temperature_c", spec.weather->temperature_c},
                      {"relative_humidity", spec.weather->relative_humidity}};
  }
  if (spec.dut1_s) out["dut1_s"] = *spec.dut1_s;
  if (out.empty()) return "none";
  return out;
}

// The request's overrides applied to each collected frame (in place), and the calibration
// frames of the request's mode made from them.
std::vector<calib::CalibrationFrame> calibration_frames_of(std::vector<solve::MatchedFrame>& frames,
                                                           const CalibrationRequestSpec& spec) {
  std::vector<calib::CalibrationFrame> out;
  out.reserve(frames.size());
  for (solve::MatchedFrame& f : frames) {
    f = with_request_overrides(std::move(f), spec);
    out.push_back(request_calibration_frame(f, spec));
  }
  return out;
}

// The parameter name of a fit warning "parameter X is not observable ..." ("" for others).
std::string unobservable_parameter(const std::string& warning) {
  const std::string head = "parameter ";
  const std::size_t end = warning.find(" is not observable");
  if (warning.rfind(head, 0) != 0 || end == std::string::npos || end <= head.size()) return "";
  return warning.substr(head.size(), end - head.size());
}

}  // namespace

CalibrationManager::CalibrationManager(CalibrationLimits limits, CalibrationConditions conditions,
                                       std::shared_ptr<const calib::SensorModel> model_in_use,
                                       std::string calibration_id_in_use, StatusCallback on_status,
                                       ApplyCallback on_apply)
    : limits_(std::move(limits)),
      conditions_(std::move(conditions)),
      on_status_(std::move(on_status)),
      on_apply_(std::move(on_apply)),
      model_(std::move(model_in_use)),
      calibration_id_(std::move(calibration_id_in_use)) {
  validate_limits(limits_);
  if (!model_) throw InputError("calibration manager: no sensor model in use given");
  commissioned_ = limits_.commissioned ? limits_.commissioned : model_;
  commissioned_id_ = limits_.commissioned ? limits_.commissioned_id : calibration_id_;
  {
    std::lock_guard lock(mutex_);
    CalibrationStatusUpdate idle;
    idle.state = CalibrationState::kIdle;
    idle.model = model_->name();
    publish_locked(idle);
  }
  status_thread_ = std::thread([this] { status_loop(); });
  worker_ = std::thread([this] { worker_loop(); });
}

CalibrationManager::~CalibrationManager() {
  stop();
}

std::optional<StoredCalibration> CalibrationManager::load_current(
    const std::filesystem::path& dir) {
  return load_current_calibration(dir);
}

void CalibrationManager::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  cancel_fit_ = true;
  work_cv_.notify_all();
  if (worker_.joinable()) worker_.join();
  {
    std::lock_guard lock(mutex_);
    status_done_ = true;
  }
  status_cv_.notify_all();
  if (status_thread_.joinable()) status_thread_.join();
}

bool CalibrationManager::busy() const {
  std::lock_guard lock(mutex_);
  return active_.has_value();
}

std::string CalibrationManager::running_request_id() const {
  std::lock_guard lock(mutex_);
  return active_ ? active_->spec.request_id : std::string();
}

std::string CalibrationManager::running_requester() const {
  std::lock_guard lock(mutex_);
  return active_ ? active_->spec.requester : std::string();
}

void CalibrationManager::republish_running_state() {
  std::lock_guard lock(mutex_);
  if (active_ && active_last_) publish_locked(*active_last_, true);
}

void CalibrationManager::adopt(std::shared_ptr<const calib::SensorModel> model,
                               const std::string& calibration_id) {
  if (!model) return;
  std::lock_guard lock(mutex_);
  model_ = std::move(model);
  calibration_id_ = calibration_id;
}

CalibrationStatusUpdate CalibrationManager::last_status() const {
  std::lock_guard lock(mutex_);
  return last_status_;
}

std::shared_ptr<const calib::SensorModel> CalibrationManager::model_in_use() const {
  std::lock_guard lock(mutex_);
  return model_;
}

std::string CalibrationManager::calibration_id_in_use() const {
  std::lock_guard lock(mutex_);
  return calibration_id_;
}

void CalibrationManager::publish_locked(CalibrationStatusUpdate update, bool keep_time) {
  if (!keep_time) update.time = std::chrono::system_clock::now();
  update.calibration_id_in_use = calibration_id_;
  const bool running = update.state == CalibrationState::kCollecting ||
                       update.state == CalibrationState::kFitting ||
                       update.state == CalibrationState::kValidating;
  if (running && active_ && update.request_id == active_->spec.request_id) active_last_ = update;
  last_status_ = update;
  status_queue_.push_back(std::move(update));
  status_cv_.notify_one();
}

void CalibrationManager::publish(CalibrationStatusUpdate update) {
  std::lock_guard lock(mutex_);
  publish_locked(std::move(update));
}

std::string CalibrationManager::flood_problem_locked(const CalibrationRequestSpec& spec,
                                                     Clock::time_point now) {
  constexpr auto kWindow = std::chrono::seconds(60);
  constexpr std::size_t kMaxRequesters = 1024;  // a requester name per request cannot grow it
  const auto prune = [&](std::deque<Clock::time_point>& times) {
    while (!times.empty() && now - times.front() > kWindow) times.pop_front();
  };
  for (auto it = requests_by_requester_.begin(); it != requests_by_requester_.end();) {
    prune(it->second);
    it = it->second.empty() ? requests_by_requester_.erase(it) : std::next(it);
  }
  if (requests_by_requester_.size() >= kMaxRequesters &&
      requests_by_requester_.count(spec.requester) == 0) {
    auto oldest = std::min_element(
        requests_by_requester_.begin(), requests_by_requester_.end(),
        [](const auto& a, const auto& b) { return a.second.back() < b.second.back(); });
    requests_by_requester_.erase(oldest);
  }
  std::deque<Clock::time_point>& mine = requests_by_requester_[spec.requester];
  mine.push_back(now);
  if (mine.size() > limits_.max_requests_per_minute) {
    return "flood: more than " + std::to_string(limits_.max_requests_per_minute) +
           " requests from '" + spec.requester +
           "' in the last minute (max_requests_per_minute, per requester)";
  }
  prune(accepted_times_);
  if (accepted_times_.size() >= limits_.max_requests_per_minute) {
    return "flood: " + std::to_string(accepted_times_.size()) +
           " requests accepted in the last minute (max_requests_per_minute)";
  }
  return "";
}

bool CalibrationManager::submit(const CalibrationRequestSpec& spec) {
  std::lock_guard lock(mutex_);
  const auto reject = [&](const std::string& reason) {
    CalibrationStatusUpdate u = status_of(spec, CalibrationState::kRejected);
    u.reason = reason;
    publish_locked(std::move(u));
    // The status topic keeps the last sample per sensor: end on the running request's state.
    if (active_ && active_last_) publish_locked(*active_last_, true);
    return false;
  };
  if (stopping_) return reject("the calibration manager is stopping");
  // A request that does not say who it is in a loggable way is refused before it is counted:
  // it has no requester to count against.
  if (const std::string problem = identity_problem(spec); !problem.empty()) return reject(problem);
  const auto now = Clock::now();
  if (const std::string flood = flood_problem_locked(spec, now); !flood.empty()) {
    return reject(flood);
  }
  const std::string problem = request_problem(spec, limits_, conditions_);
  if (!problem.empty()) return reject(problem);
  if (active_) {
    return reject("busy with request '" + active_->spec.request_id + "' from '" +
                  active_->spec.requester + "' (" + to_string(active_->state) +
                  "): rejected, not queued");
  }
  std::shared_ptr<const calib::SensorModel> rollback_model;
  if (!spec.rollback_id.empty()) {
    if (const std::string rollback = rollback_problem_locked(spec, rollback_model);
        !rollback.empty())
      return reject(rollback);
  }
  accepted_times_.push_back(now);
  Active a;
  a.spec = spec;
  a.rollback_model = std::move(rollback_model);
  a.started = now;
  a.last_progress = now;
  active_ = std::move(a);
  publish_progress_locked(*active_);
  work_cv_.notify_all();
  return true;
}

bool CalibrationManager::cancel(const std::string& request_id, const std::string& requester) {
  std::lock_guard lock(mutex_);
  if (!active_ || active_->spec.request_id != request_id || !active_->cancelled_by.empty()) {
    CalibrationStatusUpdate u;
    u.request_id = request_id;
    u.state = CalibrationState::kRejected;
    u.requester = requester;
    u.reason = active_ ? "cancel: request '" + request_id + "' is not running (running: '" +
                             active_->spec.request_id + "')"
                       : "cancel: request '" + request_id + "' is not running (none is)";
    publish_locked(std::move(u));
    if (active_ && active_last_) publish_locked(*active_last_, true);
    return false;
  }
  active_->cancelled_by = requester;
  cancel_reason_ = "cancelled by '" + requester + "'";
  cancel_fit_ = true;  // a running fit stops at its next iteration
  work_cv_.notify_all();
  return true;
}

void CalibrationManager::publish_progress_locked(const Active& a) {
  CalibrationStatusUpdate u = status_of(a.spec, CalibrationState::kCollecting);
  u.frames_collected = static_cast<std::uint32_t>(a.frames.size());
  double progress = 0.0;
  if (a.spec.frames > 0) {
    progress = static_cast<double>(a.frames.size()) / a.spec.frames;
  }
  if (a.spec.duration_s > 0.0) progress = std::max(progress, a.elapsed_s / a.spec.duration_s);
  u.progress = a.collection_done ? 1.0 : std::clamp(progress, 0.0, 1.0);
  publish_locked(std::move(u));
}

void CalibrationManager::smooth_base_references_locked(Active& a,
                                                       const astro::TwoPartJd& newest_tai,
                                                       bool all) {
  if (a.spec.mode != calib::CalibrationMode::kLeading || !conditions_.smoothed_base_reference) {
    a.smoothed = a.frames.size();
    return;
  }
  for (; a.smoothed < a.frames.size(); ++a.smoothed) {
    solve::FrameConditions& c = a.frames[a.smoothed].conditions;
    if (!c.time || !c.base_reference) continue;
    const double before_newest_s =
        ((newest_tai.jd1 - c.time->tai.jd1) + (newest_tai.jd2 - c.time->tai.jd2)) * kSecondsPerDay;
    if (!all && before_newest_s <= conditions_.smoothing_half_window_s) break;
    if (auto smoothed = conditions_.smoothed_base_reference(astro::posix_ns_from_utc(c.time->utc)))
      c.base_reference = std::move(*smoothed);
  }
}

void CalibrationManager::on_frame(const solve::FrameSolution& solution, const FrameInfo& info) {
  if (solution.status != solve::SolveStatus::kValid &&
      solution.status != solve::SolveStatus::kDegraded) {
    return;
  }
  if (!info.conditions.time || solution.matched.size() < limits_.min_stars_per_frame) return;
  std::lock_guard lock(mutex_);
  if (!active_ || active_->state != CalibrationState::kCollecting || active_->collection_done) {
    return;
  }
  Active& a = *active_;
  if (a.spec.mode == calib::CalibrationMode::kLeading && !a.spec.site && !info.conditions.site) {
    ++a.frames_without_site;
    return;
  }
  if (a.spec.mode == calib::CalibrationMode::kLeading && !info.conditions.base_reference &&
      !info.conditions.base_reference_missing_reason.empty()) {
    // A base attitude source is configured but gave none for this frame: never leveled.
    ++a.frames_without_base_attitude;
    return;
  }
  const astro::TwoPartJd tai = info.conditions.time->tai;
  if (a.frames.empty()) a.first_tai = tai;
  a.elapsed_s = ((tai.jd1 - a.first_tai.jd1) + (tai.jd2 - a.first_tai.jd2)) * kSecondsPerDay;
  a.frames.push_back(solve::MatchedFrame{info.name, info.conditions, solution.matched});
  const std::size_t n = a.frames.size();
  a.collection_done =
      (a.spec.frames > 0 && n >= a.spec.frames) ||
      (a.spec.duration_s > 0.0 && a.elapsed_s >= a.spec.duration_s - kDurationSlack_s) ||
      n >= limits_.max_frames;
  // The last frames' windows are then incomplete: their fit uses the samples before (and the
  // few after), its covariance saying so.
  smooth_base_references_locked(a, tai, a.collection_done);
  const auto now = Clock::now();
  const auto period = std::chrono::duration<double>(1.0 / limits_.progress_max_rate_hz);
  if (a.collection_done || now - a.last_progress >= period) {
    a.last_progress = now;
    publish_progress_locked(a);
  }
  if (a.collection_done) work_cv_.notify_all();
}

void CalibrationManager::worker_loop() {
  std::unique_lock lock(mutex_);
  for (;;) {
    work_cv_.wait(lock, [&] { return stopping_ || active_.has_value(); });
    if (stopping_) {
      if (active_) {
        CalibrationStatusUpdate u = status_of(active_->spec, CalibrationState::kFailed);
        u.frames_collected = static_cast<std::uint32_t>(active_->frames.size());
        u.reason = "cancelled: the daemon is stopping";
        active_.reset();
        active_last_.reset();
        publish_locked(std::move(u));
      }
      return;
    }
    const double bound_s = std::min(limits_.max_duration_s, limits_.max_collection_s);
    const auto deadline = active_->started + std::chrono::duration_cast<Clock::duration>(
                                                 std::chrono::duration<double>(bound_s));
    const bool done = work_cv_.wait_until(lock, deadline, [&] {
      return stopping_ || active_->collection_done || !active_->cancelled_by.empty();
    });
    if (stopping_) continue;  // cancelled above
    Active& a = *active_;
    if (!a.cancelled_by.empty()) {
      CalibrationStatusUpdate u = status_of(a.spec, CalibrationState::kFailed);
      u.frames_collected = static_cast<std::uint32_t>(a.frames.size());
      u.reason = "cancelled by '" + a.cancelled_by + "' while collecting";
      active_.reset();
      active_last_.reset();
      cancel_fit_ = false;
      publish_locked(std::move(u));
      continue;
    }
    if (!done || a.frames.size() < limits_.min_frames) {
      CalibrationStatusUpdate u = status_of(a.spec, CalibrationState::kFailed);
      u.frames_collected = static_cast<std::uint32_t>(a.frames.size());
      std::ostringstream m;
      if (!done) {
        m << "collection timed out after " << bound_s << " s (max_collection_s "
          << limits_.max_collection_s << " s, max_duration_s " << limits_.max_duration_s
          << " s) with " << a.frames.size() << " usable frames";
      } else {
        m << "only " << a.frames.size() << " usable frames collected (min_frames "
          << limits_.min_frames << ")";
      }
      if (a.frames_without_site > 0) {
        m << "; " << a.frames_without_site
          << " solved frames had no site (no ShipPosition yet, none configured)";
      }
      if (a.frames_without_base_attitude > 0) {
        m << "; " << a.frames_without_base_attitude
          << " solved frames had no base attitude (BaseAttitude stale, a gap or none yet)";
      }
      u.reason = m.str();
      active_.reset();
      active_last_.reset();
      publish_locked(std::move(u));
      continue;
    }
    a.state = CalibrationState::kFitting;
    cancel_fit_ = false;  // only a cancel() from now on, or stop(), stops this fit
    const CalibrationRequestSpec spec = a.spec;
    std::vector<solve::MatchedFrame> frames = std::move(a.frames);
    std::shared_ptr<const calib::SensorModel> rollback_model = a.rollback_model;
    lock.unlock();
    CalibrationStatusUpdate final_state =
        rollback_model ? process_rollback(spec, std::move(frames), std::move(rollback_model))
                       : process(spec, std::move(frames));
    lock.lock();
    if (stopping_) cancel_fit_ = true;  // stop() during the fit: no later fit may run
    active_.reset();  // before the final state is out: a client may send the next request then
    active_last_.reset();
    publish_locked(std::move(final_state));
  }
}

CalibrationStatusUpdate CalibrationManager::process(const CalibrationRequestSpec& spec,
                                                    std::vector<solve::MatchedFrame> frames) {
  std::shared_ptr<const calib::SensorModel> before;
  std::string id_before;
  CalibrationStatusUpdate u;
  const auto cancelled_reason = [&] {
    std::lock_guard lock(mutex_);
    return stopping_ ? std::string("cancelled: the daemon is stopping") : cancel_reason_;
  };
  {
    std::lock_guard lock(mutex_);
    before = model_;
    id_before = calibration_id_;
    u = status_of(spec, CalibrationState::kFitting);
  }
  u.frames_collected = static_cast<std::uint32_t>(frames.size());
  u.progress = 1.0;
  publish(u);
  try {
    const calib::SensorModelType type =
        calib::sensor_model_type_from_string(spec.model, "the request's model");
    const std::vector<calib::CalibrationFrame> calibration_frames =
        calibration_frames_of(frames, spec);
    calib::CalibrationRunOptions options;
    options.fit.mode = spec.mode;
    options.fit.base_from_head = conditions_.base_from_head;
    options.fit.max_solver_time_s = limits_.max_fit_time_s / (options.fit.max_rejection_rounds + 1);
    options.fit.cancelled = [this] { return cancel_fit_.load(); };
    options.fit.initial =
        before->type() == type ? *before : calib::SensorModel::nominal(type, before->geometry());
    options.fit.estimate_time_offset = spec.estimate_time_offset;
    if (spec.installation_only)
      calib::hold_all_but_installation(options.fit, type, "the request's installation_only");
    options.holdout_every = limits_.holdout_every;
    options.before = *before;
    const calib::CalibrationRun run = calib::run_calibration(calibration_frames, options);
    const calib::MultiFrameResult& fit = run.fit;
    if (cancel_fit_) {
      u.state = CalibrationState::kFailed;
      u.reason = cancelled_reason() + " while fitting";
      return u;
    }

    u.state = CalibrationState::kValidating;
    u.stars_used = static_cast<std::uint32_t>(fit.stars_used);
    u.stars_rejected = static_cast<std::uint32_t>(fit.outliers_rejected);
    u.rms_in_sample_rad = arcsec_to_rad(run.in_sample.total_true_rms_arcsec);
    publish(u);

    // limits_.holdout_every >= 2 and min_frames >= holdout_every: frames are held out.
    const calib::Table1Statistics t_out = run.out_of_sample.value_or(calib::Table1Statistics{});
    const calib::Table1Statistics t_before =
        run.before_out_of_sample.value_or(calib::Table1Statistics{});
    const calib::InstallationAngles change =
        run.installation_change.value_or(calib::InstallationAngles{});
    // The acceptance bound is on the total change from the commissioned installation; the
    // step from the model in use is reported in the provenance.
    const calib::InstallationAngles total =
        calib::installation_difference(fit.model, *commissioned_);
    const double tilt_change_arcsec = rad_to_arcsec(std::hypot(total.tilt_x_rad, total.tilt_y_rad));
    const double roll_change_arcsec = rad_to_arcsec(std::fabs(total.roll_rad));
    const double step_tilt_arcsec = rad_to_arcsec(std::hypot(change.tilt_x_rad, change.tilt_y_rad));
    const double step_roll_arcsec = rad_to_arcsec(std::fabs(change.roll_rad));
    u.rms_out_of_sample_rad = arcsec_to_rad(t_out.total_true_rms_arcsec);
    u.rms_before_rad = arcsec_to_rad(t_before.total_true_rms_arcsec);

    std::vector<std::string> problems;
    std::ostringstream m;
    m.precision(3);
    // Most important first: the DDS status reason holds 160 characters.
    if (!fit.converged) {
      m << "the fit did not converge (iteration limit, or max_fit_time_s " << limits_.max_fit_time_s
        << " s)";
      problems.push_back(m.str());
      m.str("");
    }
    for (std::string& p : acceptance_problems(t_out, t_before, fit.model, run.out_of_sample_lens,
                                              run.out_of_sample_consistency))
      problems.push_back(std::move(p));
    if (!fit.covariance_ok) problems.push_back("parameter covariance rank deficient");
    std::vector<std::string> unobservable;
    for (const std::string& w : fit.warnings) {
      const std::string name = unobservable_parameter(w);
      if (!name.empty()) unobservable.push_back(name);
    }
    if (!unobservable.empty()) {
      problems.push_back("not observable from these data: " + join(unobservable, ", ") +
                         " (collect frames over more of the sky, or hold them)");
    }

    calib::CalibrationRecord record = calib::calibration_record(
        run, spec.mode, std::chrono::system_clock::now(), software_version());
    record.provenance = {
        {"source", "startrackd remote calibration"},
        {"requester", spec.requester},
        {"request_id", spec.request_id},
        {"model_requested", spec.model},
        {"dry_run", spec.dry_run},
        {"estimate_time_offset", spec.estimate_time_offset},
        {"installation_only", spec.installation_only},
        {"previous_calibration_id", id_before},
        {"holdout_every", limits_.holdout_every},
        {"conditions",
         "each frame's as solved (time scales, polar motion, site, weather), the request's "
         "overrides applied"},
        {"overrides", overrides_json(spec)},
        {"overrides_allowed", limits_.allow_request_overrides},
        {"commissioned_calibration_id", commissioned_id_},
        {"installation_vs_commissioned_arcsec",
         {{"tilt", tilt_change_arcsec},
          {"roll", roll_change_arcsec},
          {"bound", limits_.accept_max_installation_change_arcsec}}},
        {"installation_step_arcsec", {{"tilt", step_tilt_arcsec}, {"roll", step_roll_arcsec}}},
        {"first_utc", astro::format_utc_iso8601(frames.front().conditions.time->utc)},
        {"last_utc", astro::format_utc_iso8601(frames.back().conditions.time->utc)},
        {"frames", frames_provenance(frames, calibration_frames, limits_.holdout_every)}};
    calib::finalize_record(record);

    if (!problems.empty()) {
      u.state = CalibrationState::kRejected;
      u.reason = "validation: " + join(problems, "; ");
      return u;
    }
    u.reason = join(fit.warnings, "; ");
    const std::filesystem::path path = store_calibration(record, limits_.calibration_dir);
    u.calibration_id_new = record.id;
    {
      std::lock_guard lock(mutex_);
      if (stopping_ || cancel_fit_) {
        u.state = CalibrationState::kFailed;
        u.reason = (stopping_ ? std::string("cancelled: the daemon is stopping") : cancel_reason_) +
                   " (fit written to " + path.string() + ", not applied)";
        return u;
      }
    }
    if (spec.dry_run) {
      u.state = CalibrationState::kDryRunDone;
      return u;
    }
    apply(path.filename().string(), std::make_shared<const calib::SensorModel>(fit.model),
          record.id);
    u.state = CalibrationState::kApplied;
    return u;
  } catch (const std::exception& e) {
    u.state = CalibrationState::kFailed;
    u.reason = cancel_fit_ ? cancelled_reason() + " (" + e.what() + ")" : std::string(e.what());
    return u;
  }
}

std::vector<std::string> CalibrationManager::acceptance_problems(
    const calib::Table1Statistics& t_out, const calib::Table1Statistics& t_before,
    const calib::SensorModel& model, const std::optional<calib::Table1Statistics>& lens,
    const std::optional<calib::HeldOutConsistency>& consistency) const {
  std::vector<std::string> problems;
  std::ostringstream m;
  m.precision(3);
  const auto add = [&] {
    problems.push_back(m.str());
    m.str("");
  };
  if (t_out.count == 0) problems.push_back("no held-out stars to validate on");
  // Through a noisy INS the held-out RMS is the INS's noise: the arcsecond bound then applies
  // to the frames' stars alone (the lens), the INS's part to the chi-square below.
  const calib::Table1Statistics& t_bound = consistency && lens ? *lens : t_out;
  if (!(t_bound.total_true_rms_arcsec <= limits_.accept_max_rms_out_of_sample_arcsec)) {
    m << "held-out RMS " << t_bound.total_true_rms_arcsec << "\" "
      << (consistency && lens ? "(their own stars' attitude) " : "") << "above the bound "
      << limits_.accept_max_rms_out_of_sample_arcsec << "\"";
    add();
  }
  if (consistency && !consistency->consistent()) {
    m << "held-out residuals through the base attitudes: chi-square " << consistency->chi_square
      << " for " << consistency->degrees_of_freedom << " dof above "
      << consistency->chi_square_bound << " (false refusal " << calib::kHeldOutFalseRefusalRate
      << "; normalised RMS " << consistency->normalised_rms << ")";
    add();
  }
  if (!(t_out.total_true_rms_arcsec <
        limits_.accept_max_rms_ratio * t_before.total_true_rms_arcsec)) {
    m << "held-out RMS " << t_out.total_true_rms_arcsec << "\" not below "
      << limits_.accept_max_rms_ratio << " x the model in use (" << t_before.total_true_rms_arcsec
      << "\")";
    add();
  }
  // The bound is on the total change from the commissioned installation.
  const calib::InstallationAngles total = calib::installation_difference(model, *commissioned_);
  const double tilt_arcsec = rad_to_arcsec(std::hypot(total.tilt_x_rad, total.tilt_y_rad));
  const double roll_arcsec = rad_to_arcsec(std::fabs(total.roll_rad));
  if (!(std::max(tilt_arcsec, roll_arcsec) <= limits_.accept_max_installation_change_arcsec)) {
    m << "installation off the commissioned " << commissioned_id_ << " by tilt " << tilt_arcsec
      << "\", roll " << roll_arcsec << "\" (above the bound "
      << limits_.accept_max_installation_change_arcsec << "\")";
    add();
  }
  return problems;
}

void CalibrationManager::apply(const std::string& file_name,
                               std::shared_ptr<const calib::SensorModel> model,
                               const std::string& calibration_id) {
  make_current(limits_.calibration_dir, file_name);
  if (on_apply_) on_apply_(model, calibration_id);
  std::lock_guard lock(mutex_);
  model_ = std::move(model);
  calibration_id_ = calibration_id;
}

std::string CalibrationManager::rollback_problem_locked(
    const CalibrationRequestSpec& spec, std::shared_ptr<const calib::SensorModel>& model) const {
  const std::string& id = spec.rollback_id;
  const std::filesystem::path path = limits_.calibration_dir / (id + ".json");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return "rollback: no calibration '" + id + "' in " + limits_.calibration_dir.string();
  }
  if (id == calibration_id_) return "rollback: calibration '" + id + "' is already in use";
  try {
    // Verifies the content against its id (a file edited by hand is refused).
    const calib::CalibrationRecord record = calib::read_calibration_file(path);
    if (record.id != id) {
      return "rollback: " + path.string() + " holds calibration '" + record.id + "', not '" + id +
             "'";
    }
    const calib::NominalGeometry& mine = commissioned_->geometry();
    const calib::NominalGeometry& theirs = record.model.geometry();
    if (theirs.width_px != mine.width_px || theirs.height_px != mine.height_px) {
      return "rollback: calibration '" + id + "' is for a " + std::to_string(theirs.width_px) +
             " x " + std::to_string(theirs.height_px) + " px detector, this one is " +
             std::to_string(mine.width_px) + " x " + std::to_string(mine.height_px) + " px";
    }
    model = std::make_shared<const calib::SensorModel>(record.model);
  } catch (const InputError& e) {
    return "rollback: calibration '" + id + "' refused: " + e.what();
  }
  return "";
}

CalibrationStatusUpdate CalibrationManager::process_rollback(
    const CalibrationRequestSpec& spec, std::vector<solve::MatchedFrame> frames,
    std::shared_ptr<const calib::SensorModel> target) {
  std::shared_ptr<const calib::SensorModel> before;
  CalibrationStatusUpdate u;
  {
    std::lock_guard lock(mutex_);
    before = model_;
    u = status_of(spec, CalibrationState::kValidating);
  }
  u.model = target->name();
  u.calibration_id_new = spec.rollback_id;
  u.frames_collected = static_cast<std::uint32_t>(frames.size());
  u.progress = 1.0;
  publish(u);
  try {
    // Every collected frame is out of sample for a stored model: none was fitted with it.
    const std::vector<calib::CalibrationFrame> calibration_frames =
        calibration_frames_of(frames, spec);
    const calib::Table1Statistics t_out = calib::held_out_statistics(calibration_frames, *target);
    const calib::Table1Statistics t_before =
        calib::held_out_statistics(calibration_frames, *before);
    u.stars_used = static_cast<std::uint32_t>(t_out.count);
    u.rms_out_of_sample_rad = arcsec_to_rad(t_out.total_true_rms_arcsec);
    u.rms_before_rad = arcsec_to_rad(t_before.total_true_rms_arcsec);
    // A stored model has no fit covariance here: its installation is taken as exact.
    const std::optional<calib::HeldOutConsistency> consistency =
        calib::held_out_consistency(calibration_frames, *target, Eigen::Matrix3d::Zero());
    std::optional<calib::Table1Statistics> lens;
    if (consistency) lens = calib::held_out_lens_statistics(calibration_frames, *target);
    const std::vector<std::string> problems =
        acceptance_problems(t_out, t_before, *target, lens, consistency);
    if (!problems.empty()) {
      u.state = CalibrationState::kRejected;
      u.reason = "rollback validation: " + join(problems, "; ");
      return u;
    }
    {
      std::lock_guard lock(mutex_);
      if (stopping_ || cancel_fit_) {
        u.state = CalibrationState::kFailed;
        u.reason = stopping_ ? std::string("cancelled: the daemon is stopping") : cancel_reason_;
        return u;
      }
    }
    if (spec.dry_run) {
      u.state = CalibrationState::kDryRunDone;
      return u;
    }
    apply(spec.rollback_id + ".json", std::move(target), spec.rollback_id);
    u.reason = "rolled back to " + spec.rollback_id;
    u.state = CalibrationState::kApplied;
    return u;
  } catch (const std::exception& e) {
    u.state = CalibrationState::kFailed;
    u.reason = e.what();
    return u;
  }
}

void CalibrationManager::status_loop() {
  std::unique_lock lock(mutex_);
  for (;;) {
    status_cv_.wait(lock, [&] { return status_done_ || !status_queue_.empty(); });
    if (status_queue_.empty()) return;  // status_done_
    CalibrationStatusUpdate u = std::move(status_queue_.front());
    status_queue_.pop_front();
    lock.unlock();
    if (on_status_) {
      try {
        on_status_(u);
      } catch (...) {
        // A failing status writer must not take the manager down; the next state follows.
      }
    }
    lock.lock();
  }
}

}  // namespace startrack::daemon
