#include "daemon/calibration/head_set_manager.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <fstream>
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
#include "daemon/calibration/calibration_store.hpp"

namespace startrack::daemon {

namespace {

using Clock = std::chrono::steady_clock;

std::string join(const std::vector<std::string>& parts, const char* separator) {
  std::string out;
  for (const std::string& p : parts) out += (out.empty() ? "" : separator) + p;
  return out;
}

double median_interval_s(const std::vector<double>& t) {
  std::vector<double> d;
  for (std::size_t i = 1; i < t.size(); ++i) d.push_back(t[i] - t[i - 1]);
  std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

}  // namespace

std::vector<std::vector<std::size_t>> pair_epochs(const std::vector<std::vector<double>>& times_s,
                                                  double tolerance_s) {
  std::vector<std::vector<std::size_t>> epochs;
  if (times_s.empty()) return epochs;
  const std::size_t heads = times_s.size();
  std::vector<std::size_t> next(heads, 0);  // per other head: its first frame not yet used
  for (std::size_t i = 0; i < times_s[0].size(); ++i) {
    const double t0 = times_s[0][i];
    std::vector<std::size_t> epoch{i};
    for (std::size_t h = 1; h < heads && epoch.size() == h; ++h) {
      const std::vector<double>& t = times_s[h];
      std::size_t j = next[h];
      while (j < t.size() && t[j] < t0 - tolerance_s) ++j;  // too early for this or any later
      next[h] = j;
      // The nearest of the frames within the tolerance (times ascending: j and after).
      std::optional<std::size_t> best;
      for (std::size_t k = j; k < t.size() && t[k] <= t0 + tolerance_s; ++k) {
        if (!best || std::fabs(t[k] - t0) < std::fabs(t[*best] - t0)) best = k;
      }
      if (best) epoch.push_back(*best);
    }
    if (epoch.size() != heads) continue;
    for (std::size_t h = 1; h < heads; ++h) next[h] = epoch[h] + 1;
    epochs.push_back(std::move(epoch));
  }
  return epochs;
}

double epoch_tolerance_s(const std::vector<std::vector<double>>& times_s, double fallback_s) {
  double shortest = 0.0;
  for (const std::vector<double>& t : times_s) {
    if (t.size() < 2) return fallback_s;
    const double period = median_interval_s(t);
    if (period > 0.0 && (shortest == 0.0 || period < shortest)) shortest = period;
  }
  return shortest > 0.0 ? 0.5 * shortest : fallback_s;
}

HeadSetManager::HeadSetManager(CalibrationLimits limits, CalibrationConditions conditions,
                               std::vector<Head> heads, std::string set_id_in_use,
                               ModelsInUse models_in_use, StatusCallback on_status,
                               ApplyCallback on_apply)
    : limits_(std::move(limits)),
      conditions_(std::move(conditions)),
      heads_(std::move(heads)),
      models_in_use_(std::move(models_in_use)),
      on_status_(std::move(on_status)),
      on_apply_(std::move(on_apply)),
      set_id_(std::move(set_id_in_use)) {
  validate_limits(limits_);
  if (heads_.size() < 2) throw InputError("set calibration: fewer than two heads");
  for (const Head& h : heads_) {
    if (!h.commissioned) throw InputError("set calibration: head " + h.id + " has no model");
  }
  if (!models_in_use_) throw InputError("set calibration: no models in use given");
  worker_ = std::thread([this] { worker_loop(); });
}

HeadSetManager::~HeadSetManager() {
  stop();
}

void HeadSetManager::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  cancel_fit_ = true;
  work_cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

bool HeadSetManager::busy() const {
  std::lock_guard lock(mutex_);
  return active_.has_value();
}

std::string HeadSetManager::running_request_id() const {
  std::lock_guard lock(mutex_);
  return active_ ? active_->spec.request_id : std::string();
}

std::string HeadSetManager::running_requester() const {
  std::lock_guard lock(mutex_);
  return active_ ? active_->spec.requester : std::string();
}

void HeadSetManager::republish_running_state() {
  std::lock_guard lock(mutex_);
  if (active_ && active_last_) publish_locked(*active_last_, true);
}

std::string HeadSetManager::set_id_in_use() const {
  std::lock_guard lock(mutex_);
  return set_id_;
}

void HeadSetManager::publish_locked(CalibrationStatusUpdate update, bool keep_time) {
  if (!keep_time) update.time = std::chrono::system_clock::now();
  update.calibration_id_in_use = set_id_;
  update.head = "";  // the set
  const bool running = update.state == CalibrationState::kCollecting ||
                       update.state == CalibrationState::kFitting ||
                       update.state == CalibrationState::kValidating;
  if (running && active_ && update.request_id == active_->spec.request_id) active_last_ = update;
  if (on_status_) {
    try {
      on_status_(update);
    } catch (...) {
      // A failing status writer must not take the manager down.
    }
  }
}

void HeadSetManager::publish(CalibrationStatusUpdate update) {
  std::lock_guard lock(mutex_);
  publish_locked(std::move(update));
}

void HeadSetManager::publish_progress_locked(const Active& a) {
  CalibrationStatusUpdate u = status_of(a.spec, CalibrationState::kCollecting);
  u.frames_collected = static_cast<std::uint32_t>(a.epochs);
  double progress = a.spec.frames > 0 ? static_cast<double>(a.epochs) / a.spec.frames : 0.0;
  if (a.spec.duration_s > 0.0) progress = std::max(progress, a.elapsed_s / a.spec.duration_s);
  u.progress = a.collection_done ? 1.0 : std::clamp(progress, 0.0, 1.0);
  publish_locked(std::move(u));
}

std::string HeadSetManager::rollback_problem(const CalibrationRequestSpec& spec,
                                             std::optional<calib::HeadSetRecord>& record) const {
  const std::string& id = spec.rollback_id;
  if (!is_calibration_id(id)) {
    return "rollback: '" + escape_for_log(id, 40) +
           "' is not a calibration id (cal- and 16 hex digits)";
  }
  const std::filesystem::path path = limits_.calibration_dir / (id + ".json");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    return "rollback: no set calibration '" + id + "' in " + limits_.calibration_dir.string();
  if (id == set_id_) return "rollback: set calibration '" + id + "' is already in use";
  try {
    std::ifstream in(path);
    const nlohmann::json doc = nlohmann::json::parse(in);
    calib::HeadSetRecord r = calib::head_set_record_from_json(doc, path.string());
    if (r.heads.size() != heads_.size())
      return "rollback: set calibration '" + id + "' has " + std::to_string(r.heads.size()) +
             " heads, this sensor " + std::to_string(heads_.size());
    for (std::size_t h = 0; h < heads_.size(); ++h) {
      if (r.heads[h].id != heads_[h].id)
        return "rollback: set calibration '" + id + "' head " + std::to_string(h) + " is '" +
               r.heads[h].id + "', this sensor's '" + heads_[h].id + "'";
      const calib::NominalGeometry& mine = heads_[h].commissioned->geometry();
      const calib::NominalGeometry& theirs = r.heads[h].model.geometry();
      if (mine.width_px != theirs.width_px || mine.height_px != theirs.height_px)
        return "rollback: set calibration '" + id + "' head '" + heads_[h].id +
               "' is for another detector size";
    }
    record = std::move(r);
  } catch (const InputError& e) {
    return "rollback: set calibration '" + id + "' refused: " + e.what();
  } catch (const nlohmann::json::exception& e) {
    return "rollback: set calibration '" + id + "' refused: " + e.what();
  }
  return "";
}

bool HeadSetManager::submit(const CalibrationRequestSpec& spec) {
  std::lock_guard lock(mutex_);
  const auto reject = [&](const std::string& reason) {
    CalibrationStatusUpdate u = status_of(spec, CalibrationState::kRejected);
    u.reason = reason;
    publish_locked(std::move(u));
    if (active_ && active_last_) publish_locked(*active_last_, true);
    return false;
  };
  if (stopping_) return reject("the calibration manager is stopping");
  if (const std::string p = request_problem(spec, limits_, conditions_); !p.empty())
    return reject(p);
  if (spec.rollback_id.empty() && spec.model != "physical")
    return reject("set calibration: model '" + escape_for_log(spec.model, 16) +
                  "': the set is calibrated with the physical model only");
  if (spec.installation_only || spec.estimate_time_offset)
    return reject(std::string("set calibration: ") +
                  (spec.installation_only ? "installation_only" : "estimate_time_offset") +
                  " is a single head's option (give head)");
  if (active_) {
    return reject("busy with request '" + active_->spec.request_id + "' from '" +
                  active_->spec.requester + "' (" + to_string(active_->state) +
                  "): rejected, not queued");
  }
  std::optional<calib::HeadSetRecord> record;
  if (!spec.rollback_id.empty()) {
    if (const std::string p = rollback_problem(spec, record); !p.empty()) return reject(p);
  }
  Active a;
  a.spec = spec;
  a.frames.resize(heads_.size());
  a.started = Clock::now();
  a.last_progress = a.started;
  a.rollback = std::move(record);
  active_ = std::move(a);
  publish_progress_locked(*active_);
  work_cv_.notify_all();
  return true;
}

bool HeadSetManager::cancel(const std::string& request_id, const std::string& requester) {
  std::lock_guard lock(mutex_);
  if (!active_ || active_->spec.request_id != request_id || !active_->cancelled_by.empty()) {
    CalibrationStatusUpdate u;
    u.request_id = request_id;
    u.state = CalibrationState::kRejected;
    u.requester = requester;
    u.reason = "cancel: request '" + request_id + "' is not running";
    publish_locked(std::move(u));
    if (active_ && active_last_) publish_locked(*active_last_, true);
    return false;
  }
  active_->cancelled_by = requester;
  cancel_reason_ = "cancelled by '" + requester + "'";
  cancel_fit_ = true;
  work_cv_.notify_all();
  return true;
}

std::vector<std::vector<std::size_t>> HeadSetManager::epochs_locked(const Active& a,
                                                                    double* tolerance_s) const {
  std::vector<std::vector<double>> times(a.frames.size());
  for (std::size_t h = 0; h < a.frames.size(); ++h) {
    for (const Collected& c : a.frames[h]) times[h].push_back(c.t_s);
  }
  // Half the shortest frame period; 0.25 s (half of the sim's default 2 Hz) until known.
  const double tolerance = epoch_tolerance_s(times, 0.25);
  if (tolerance_s) *tolerance_s = tolerance;
  return pair_epochs(times, tolerance);
}

void HeadSetManager::on_frame(std::size_t head_index, const solve::FrameSolution& solution,
                              const FrameInfo& info) {
  if (solution.status != solve::SolveStatus::kValid &&
      solution.status != solve::SolveStatus::kDegraded)
    return;
  if (!info.conditions.time || solution.matched.size() < limits_.min_stars_per_frame) return;
  std::lock_guard lock(mutex_);
  if (!active_ || active_->state != CalibrationState::kCollecting || active_->collection_done ||
      head_index >= heads_.size())
    return;
  Active& a = *active_;
  if (a.spec.mode == calib::CalibrationMode::kLeading && !a.spec.site && !info.conditions.site)
    return;
  if (a.spec.mode == calib::CalibrationMode::kLeading && !info.conditions.base_reference &&
      !info.conditions.base_reference_missing_reason.empty())
    return;
  const astro::TwoPartJd tai = info.conditions.time->tai;
  if (!a.have_origin) {
    a.origin_tai = tai;
    a.have_origin = true;
  }
  const double t_s = ((tai.jd1 - a.origin_tai.jd1) + (tai.jd2 - a.origin_tai.jd2)) * kSecondsPerDay;
  a.frames[head_index].push_back(
      {t_s, solve::MatchedFrame{info.name, info.conditions, solution.matched}});
  a.elapsed_s = std::max(a.elapsed_s, t_s);
  a.epochs = epochs_locked(a, nullptr).size();
  std::size_t total = 0;
  for (const auto& f : a.frames) total += f.size();
  a.collection_done = (a.spec.frames > 0 && a.epochs >= a.spec.frames) ||
                      (a.spec.duration_s > 0.0 && a.elapsed_s >= a.spec.duration_s - 1e-3) ||
                      a.epochs >= limits_.max_frames ||
                      total >= 4 * static_cast<std::size_t>(limits_.max_frames);
  const auto now = Clock::now();
  if (a.collection_done ||
      now - a.last_progress >= std::chrono::duration<double>(1.0 / limits_.progress_max_rate_hz)) {
    a.last_progress = now;
    publish_progress_locked(a);
  }
  if (a.collection_done) work_cv_.notify_all();
}

void HeadSetManager::worker_loop() {
  std::unique_lock lock(mutex_);
  for (;;) {
    work_cv_.wait(lock, [&] { return stopping_ || active_.has_value(); });
    const auto fail = [&](const std::string& reason) {
      CalibrationStatusUpdate u = status_of(active_->spec, CalibrationState::kFailed);
      u.frames_collected = static_cast<std::uint32_t>(active_->epochs);
      u.reason = reason;
      active_.reset();
      active_last_.reset();
      cancel_fit_ = false;
      publish_locked(std::move(u));
    };
    if (stopping_) {
      if (active_) fail("cancelled: the daemon is stopping");
      return;
    }
    const double bound_s = std::min(limits_.max_duration_s, limits_.max_collection_s);
    const auto deadline = active_->started + std::chrono::duration_cast<Clock::duration>(
                                                 std::chrono::duration<double>(bound_s));
    const bool done = work_cv_.wait_until(lock, deadline, [&] {
      return stopping_ || active_->collection_done || !active_->cancelled_by.empty();
    });
    if (stopping_) continue;
    Active& a = *active_;
    if (!a.cancelled_by.empty()) {
      fail("cancelled by '" + a.cancelled_by + "' while collecting");
      continue;
    }
    if (!done || a.epochs < limits_.min_frames) {
      std::ostringstream m;
      m << (done ? "only " : "collection timed out with ") << a.epochs
        << " epochs of simultaneous frames of all heads (min_frames " << limits_.min_frames
        << "); frames per head:";
      for (std::size_t h = 0; h < heads_.size(); ++h)
        m << " " << heads_[h].id << " " << a.frames[h].size();
      fail(m.str());
      continue;
    }
    double tolerance_s = 0.0;
    const std::vector<std::vector<std::size_t>> pairs = epochs_locked(a, &tolerance_s);
    const std::size_t wanted =
        a.spec.frames > 0 ? std::min<std::size_t>(a.spec.frames, pairs.size()) : pairs.size();
    std::vector<std::vector<solve::MatchedFrame>> epochs(heads_.size());
    for (std::size_t e = 0; e < wanted; ++e) {
      for (std::size_t h = 0; h < heads_.size(); ++h)
        epochs[h].push_back(std::move(a.frames[h][pairs[e][h]].frame));
    }
    a.state = CalibrationState::kFitting;
    cancel_fit_ = false;
    const CalibrationRequestSpec spec = a.spec;
    const std::optional<calib::HeadSetRecord> rollback = a.rollback;
    lock.unlock();
    CalibrationStatusUpdate final_state = rollback
                                              ? process_rollback(spec, std::move(epochs), *rollback)
                                              : process(spec, std::move(epochs), tolerance_s);
    lock.lock();
    if (stopping_) cancel_fit_ = true;
    active_.reset();
    active_last_.reset();
    publish_locked(std::move(final_state));
  }
}

std::vector<std::string> HeadSetManager::head_problems(std::size_t h,
                                                       const calib::Table1Statistics& t_out,
                                                       const calib::Table1Statistics& t_before,
                                                       const calib::SensorModel& model) const {
  std::vector<std::string> problems;
  std::ostringstream m;
  m.precision(3);
  const auto add = [&] {
    problems.push_back(m.str());
    m.str("");
  };
  if (t_out.count == 0) problems.push_back("no held-out stars to validate on");
  if (!(t_out.total_true_rms_arcsec <= limits_.accept_max_rms_out_of_sample_arcsec)) {
    m << "held-out RMS " << t_out.total_true_rms_arcsec << "\" above the bound "
      << limits_.accept_max_rms_out_of_sample_arcsec << "\"";
    add();
  }
  if (!(t_out.total_true_rms_arcsec <
        limits_.accept_max_rms_ratio * t_before.total_true_rms_arcsec)) {
    m << "held-out RMS " << t_out.total_true_rms_arcsec << "\" not below "
      << limits_.accept_max_rms_ratio << " x the model in use (" << t_before.total_true_rms_arcsec
      << "\")";
    add();
  }
  const calib::InstallationAngles total =
      calib::installation_difference(model, *heads_[h].commissioned);
  const double tilt = rad_to_arcsec(std::hypot(total.tilt_x_rad, total.tilt_y_rad));
  const double roll = rad_to_arcsec(std::fabs(total.roll_rad));
  if (!(std::max(tilt, roll) <= limits_.accept_max_installation_change_arcsec)) {
    m << "installation off the commissioned " << heads_[h].commissioned_id << " by tilt " << tilt
      << "\", roll " << roll << "\" (above the bound "
      << limits_.accept_max_installation_change_arcsec << "\")";
    add();
  }
  return problems;
}

void HeadSetManager::apply(const std::string& id,
                           std::vector<std::shared_ptr<const calib::SensorModel>> models) {
  // The commit point: current.json -> the set record (one rename), then every head at once.
  make_current(limits_.calibration_dir, id + ".json");
  if (on_apply_) on_apply_(models, id);
  std::lock_guard lock(mutex_);
  set_id_ = id;
}

CalibrationStatusUpdate HeadSetManager::process(
    const CalibrationRequestSpec& spec, std::vector<std::vector<solve::MatchedFrame>> epochs,
    double tolerance_s) {
  CalibrationStatusUpdate u = status_of(spec, CalibrationState::kFitting);
  u.frames_collected = static_cast<std::uint32_t>(epochs.front().size());
  u.progress = 1.0;
  publish(u);
  const auto cancelled_reason = [&] {
    std::lock_guard lock(mutex_);
    return stopping_ ? std::string("cancelled: the daemon is stopping") : cancel_reason_;
  };
  try {
    const std::vector<HeadModel> before = models_in_use_();
    if (before.size() != heads_.size())
      throw InputError("set calibration: the models in use do not match the heads");
    std::vector<calib::HeadSetHead> in(heads_.size());
    for (std::size_t h = 0; h < heads_.size(); ++h) {
      in[h].id = heads_[h].id;
      in[h].nominal_base_from_head = heads_[h].nominal_base_from_head;
      const calib::SensorModel& b = *before[h].model;
      in[h].initial =
          b.type() == calib::SensorModelType::kPhysical
              ? b
              : calib::SensorModel::nominal(calib::SensorModelType::kPhysical, b.geometry());
      for (const solve::MatchedFrame& f : epochs[h])
        in[h].frames.push_back(request_calibration_frame(f, spec));
    }
    calib::HeadSetRunOptions options;
    options.set.fit.mode = spec.mode;
    options.set.fit.min_stars_per_frame = static_cast<int>(limits_.min_stars_per_frame);
    options.set.fit.max_solver_time_s =
        limits_.max_fit_time_s / (2.0 * (options.set.fit.max_rejection_rounds + 1));
    options.set.fit.cancelled = [this] { return cancel_fit_.load(); };
    options.holdout_every = limits_.holdout_every;
    const calib::HeadSetRun run = calib::run_head_set_calibration(in, options);
    if (cancel_fit_) {
      u.state = CalibrationState::kFailed;
      u.reason = cancelled_reason() + " while fitting";
      return u;
    }
    u.state = CalibrationState::kValidating;
    u.stars_used = static_cast<std::uint32_t>(run.fit.stars_used);
    u.stars_rejected = static_cast<std::uint32_t>(run.fit.outliers_rejected);
    publish(u);

    // Every head: its new model at its configured mounting, scored on the held-out epochs
    // against its model in use on the same frames.
    std::vector<std::shared_ptr<const calib::SensorModel>> models;
    std::vector<std::string> problems;
    nlohmann::json validation = nlohmann::json::array();
    double worst_out = 0.0, worst_before = 0.0, worst_in = 0.0;
    for (std::size_t h = 0; h < heads_.size(); ++h) {
      const calib::HeadSetHeadFit& hf = run.fit.heads[h];
      auto model = std::make_shared<const calib::SensorModel>(calib::model_with_mounting(
          hf.model, heads_[h].nominal_base_from_head, hf.base_from_head));
      std::vector<calib::CalibrationFrame> held;
      for (std::size_t k : run.held_out) {
        if (in[h].frames[k].stars.size() >= limits_.min_stars_per_frame)
          held.push_back(calib::frame_in_head(in[h].frames[k], heads_[h].nominal_base_from_head));
      }
      const calib::Table1Statistics t_out = calib::held_out_statistics(held, *model);
      const calib::Table1Statistics t_before = calib::held_out_statistics(held, *before[h].model);
      worst_out = std::max(worst_out, t_out.total_true_rms_arcsec);
      worst_before = std::max(worst_before, t_before.total_true_rms_arcsec);
      worst_in = std::max(worst_in, run.in_sample[h].total_true_rms_arcsec);
      for (const std::string& p : head_problems(h, t_out, t_before, *model))
        problems.push_back("head '" + heads_[h].id + "': " + p);
      validation.push_back({{"head", heads_[h].id},
                            {"previous_calibration_id", before[h].calibration_id},
                            {"held_out_rms_arcsec", t_out.total_true_rms_arcsec},
                            {"held_out_rms_before_arcsec", t_before.total_true_rms_arcsec},
                            {"held_out_stars", t_out.count}});
      models.push_back(std::move(model));
    }
    if (!run.fit.converged)
      problems.insert(problems.begin(), "the joint fit did not converge (iteration or time limit)");
    if (!run.fit.covariance_ok) problems.push_back("joint covariance rank deficient");
    // The worst head's figures (the status has one of each; the record has every head's).
    u.rms_in_sample_rad = arcsec_to_rad(worst_in);
    u.rms_out_of_sample_rad = arcsec_to_rad(worst_out);
    u.rms_before_rad = arcsec_to_rad(worst_before);

    nlohmann::json doc =
        calib::head_set_record_json(run, std::chrono::system_clock::now(), software_version());
    doc["provenance"] = {
        {"source", "startrackd remote set calibration"},
        {"requester", spec.requester},
        {"request_id", spec.request_id},
        {"dry_run", spec.dry_run},
        {"previous_set_calibration_id", set_id_in_use()},
        {"holdout_every", limits_.holdout_every},
        {"epoch_tolerance_s", tolerance_s},
        {"epochs", epochs.front().size()},
        {"overrides", overrides_of(spec)},
        {"validation", validation},
        {"first_utc", astro::format_utc_iso8601(epochs.front().front().conditions.time->utc)},
        {"last_utc", astro::format_utc_iso8601(epochs.front().back().conditions.time->utc)}};
    doc["id"] = calib::calibration_content_id(doc);
    const std::string id = doc["id"].get<std::string>();
    if (!problems.empty()) {
      u.state = CalibrationState::kRejected;
      u.reason = "validation: " + join(problems, "; ");
      return u;
    }
    u.reason = join(run.fit.warnings, "; ");
    std::error_code ec;
    std::filesystem::create_directories(limits_.calibration_dir, ec);
    if (ec)
      throw InputError("set calibration directory " + limits_.calibration_dir.string() +
                       " cannot be created: " + ec.message());
    calib::write_json_file(doc, limits_.calibration_dir / (id + ".json"));
    u.calibration_id_new = id;
    {
      std::lock_guard lock(mutex_);
      if (stopping_ || cancel_fit_) {
        u.state = CalibrationState::kFailed;
        u.reason = (stopping_ ? std::string("cancelled: the daemon is stopping") : cancel_reason_) +
                   " (set written, not applied)";
        return u;
      }
    }
    if (spec.dry_run) {
      u.state = CalibrationState::kDryRunDone;
      return u;
    }
    apply(id, std::move(models));
    u.state = CalibrationState::kApplied;
    return u;
  } catch (const std::exception& e) {
    u.state = CalibrationState::kFailed;
    u.reason = cancel_fit_ ? cancelled_reason() + " (" + e.what() + ")" : std::string(e.what());
    return u;
  }
}

CalibrationStatusUpdate HeadSetManager::process_rollback(
    const CalibrationRequestSpec& spec, std::vector<std::vector<solve::MatchedFrame>> epochs,
    const calib::HeadSetRecord& record) {
  CalibrationStatusUpdate u = status_of(spec, CalibrationState::kValidating);
  u.model = "physical";
  u.calibration_id_new = spec.rollback_id;
  u.frames_collected = static_cast<std::uint32_t>(epochs.front().size());
  u.progress = 1.0;
  publish(u);
  try {
    const std::vector<HeadModel> before = models_in_use_();
    std::vector<std::shared_ptr<const calib::SensorModel>> models;
    std::vector<std::string> problems;
    double worst_out = 0.0, worst_before = 0.0;
    for (std::size_t h = 0; h < heads_.size(); ++h) {
      auto model = std::make_shared<const calib::SensorModel>(calib::model_with_mounting(
          record.heads[h].model, heads_[h].nominal_base_from_head, record.heads[h].base_from_head));
      // Every epoch is out of sample for a stored set.
      std::vector<calib::CalibrationFrame> frames;
      for (const solve::MatchedFrame& f : epochs[h])
        frames.push_back(calib::frame_in_head(request_calibration_frame(f, spec),
                                              heads_[h].nominal_base_from_head));
      const calib::Table1Statistics t_out = calib::held_out_statistics(frames, *model);
      const calib::Table1Statistics t_before = calib::held_out_statistics(frames, *before[h].model);
      worst_out = std::max(worst_out, t_out.total_true_rms_arcsec);
      worst_before = std::max(worst_before, t_before.total_true_rms_arcsec);
      u.stars_used += static_cast<std::uint32_t>(t_out.count);
      for (const std::string& p : head_problems(h, t_out, t_before, *model))
        problems.push_back("head '" + heads_[h].id + "': " + p);
      models.push_back(std::move(model));
    }
    u.rms_out_of_sample_rad = arcsec_to_rad(worst_out);
    u.rms_before_rad = arcsec_to_rad(worst_before);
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
    apply(spec.rollback_id, std::move(models));
    u.reason = "rolled back to " + spec.rollback_id + " (every head)";
    u.state = CalibrationState::kApplied;
    return u;
  } catch (const std::exception& e) {
    u.state = CalibrationState::kFailed;
    u.reason = e.what();
    return u;
  }
}

}  // namespace startrack::daemon
