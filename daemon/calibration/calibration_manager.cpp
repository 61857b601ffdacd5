#include "daemon/calibration/calibration_manager.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <exception>
#include <sstream>
#include <utility>

#include <nlohmann/json.hpp>

#include "core/calib/calibration_file.hpp"
#include "core/calib/multi_frame_fit.hpp"
#include "core/calib/validation.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

#ifndef STARTRACK_VERSION
#define STARTRACK_VERSION "unknown"
#endif

namespace startrack::daemon {

namespace {

using Clock = std::chrono::steady_clock;

// Frame times are two-part Julian dates: a duration is reached to within a millisecond.
constexpr double kDurationSlack_s = 1e-3;

std::string now_utc_iso() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &tm);
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  char out[48];
  std::snprintf(out, sizeof out, "%s.%03dZ", text, static_cast<int>(ms));
  return out;
}

std::string join(const std::vector<std::string>& parts, const char* separator) {
  std::string out;
  for (const std::string& p : parts) {
    if (!out.empty()) out += separator;
    out += p;
  }
  return out;
}

nlohmann::json stats_json(const calib::Table1Statistics& t, const std::string& label) {
  const auto axis = [](const calib::AxisStatistics& a) {
    return nlohmann::json{{"largest_abs_arcsec", a.largest_abs_arcsec},
                          {"mean_abs_arcsec", a.mean_abs_arcsec},
                          {"rms_arcsec", a.rms_arcsec}};
  };
  return {{"label", label},
          {"count", t.count},
          {"ra", axis(t.ra)},
          {"dec", axis(t.dec)},
          {"ra_cosdec", axis(t.ra_cosdec)},
          {"angle", axis(t.angle)},
          {"total_sigma_arcsec", t.total_sigma_arcsec},
          {"total_true_rms_arcsec", t.total_true_rms_arcsec}};
}

nlohmann::json site_json(const astro::Site& s) {
  return {{"longitude_deg", rad_to_deg(s.longitude_rad)},
          {"latitude_deg", rad_to_deg(s.latitude_rad)},
          {"height_m", s.height_m}};
}

nlohmann::json weather_json(const astro::Weather& w) {
  return {{"pressure_hpa", w.pressure_hpa},
          {"temperature_c", w.temperature_c},
          {"relative_humidity", w.relative_humidity},
          {"wavelength_um", w.wavelength_um}};
}

// The held-out statistics of `model` on `frames` (optical: each frame's attitude from its
// own stars with that model).
calib::Table1Statistics held_out_statistics(const std::vector<calib::CalibrationFrame>& frames,
                                            const calib::SensorModel& model,
                                            calib::CalibrationMode mode) {
  std::vector<calib::StarComparison> all;
  for (const calib::CalibrationFrame& f : frames) {
    const Eigen::Matrix3d attitude = mode == calib::CalibrationMode::kOptical
                                         ? calib::solve_frame_attitude(f, model)
                                         : Eigen::Matrix3d::Identity();
    const auto c = calib::compare_frame(f, model, attitude);
    all.insert(all.end(), c.begin(), c.end());
  }
  return calib::table1_statistics(all);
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
  if (conditions_.site) astro::validate_site(*conditions_.site, "the configured site");
  astro::validate_weather(conditions_.weather, "the configured weather");
  if (!std::isfinite(conditions_.dut1_s) || std::fabs(conditions_.dut1_s) > astro::kMaxAbsDut1_s) {
    throw_bad_value("dut1_s", conditions_.dut1_s, "the configured conditions",
                    "is outside [-0.9, 0.9] s");
  }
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

CalibrationStatusUpdate CalibrationManager::base_status_locked(const CalibrationRequestSpec& spec,
                                                               CalibrationState state) const {
  CalibrationStatusUpdate u;
  u.request_id = spec.request_id;
  u.state = state;
  u.frames_wanted = spec.frames;
  u.model = spec.model;
  return u;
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

bool CalibrationManager::submit(const CalibrationRequestSpec& spec) {
  std::lock_guard lock(mutex_);
  const auto reject = [&](const std::string& reason) {
    CalibrationStatusUpdate u = base_status_locked(spec, CalibrationState::kRejected);
    u.reason = reason;
    publish_locked(std::move(u));
    // The status topic keeps the last sample per sensor: end on the running request's state.
    if (active_ && active_last_) publish_locked(*active_last_, true);
    return false;
  };
  if (stopping_) return reject("the calibration manager is stopping");
  const auto now = Clock::now();
  while (!request_times_.empty() && now - request_times_.front() > std::chrono::seconds(60)) {
    request_times_.pop_front();
  }
  request_times_.push_back(now);
  if (request_times_.size() > limits_.max_requests_per_minute) {
    return reject("flood: more than " + std::to_string(limits_.max_requests_per_minute) +
                  " requests in the last minute (max_requests_per_minute)");
  }
  const std::string problem = request_problem(spec, limits_, conditions_);
  if (!problem.empty()) return reject(problem);
  if (active_) {
    return reject("busy with request '" + active_->spec.request_id + "' from '" +
                  active_->spec.requester + "' (" + to_string(active_->state) +
                  "): rejected, not queued");
  }
  Active a;
  a.spec = spec;
  a.started = now;
  a.last_progress = now;
  active_ = std::move(a);
  publish_progress_locked(*active_);
  work_cv_.notify_all();
  return true;
}

void CalibrationManager::publish_progress_locked(const Active& a) {
  CalibrationStatusUpdate u = base_status_locked(a.spec, CalibrationState::kCollecting);
  u.frames_collected = static_cast<std::uint32_t>(a.frames.size());
  double progress = 0.0;
  if (a.spec.frames > 0) {
    progress = static_cast<double>(a.frames.size()) / a.spec.frames;
  }
  if (a.spec.duration_s > 0.0) progress = std::max(progress, a.elapsed_s / a.spec.duration_s);
  u.progress = a.collection_done ? 1.0 : std::clamp(progress, 0.0, 1.0);
  publish_locked(std::move(u));
}

void CalibrationManager::on_frame(const solve::FrameSolution& solution, const FrameTimeInfo& info) {
  if (solution.status != solve::SolveStatus::kValid &&
      solution.status != solve::SolveStatus::kDegraded) {
    return;
  }
  if (!info.time || solution.matched.size() < limits_.min_stars_per_frame) return;
  std::lock_guard lock(mutex_);
  if (!active_ || active_->state != CalibrationState::kCollecting || active_->collection_done) {
    return;
  }
  Active& a = *active_;
  const astro::TwoPartJd tai = info.time->tai;
  if (a.frames.empty()) a.first_tai = tai;
  a.elapsed_s = ((tai.jd1 - a.first_tai.jd1) + (tai.jd2 - a.first_tai.jd2)) * kSecondsPerDay;
  a.frames.push_back(solve::MatchedFrame{info.name, *info.time, solution.matched});
  const std::size_t n = a.frames.size();
  a.collection_done =
      (a.spec.frames > 0 && n >= a.spec.frames) ||
      (a.spec.duration_s > 0.0 && a.elapsed_s >= a.spec.duration_s - kDurationSlack_s) ||
      n >= limits_.max_frames;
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
        CalibrationStatusUpdate u = base_status_locked(active_->spec, CalibrationState::kFailed);
        u.frames_collected = static_cast<std::uint32_t>(active_->frames.size());
        u.reason = "cancelled: the daemon is stopping";
        active_.reset();
        active_last_.reset();
        publish_locked(std::move(u));
      }
      return;
    }
    const auto deadline =
        active_->started + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(limits_.max_duration_s));
    const bool done =
        work_cv_.wait_until(lock, deadline, [&] { return stopping_ || active_->collection_done; });
    if (stopping_) continue;  // cancelled above
    Active& a = *active_;
    if (!done || a.frames.size() < limits_.min_frames) {
      CalibrationStatusUpdate u = base_status_locked(a.spec, CalibrationState::kFailed);
      u.frames_collected = static_cast<std::uint32_t>(a.frames.size());
      std::ostringstream m;
      if (!done) {
        m << "collection timed out after max_duration_s " << limits_.max_duration_s << " s with "
          << a.frames.size() << " usable frames";
      } else {
        m << "only " << a.frames.size() << " usable frames collected (min_frames "
          << limits_.min_frames << ")";
      }
      u.reason = m.str();
      active_.reset();
      active_last_.reset();
      publish_locked(std::move(u));
      continue;
    }
    a.state = CalibrationState::kFitting;
    const CalibrationRequestSpec spec = a.spec;
    std::vector<solve::MatchedFrame> frames = std::move(a.frames);
    lock.unlock();
    CalibrationStatusUpdate final_state = process(spec, std::move(frames));
    lock.lock();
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
  {
    std::lock_guard lock(mutex_);
    before = model_;
    id_before = calibration_id_;
    u = base_status_locked(spec, CalibrationState::kFitting);
  }
  u.frames_collected = static_cast<std::uint32_t>(frames.size());
  u.progress = 1.0;
  publish(u);
  try {
    const calib::SensorModelType type =
        calib::sensor_model_type_from_string(spec.model, "the request's model");
    const astro::Weather weather = spec.weather.value_or(conditions_.weather);
    const double dut1_s = spec.dut1_s.value_or(conditions_.dut1_s);
    const std::optional<astro::Site> site = spec.site ? spec.site : conditions_.site;
    std::vector<calib::CalibrationFrame> train, test;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      calib::CalibrationFrame f =
          spec.mode == calib::CalibrationMode::kLeading
              ? solve::leading_calibration_frame(frames[k], *site, weather, dut1_s)
              : solve::optical_calibration_frame(frames[k], dut1_s);
      (k % limits_.holdout_every == limits_.holdout_every - 1 ? test : train)
          .push_back(std::move(f));
    }
    calib::MultiFrameOptions options;
    options.mode = spec.mode;
    options.max_solver_time_s = limits_.max_fit_time_s / (options.max_rejection_rounds + 1);
    options.cancelled = [this] { return cancel_fit_.load(); };
    options.initial =
        before->type() == type ? *before : calib::SensorModel::nominal(type, before->geometry());
    const calib::MultiFrameResult fit = calib::fit_multi_frame(train, options);

    // In-sample: the fitted frames' inlier stars.
    std::vector<calib::StarComparison> in_sample;
    for (std::size_t k = 0; k < train.size(); ++k) {
      if (!fit.frames[k].used) continue;
      std::vector<std::size_t> use;
      for (std::size_t i = 0; i < fit.frames[k].inlier.size(); ++i) {
        if (fit.frames[k].inlier[i]) use.push_back(i);
      }
      if (use.empty()) continue;
      const auto c =
          calib::compare_frame(train[k], fit.model, fit.frames[k].base_from_reference, use);
      in_sample.insert(in_sample.end(), c.begin(), c.end());
    }
    const calib::Table1Statistics t_in = calib::table1_statistics(in_sample);
    u.state = CalibrationState::kValidating;
    u.stars_used = static_cast<std::uint32_t>(fit.stars_used);
    u.stars_rejected = static_cast<std::uint32_t>(fit.outliers_rejected);
    u.rms_in_sample_rad = arcsec_to_rad(t_in.total_true_rms_arcsec);
    publish(u);

    const calib::Table1Statistics t_out = held_out_statistics(test, fit.model, spec.mode);
    const calib::Table1Statistics t_before = held_out_statistics(test, *before, spec.mode);
    const calib::InstallationAngles change = calib::installation_difference(fit.model, *before);
    const double tilt_change_arcsec =
        rad_to_arcsec(std::hypot(change.tilt_x_rad, change.tilt_y_rad));
    const double roll_change_arcsec = rad_to_arcsec(std::fabs(change.roll_rad));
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
    if (t_out.count == 0) problems.push_back("no held-out stars to validate on");
    if (!(t_out.total_true_rms_arcsec <= limits_.accept_max_rms_out_of_sample_arcsec)) {
      m << "held-out RMS " << t_out.total_true_rms_arcsec << "\" above the bound "
        << limits_.accept_max_rms_out_of_sample_arcsec << "\"";
      problems.push_back(m.str());
      m.str("");
    }
    if (!(t_out.total_true_rms_arcsec <
          limits_.accept_max_rms_ratio * t_before.total_true_rms_arcsec)) {
      m << "held-out RMS " << t_out.total_true_rms_arcsec << "\" not below "
        << limits_.accept_max_rms_ratio << " x the model in use (" << t_before.total_true_rms_arcsec
        << "\")";
      problems.push_back(m.str());
      m.str("");
    }
    if (!(std::max(tilt_change_arcsec, roll_change_arcsec) <=
          limits_.accept_max_installation_change_arcsec)) {
      m << "installation change (tilt " << tilt_change_arcsec << "\", roll " << roll_change_arcsec
        << "\") above the bound " << limits_.accept_max_installation_change_arcsec << "\"";
      problems.push_back(m.str());
      m.str("");
    }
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

    calib::CalibrationRecord record;
    record.created_utc = now_utc_iso();
    record.software_version = STARTRACK_VERSION;
    record.mode = calib::to_string(spec.mode);
    record.model = fit.model;
    record.param_free = fit.param_free;
    record.covariance = fit.covariance;
    record.warnings = fit.warnings;
    record.statistics = {
        {"in_sample", stats_json(t_in, "in-sample (inlier stars of the fitted frames)")},
        {"out_of_sample", stats_json(t_out, "out-of-sample (held-out frames)")},
        {"before_out_of_sample",
         stats_json(t_before, "model in use before, on the same held-out frames")},
        {"installation_change_arcsec",
         {{"tilt_x", rad_to_arcsec(change.tilt_x_rad)},
          {"tilt_y", rad_to_arcsec(change.tilt_y_rad)},
          {"roll", rad_to_arcsec(change.roll_rad)}}},
        {"rms_px", fit.rms_px},
        {"stars_used", fit.stars_used},
        {"outliers_rejected", fit.outliers_rejected},
        {"chi_square", fit.chi_square},
        {"degrees_of_freedom", fit.degrees_of_freedom},
        {"covariance_ok", fit.covariance_ok}};
    nlohmann::json frame_list = nlohmann::json::array();
    for (std::size_t k = 0; k < frames.size(); ++k) {
      frame_list.push_back({{"name", frames[k].name},
                            {"utc", astro::format_utc_iso8601(frames[k].time.utc)},
                            {"stars", frames[k].stars.size()},
                            {"held_out", k % limits_.holdout_every == limits_.holdout_every - 1}});
    }
    record.provenance = {{"source", "startrackd remote calibration"},
                         {"requester", spec.requester},
                         {"request_id", spec.request_id},
                         {"model_requested", spec.model},
                         {"dry_run", spec.dry_run},
                         {"previous_calibration_id", id_before},
                         {"holdout_every", limits_.holdout_every},
                         {"dut1_s", dut1_s},
                         {"weather", weather_json(weather)},
                         {"first_utc", astro::format_utc_iso8601(frames.front().time.utc)},
                         {"last_utc", astro::format_utc_iso8601(frames.back().time.utc)},
                         {"frames", frame_list}};
    if (site) record.provenance["site"] = site_json(*site);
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
      if (stopping_) {
        u.state = CalibrationState::kFailed;
        u.reason =
            "cancelled: the daemon is stopping (fit written to " + path.string() + ", not applied)";
        return u;
      }
    }
    if (spec.dry_run) {
      u.state = CalibrationState::kDryRunDone;
      return u;
    }
    make_current(limits_.calibration_dir, path.filename().string());
    auto model = std::make_shared<const calib::SensorModel>(fit.model);
    if (on_apply_) on_apply_(model, record.id);
    std::lock_guard lock(mutex_);
    model_ = std::move(model);
    calibration_id_ = record.id;
    u.state = CalibrationState::kApplied;
    return u;
  } catch (const std::exception& e) {
    u.state = CalibrationState::kFailed;
    u.reason = cancel_fit_ ? std::string("cancelled: the daemon is stopping (") + e.what() + ")"
                           : std::string(e.what());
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
