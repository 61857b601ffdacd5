#include "daemon/service/daemon_service.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/participant.hpp"
#include "adapters/dds/security.hpp"
#include "adapters/dds/topic.hpp"
#include "adapters/systemd/service_notifier.hpp"
#include "core/astro/earth_orientation.hpp"
#include "core/astro/posix_time.hpp"
#include "core/astro/time_scales.hpp"
#include "core/catalog/star_catalog.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/solve/frame_conditions.hpp"
#include "core/solve/solve_session.hpp"
#include "core/solve/solver_settings.hpp"
#include "daemon/calibration/calibration_manager.hpp"
#include "daemon/pipeline/bounded_thread.hpp"
#include "daemon/pipeline/pipeline.hpp"
#include "daemon/service/base_attitude_in_use.hpp"
#include "daemon/service/health_report.hpp"
#include "daemon/service/instance_lock.hpp"
#include "daemon/service/messages.hpp"
#include "daemon/service/path_checks.hpp"
#include "daemon/service/pixel_correction_keeper.hpp"
#include "daemon/service/ros2_output.hpp"
#include "daemon/service/site_in_use.hpp"
#include "plugins/frame_source.hpp"

namespace startrack::daemon {

namespace {

using namespace std::chrono_literals;

// DDS Security as configured, for --check-config and the start-up log.
std::string dds_security_text(const Settings& s) {
  if (!s.dds.security) {
    return "DDS Security OFF: UNSECURED (any process on the network may publish "
           "CalibrationRequest, ShipPosition or Attitude under this sensor id; lab use only; "
           "give dds.security or dds.security_file, docs/operations.md \"DDS Security\")";
  }
  return "DDS Security on: identity " + s.dds.security->identity_certificate.string() +
         ", permissions " + s.dds.security->permissions.string() + " (from " +
         s.dds.security->source + ")";
}

// The id of the configured sensor model (the commissioned installation).
std::string configured_model_id(const Settings& s) {
  return s.sensor_model.calibration_id.empty()
             ? std::string("configured-") + s.sensor_model.model.name()
             : s.sensor_model.calibration_id;
}

// The calibration limits; the commissioned installation is the configured sensor model's.
CalibrationLimits limits_of(const Settings& s) {
  const CalibrationSettings& c = s.calibration;
  CalibrationLimits l;
  l.commissioned = std::make_shared<const calib::SensorModel>(s.sensor_model.model);
  l.commissioned_id = configured_model_id(s);
  l.allow_request_overrides = c.allow_request_overrides;
  l.max_collection_s = c.max_collection_s;
  l.max_frames = static_cast<std::uint32_t>(c.max_frames);
  l.max_duration_s = c.max_duration_s;
  l.min_frames = static_cast<std::uint32_t>(c.min_frames);
  l.holdout_every = static_cast<std::uint32_t>(c.holdout_every);
  l.accept_max_rms_out_of_sample_arcsec = c.accept_max_rms_out_of_sample_arcsec;
  l.accept_max_rms_ratio = c.accept_max_rms_ratio;
  l.accept_max_installation_change_arcsec = c.accept_max_installation_change_arcsec;
  l.max_requests_per_minute = static_cast<std::uint32_t>(c.max_requests_per_minute);
  l.calibration_dir = c.dir;
  return l;
}

plugins::SourceContext source_context_of(const Settings& s) {
  return {s.source.key_path, s.config_dir.string(), s.state_dir.string(), s.source_name,
          [](plugins::LogLevel level, const std::string& line) {
            spdlog::log(
                level == plugins::LogLevel::kWarn ? spdlog::level::warn : spdlog::level::info, "{}",
                line);
          }};
}

// The model at start-up: the calibration folder's current one, else (current.json or its
// target corrupt, or for another detector) the last good one, else the configured one.
// `fallback` (when given) gets why current.json was not used ("" when it was, or is absent).
solve::ModelInUse initial_model(const Settings& s, std::string* fallback = nullptr) {
  if (!s.sensor_model.calibration_file) {
    const calib::NominalGeometry& configured = s.sensor_model.model.geometry();
    const StartupCalibration start =
        load_startup_calibration(s.calibration.dir, [&](const calib::SensorModel& m) {
          if (m.geometry().width_px == configured.width_px &&
              m.geometry().height_px == configured.height_px)
            return std::string();
          return "is for a " + std::to_string(m.geometry().width_px) + " x " +
                 std::to_string(m.geometry().height_px) + " px detector, the configured one is " +
                 std::to_string(configured.width_px) + " x " +
                 std::to_string(configured.height_px) + " px";
        });
    if (!start.fallback_reason.empty()) {
      spdlog::error("calibration in {}: {}", s.calibration.dir.string(), start.fallback_reason);
      if (fallback) *fallback = start.fallback_reason;
    }
    if (start.calibration) {
      spdlog::info("sensor model: calibration {} ({}) from {}", start.calibration->id,
                   start.calibration->model->name(), start.calibration->path.string());
      return {start.calibration->model, start.calibration->id};
    }
  }
  return {std::make_shared<const calib::SensorModel>(s.sensor_model.model), configured_model_id(s)};
}

std::string status_line(const PipelineCounters& c, const plugins::SourceHealth& h,
                        const solve::ModelInUse& model, double solve_rate_hz) {
  char text[256];
  std::snprintf(
      text, sizeof text,
      "camera %s; %llu frames, %llu valid, %llu dropped; %.1f solutions/s; model %s",
      plugins::to_string(h.state), static_cast<unsigned long long>(c.received),
      static_cast<unsigned long long>(c.valid),
      static_cast<unsigned long long>(c.dropped_queue_full + c.dropped_stale +
                                      h.dropped_incomplete + h.dropped_timeout + h.dropped_other),
      solve_rate_hz, model.calibration_id.c_str());
  return text;
}

}  // namespace

std::string check_service_config(const Settings& settings) {
  // Every path of the configuration, as what it is: the directories the daemon writes in,
  // the files it (or a later start) reads, each opened by its own reader.
  check_writable_directory(settings.state_dir, "state_dir", "the state directory",
                           settings.source_name);
  check_writable_directory(settings.calibration.dir, "calibration.dir",
                           "where calibrations are written", settings.source_name);
  const auto opened = [&](const char* key, const char* what, const auto& open) {
    try {
      return open();
    } catch (const InputError& e) {
      throw InputError(std::string(key) + " (" + what + ", from " + settings.source_name +
                       "): " + e.what());
    }
  };
  const catalog::StarCatalog catalog = opened(
      "catalog", "the star catalog", [&] { return catalog::StarCatalog::open(settings.catalog); });
  const ident::PatternDatabase db = opened("database", "the pattern database", [&] {
    return ident::PatternDatabase::open(settings.database);
  });
  if (settings.time.iers_file) {
    (void)opened("time.iers_file", "the IERS finals2000A table",
                 [&] { return astro::IersTable::load_finals2000a(*settings.time.iers_file); });
  }
  if (settings.dds.security) dds::check_security_files(*settings.dds.security);
  const solve::ModelInUse model = initial_model(settings);
  validate_limits(limits_of(settings));
  // The plugin validates its own section; a source is built and dropped again at once.
  {
    auto source = plugins::make_source(settings.source.type, settings.source.section,
                                       source_context_of(settings));
  }
  return "configuration " + settings.source_name + " is valid: sensor " + settings.sensor_id +
         ", source " + settings.source.type + ", model " + model.model->name() + " (" +
         model.calibration_id + "), database " + settings.database.string() + " (" +
         std::to_string(db.stars().size()) + " stars), catalog " + settings.catalog.string() +
         " (" + std::to_string(catalog.size()) + " stars), " + dds_security_text(settings);
}

namespace {

// Stage: everything the configuration can refuse, opened before any thread starts.
struct ServiceInputs {
  explicit ServiceInputs(const Settings& settings)
      : db(ident::PatternDatabase::open(settings.database)),
        initial(initial_model(settings, &calibration_fallback)) {
    spdlog::info("pattern database {} ({} stars)", settings.database.string(), db.stars().size());
    if (settings.time.iers_file)
      iers = astro::IersTable::load_finals2000a(*settings.time.iers_file);
    source = plugins::make_source(settings.source.type, settings.source.section,
                                  source_context_of(settings));
    spdlog::info("frame source {} ({})", source->name(), settings.source.key_path);
  }
  std::string calibration_fallback;  // why current.json was not used ("" when it was)
  ident::PatternDatabase db;
  solve::ModelInUse initial;
  std::optional<astro::IersTable> iers;
  std::unique_ptr<plugins::FrameSource> source;
};

// Stage: the DDS participant, its topics, writers and readers.
struct DdsEndpoints {
  explicit DdsEndpoints(const Settings& settings)
      : participant(static_cast<dds_domainid_t>(settings.dds.domain_id), settings.dds.security),
        attitude_topic(participant),
        health_topic(participant),
        status_topic(participant),
        request_topic(participant),
        position_topic(participant),
        attitude_writer(participant, attitude_topic),
        health_writer(participant, health_topic),
        // Every state of every request reaches a live subscriber (a burst of rejections must
        // not overwrite each other); requests are never lost in the reader's cache before they
        // are answered (a flood is rejected one by one).
        status_writer(participant, status_topic, 64),
        request_reader(participant, request_topic, 1024),
        position_reader(participant, position_topic) {
    if (settings.ros2.enabled) ros2.emplace(participant, settings.ros2);
    if (settings.base_attitude.from_dds) {
      // A deep cache: a burst is taken in batches, the oldest beyond it dropped by DDS.
      base_topic.emplace(participant);
      base_reader.emplace(participant, *base_topic, 1024);
    }
    spdlog::info("DDS domain {} up; publishing as sensor '{}'", participant.domain_id(),
                 settings.sensor_id);
    if (settings.dds.security) {
      spdlog::info("{}", dds_security_text(settings));
    } else {
      spdlog::warn("{}", dds_security_text(settings));
    }
  }
  dds::Participant participant;
  dds::Topic<dds::Attitude> attitude_topic;
  dds::Topic<dds::SensorHealth> health_topic;
  dds::Topic<dds::CalibrationStatus> status_topic;
  dds::Topic<dds::CalibrationRequest> request_topic;
  dds::Topic<dds::ShipPosition> position_topic;
  dds::Writer<dds::Attitude> attitude_writer;
  dds::Writer<dds::SensorHealth> health_writer;
  dds::Writer<dds::CalibrationStatus> status_writer;
  dds::Reader<dds::CalibrationRequest> request_reader;
  dds::Reader<dds::ShipPosition> position_reader;
  std::optional<dds::Topic<dds::BaseAttitude>> base_topic;  // base_attitude.from_dds
  std::optional<dds::Reader<dds::BaseAttitude>> base_reader;
  std::optional<Ros2Output> ros2;  // settings.ros2.enabled: rt/ topics beside the native ones
};

// Stage: CalibrationStatus out (thread-safe: the manager and the wire thread both write).
class StatusPublisher {
 public:
  StatusPublisher(dds::Writer<dds::CalibrationStatus>& writer, std::string sensor_id)
      : writer_(writer), sensor_id_(std::move(sensor_id)) {}

  void operator()(const CalibrationStatusUpdate& u) {
    const dds::CalibrationStatus m = status_message(u, sensor_id_);
    try {
      std::lock_guard lock(mutex_);
      writer_.write(m);
    } catch (const std::exception& e) {
      spdlog::error("CalibrationStatus not published: {}", e.what());
    }
    // Request ids, requesters and reasons quoting them came from the wire: escaped.
    if (u.state == CalibrationState::kRejected || u.state == CalibrationState::kFailed) {
      spdlog::warn("calibration {}: {}: {}", escape_for_log(u.request_id), to_string(u.state),
                   escape_for_log(u.reason, 400));
    } else if (u.state != CalibrationState::kCollecting) {
      spdlog::info("calibration {}: {}{}{}", escape_for_log(u.request_id), to_string(u.state),
                   u.reason.empty() ? "" : ": ", escape_for_log(u.reason, 400));
    }
  }

 private:
  dds::Writer<dds::CalibrationStatus>& writer_;
  std::string sensor_id_;
  std::mutex mutex_;
};

// Stage (wire thread, once per poll): ShipPositions and calibration requests from DDS.
void take_wire_messages(const Settings& settings, DdsEndpoints& dds, SiteInUse& site,
                        CalibrationManager& calibration, StatusPublisher& write_status) {
  for (const dds::ShipPosition& p : dds.position_reader.take()) site.offer(p);
  if (!dds.request_reader.wait(200ms)) return;
  for (const dds::CalibrationRequest& m : dds.request_reader.take()) {
    const WireRequest w = request_from_message(m);
    if (w.sensor_id != settings.sensor_id) continue;  // another sensor's request
    if (w.cancel) {
      spdlog::info("calibration cancel of {} from '{}'", escape_for_log(w.spec.request_id),
                   escape_for_log(w.spec.requester));
    } else if (!w.spec.rollback_id.empty()) {
      spdlog::info(
          "calibration request {} from '{}': rollback to {}, validated on {} frames {} "
          "duration {} s{}",
          escape_for_log(w.spec.request_id), escape_for_log(w.spec.requester),
          escape_for_log(w.spec.rollback_id), calib::to_string(w.spec.mode), w.spec.frames,
          w.spec.duration_s, w.spec.dry_run ? " (dry run)" : "");
    } else {
      const std::string overrides = overrides_of(w.spec);
      spdlog::info("calibration request {} from '{}': {} {} frames {} duration {} s{}{}{}",
                   escape_for_log(w.spec.request_id), escape_for_log(w.spec.requester),
                   calib::to_string(w.spec.mode), escape_for_log(w.spec.model), w.spec.frames,
                   w.spec.duration_s, w.spec.dry_run ? " (dry run)" : "",
                   overrides.empty() ? "" : ", overrides ", overrides);
    }
    if (!w.wire_problem.empty()) {
      CalibrationStatusUpdate u;
      u.request_id = w.spec.request_id;
      u.state = CalibrationState::kRejected;
      u.model = w.spec.model;
      u.calibration_id_in_use = calibration.calibration_id_in_use();
      u.time = std::chrono::system_clock::now();
      u.reason = "malformed request: " + w.wire_problem;
      write_status(u);
      continue;
    }
    if (w.cancel) {
      if (const std::string problem = identity_problem(w.spec); !problem.empty()) {
        CalibrationStatusUpdate u;
        u.request_id = w.spec.request_id;
        u.state = CalibrationState::kRejected;
        u.calibration_id_in_use = calibration.calibration_id_in_use();
        u.time = std::chrono::system_clock::now();
        u.reason = "cancel refused: " + problem;
        write_status(u);
        continue;
      }
      calibration.cancel(w.spec.request_id, w.spec.requester);
      continue;
    }
    calibration.submit(w.spec);
  }
}

// Stage (the pipeline's sink: one call at a time, in sequence order): one processed frame
// to its consumers.
void publish_frame(const ProcessedFrame& frame, const Settings& settings, DdsEndpoints& dds,
                   HealthReport& health, CalibrationManager& calibration,
                   std::atomic<std::uint64_t>& attitude_write_errors) {
  const auto t_publish = std::chrono::steady_clock::now();
  try {
    dds.attitude_writer.write(attitude_message(frame, settings.sensor_id));
  } catch (const std::exception& e) {
    if (attitude_write_errors++ % 100 == 0) spdlog::error("Attitude not published: {}", e.what());
  }
  // The publish stage: the Attitude on the wire (after the latency stamp it carries).
  health.record(
      frame, std::chrono::duration<double>(std::chrono::steady_clock::now() - t_publish).count());
  if (dds.ros2) dds.ros2->publish_frame(frame);
  FrameInfo info;
  info.name = "frame " + std::to_string(frame.sequence);
  // The conditions the worker computed for the solver (nullopt: a frame time outside the
  // IERS table, not usable for calibration).
  if (frame.conditions) info.conditions = *frame.conditions;
  calibration.on_frame(frame.solution, info);
  spdlog::debug("frame {}: {} {} stars {}/{} rms {:.2f}\" latency {:.1f} ms", frame.sequence,
                solve::to_string(frame.solution.status), ident::to_string(frame.solution.mode),
                frame.solution.matched.size(), frame.solution.stars_extracted,
                frame.solution.residual_rms_arcsec, 1e3 * frame.latency_s);
}

// Stage: health reports, watchdog pings and signals until SIGTERM/SIGINT or the end of a
// finished source.
void supervise(const Settings& settings, systemd::SignalWaiter& signals,
               systemd::ServiceNotifier& notifier, plugins::FrameSource& source,
               const Pipeline& pipeline, const solve::SolveSession& session, HealthReport& health,
               DdsEndpoints& dds, const BaseAttitudeInUse& base,
               PixelCorrectionKeeper& pixel_correction) {
  const auto health_period = std::chrono::milliseconds(
      static_cast<std::int64_t>(std::llround(settings.health.period_s * 1000.0)));
  std::optional<std::chrono::microseconds> watchdog =
      settings.systemd.watchdog ? notifier.watchdog_ping_interval() : std::nullopt;
  auto next_health = std::chrono::steady_clock::now() + health_period;
  auto next_watchdog = std::chrono::steady_clock::now();
  std::optional<std::string> stall;  // a pipeline thread stuck: no watchdog ping
  while (true) {
    const auto now = std::chrono::steady_clock::now();
    // The watchdog vouches for progress, not for this loop: each next_frame() return (frame
    // or timeout, a lost camera included) and each frame through a worker and the publisher.
    const std::optional<std::string> stall_now =
        pipeline.stalled(settings.pipeline.stall_timeout_s);
    if (stall_now && !stall) {
      spdlog::error("pipeline stalled: {}; the watchdog is no longer pinged", *stall_now);
    } else if (!stall_now && stall) {
      spdlog::warn("pipeline moving again; watchdog pings resume");
    }
    stall = stall_now;
    if (watchdog && now >= next_watchdog) {
      if (!stall) notifier.watchdog();
      next_watchdog = now + *watchdog;
    }
    if (now >= next_health) {
      plugins::SourceHealth sh = source.health();
      if (stall) sh.detail = "STALLED: " + *stall;
      const PipelineCounters pc = pipeline.counters();
      dds::SensorHealth h = health.report(source.name(), sh, pc);
      set_base_attitude_counts(h, base.counters());
      h.fixed_pattern_pixels = static_cast<std::uint32_t>(session.fixed_pattern_flagged());
      pixel_correction.tick(now);
      try {
        dds.health_writer.write(h);
      } catch (const std::exception& e) {
        spdlog::error("SensorHealth not published: {}", e.what());
      }
      if (dds.ros2) dds.ros2->publish_health(h);
      // Unsecured: said in every STATUS= line too (`systemctl status`), not only at start.
      notifier.status((stall ? "STALLED: " + *stall + "; " : std::string()) +
                      status_line(pc, sh, session.model(), h.solve_rate_hz) +
                      (settings.dds.security ? "" : "; DDS UNSECURED"));
      next_health = now + health_period;
      if (sh.state == plugins::CameraState::kFinished &&
          pc.processed + pc.dropped_queue_full + pc.dropped_stale >= pc.received) {
        spdlog::info("frame source finished; stopping");
        return;
      }
    }
    auto wait = std::min<std::chrono::steady_clock::duration>(
        next_health - std::chrono::steady_clock::now(), 250ms);  // the stall check's period
    if (watchdog)
      wait = std::min<std::chrono::steady_clock::duration>(
          wait, next_watchdog - std::chrono::steady_clock::now());
    const auto wait_ms = std::max<std::int64_t>(
        1, std::chrono::duration_cast<std::chrono::milliseconds>(wait).count());
    if (const std::optional<int> signal =
            signals.wait_for_signal(std::chrono::milliseconds(wait_ms))) {
      if (*signal == SIGHUP) {
        spdlog::info("SIGHUP: configuration reload is not supported; restart the service");
        continue;
      }
      spdlog::info("{}: stopping", systemd::signal_name(*signal));
      return;
    }
  }
}

// Stage (start-up, before any of our writers wrote): another participant publishing this
// sensor id, seen by its SensorHealth (every health period) or Attitude (every frame) within
// `window`. A sentence naming what was seen, or nullopt.
std::optional<std::string> other_publisher_of(const Settings& settings, DdsEndpoints& dds,
                                              std::chrono::milliseconds window) {
  dds::Reader<dds::SensorHealth> health(dds.participant, dds.health_topic);
  dds::Reader<dds::Attitude> attitude(dds.participant, dds.attitude_topic);
  const auto end = std::chrono::steady_clock::now() + window;
  while (std::chrono::steady_clock::now() < end) {
    (void)health.wait(50ms);
    for (const dds::SensorHealth& h : health.take()) {
      if (dds::to_string(h.sensor_id) == settings.sensor_id)
        return "SensorHealth of sensor '" + settings.sensor_id + "' (source " +
               dds::to_string(h.source) + ", " + std::to_string(h.frames_received) +
               " frames received) from another participant on DDS domain " +
               std::to_string(settings.dds.domain_id);
    }
    for (const dds::Attitude& a : attitude.take()) {
      if (dds::to_string(a.sensor_id) == settings.sensor_id)
        return "Attitude of sensor '" + settings.sensor_id +
               "' from another participant on DDS domain " + std::to_string(settings.dds.domain_id);
    }
  }
  return std::nullopt;
}

// The idle CalibrationStatus at start-up says which calibration is in use when it is not
// current.json's, and why (CalibrationStatus.reason, 160 characters; the log has it whole).
CalibrationStatusUpdate with_start_up_reason(CalibrationStatusUpdate u, const std::string& fallback,
                                             const std::string& id_in_use) {
  if (u.state == CalibrationState::kIdle && u.request_id.empty() && !fallback.empty())
    u.reason = "start-up fallback to " + id_in_use + ": " + fallback;
  return u;
}

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

// Stage: the last SensorHealth and the run's summary (after every thread has stopped).
void report_stopped(const Pipeline& pipeline, plugins::FrameSource& source, HealthReport& health,
                    DdsEndpoints& dds, const BaseAttitudeInUse& base,
                    std::chrono::steady_clock::time_point t_stop) {
  const PipelineCounters pc = pipeline.counters();
  const plugins::SourceHealth sh = source.health();
  try {
    dds::SensorHealth h = health.report(source.name(), sh, pc);
    set_base_attitude_counts(h, base.counters());
    dds.health_writer.write(h);
  } catch (const std::exception& e) {
    spdlog::error("final SensorHealth not published: {}", e.what());
  }
  const LatencyPercentiles lat = health.run_latency();
  spdlog::info(
      "stopped in {:.0f} ms: {} frames received, {} published ({} valid, {} degraded), {} dropped "
      "(queue {}, stale {}); latency p50 {:.1f} ms p99 {:.1f} ms",
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_stop).count(),
      pc.received, pc.processed, pc.valid, pc.degraded, pc.dropped_queue_full + pc.dropped_stale,
      pc.dropped_queue_full, pc.dropped_stale, 1e3 * lat.p50_s, 1e3 * lat.p99_s);
}

}  // namespace

int run_service(const Settings& settings, systemd::SignalWaiter& signals) {
  systemd::ServiceNotifier notifier;
  notifier.status("starting");
  // One daemon per state directory, for the whole life of the process.
  std::string refusal;
  const std::optional<InstanceLock> lock = InstanceLock::acquire(settings.state_dir, refusal);
  if (!lock) {
    spdlog::error("{}: not starting", refusal);
    return kExitInUse;
  }
  for (const std::string& name : remove_stale_temporaries(settings.calibration.dir))
    spdlog::warn("removed {} in {}: the temporary file of an interrupted write", name,
                 settings.calibration.dir.string());
  ServiceInputs in(settings);
  DdsEndpoints dds(settings);
  // Two publishers of one sensor id interleave on every subscriber, which cannot tell the
  // two attitudes apart: refuse (docs/operations.md, "One instance").
  const auto window = std::chrono::milliseconds(
      std::clamp<std::int64_t>(std::llround(2000.0 * settings.health.period_s), 1500, 5000));
  if (const std::optional<std::string> other = other_publisher_of(settings, dds, window)) {
    spdlog::error("{}: sensor id '{}' is in use; not starting", *other, settings.sensor_id);
    return kExitInUse;
  }

  // The one model slot and tracking prior: the session. A refit swaps the model in it.
  solve::SolverOptions solver_options =
      solve::to_options(settings.solver, settings.pipeline.tracking);
  solver_options.base_from_head = settings.base_from_head;  // the configured mounting
  solve::SolveSession session(in.db, std::move(solver_options), in.initial);
  // Dark, flat and the learned fixed-pattern map (settings pixel_correction).
  PixelCorrectionKeeper pixel_correction(settings.pixel_correction, session);
  SiteInUse site(settings);
  BaseAttitudeInUse base(settings);
  const solve::TimeReference time_reference{in.iers ? &*in.iers : nullptr, settings.time.dut1_s,
                                            "time.dut1_s"};
  // Once per frame, on the worker; carried with the frame to the sink.
  const auto conditions = [&](std::int64_t utc_posix_ns) {
    // Yaw/pitch/roll against observed places (refraction from the weather).
    SiteChoice choice = site.current();
    solve::FrameConditions c =
        solve::frame_conditions(utc_posix_ns, time_reference, choice.site, settings.weather);
    c.site_missing_reason = std::move(choice.why_none);
    // The INS's attitude at mid-exposure, or why there is none (base_attitude.from_dds).
    BaseChoice base_choice = base.at(utc_posix_ns);
    c.base_reference = std::move(base_choice.reference);
    c.base_reference_missing_reason = std::move(base_choice.why_none);
    return c;
  };

  StatusPublisher write_status(dds.status_writer, settings.sensor_id);
  CalibrationConditions calibration_conditions;
  calibration_conditions.site_available = settings.site.has_value() || settings.position.from_dds;
  calibration_conditions.base_from_head = settings.base_from_head;
  if (base.enabled() && settings.base_attitude.calibration_half_window_s > 0.0) {
    calibration_conditions.smoothed_base_reference = [&base, &settings](std::int64_t utc_ns) {
      return base.smoothed(utc_ns, settings.base_attitude.calibration_half_window_s);
    };
    calibration_conditions.smoothing_half_window_s =
        settings.base_attitude.calibration_half_window_s;
  }
  CalibrationManager calibration(
      limits_of(settings), calibration_conditions, in.initial.model, in.initial.calibration_id,
      [&](const CalibrationStatusUpdate& u) {
        write_status(with_start_up_reason(u, in.calibration_fallback, in.initial.calibration_id));
      },
      [&session](std::shared_ptr<const calib::SensorModel> model, const std::string& id) {
        session.set_model({std::move(model), id});
        spdlog::info("sensor model swapped: now {}", id);
      });

  HealthReport health(settings.sensor_id);
  std::atomic<std::uint64_t> attitude_write_errors{0};
  PipelineOptions pipeline_options;
  pipeline_options.workers = settings.pipeline.worker_count();
  pipeline_options.queue_capacity = static_cast<std::size_t>(settings.pipeline.queue_capacity);
  pipeline_options.max_frame_age_s = settings.pipeline.max_frame_age_s;
  Pipeline pipeline(
      *in.source, session, pipeline_options, conditions,
      [&](const ProcessedFrame& frame) {
        publish_frame(frame, settings, dds, health, calibration, attitude_write_errors);
      },
      [](std::uint64_t sequence, const std::string& cause) {
        spdlog::debug("frame {} dropped: {}", sequence, cause);
      });

  // ShipPositions and calibration requests from the wire, on their own thread.
  std::atomic<bool> stopping{false};
  BoundedThread wire("wire", [&] {
    while (!stopping) {
      try {
        take_wire_messages(settings, dds, site, calibration, write_status);
      } catch (const std::exception& e) {
        spdlog::error("calibration requests: {}", escape_for_log(e.what(), 400));
        std::this_thread::sleep_for(200ms);
      }
    }
  });

  // BaseAttitude samples, on their own thread: a worker may wait for the one after its frame.
  std::optional<BoundedThread> base_wire;
  if (dds.base_reader) {
    base_wire.emplace("base attitude", [&] {
      while (!stopping) {
        try {
          if (!dds.base_reader->wait(50ms)) continue;
          for (const dds::BaseAttitude& m : dds.base_reader->take(1024)) base.offer(m);
        } catch (const std::exception& e) {
          spdlog::error("base attitude: {}", escape_for_log(e.what(), 400));
          std::this_thread::sleep_for(200ms);
        }
      }
    });
  }

  pipeline.start();
  notifier.ready("started: source " + in.source->name() + ", model " + in.initial.calibration_id);
  spdlog::info("startrackd ready: {} worker(s), queue {}, sensor model {} ({})",
               pipeline_options.workers, pipeline_options.queue_capacity, in.initial.model->name(),
               in.initial.calibration_id);

  supervise(settings, signals, notifier, *in.source, pipeline, session, health, dds, base,
            pixel_correction);

  notifier.stopping();
  const auto t_stop = std::chrono::steady_clock::now();
  // Every thread gets until the same deadline; one still running then is abandoned.
  const auto deadline = t_stop + std::chrono::microseconds(static_cast<std::int64_t>(
                                     std::llround(settings.pipeline.stop_timeout_s * 1e6)));
  stopping = true;
  {
    // The manager joins its own threads (a fit may be running), in parallel with the
    // pipeline's drain (on_frame() after its stop is a no-op), bounded the same way.
    BoundedThread calibration_stop("calibration manager", [&] { calibration.stop(); });
    // Drains the queue: every frame taken is published.
    std::vector<std::string> abandoned = pipeline.stop(deadline);
    // Both were told at t_stop; past the deadline they still get 0.2 s to be seen ended.
    const auto late = std::max(deadline, std::chrono::steady_clock::now() + 200ms);
    if (!calibration_stop.join_until(late)) abandoned.push_back(calibration_stop.name());
    if (!wire.join_until(late)) abandoned.push_back(wire.name());
    if (base_wire && !base_wire->join_until(late)) abandoned.push_back(base_wire->name());
    if (!abandoned.empty()) {
      // The abandoned threads still use the pipeline, the source and DDS: no destructor may
      // run. The log says which, then the process ends here.
      spdlog::error(
          "stop: {} did not end within pipeline.stop_timeout_s = {} s of the signal; abandoned, "
          "exiting with code {}",
          joined(abandoned), settings.pipeline.stop_timeout_s, kExitStopTimeout);
      spdlog::default_logger()->flush();
      std::fflush(stderr);
      std::_Exit(kExitStopTimeout);
    }
  }
  pixel_correction.save();
  report_stopped(pipeline, *in.source, health, dds, base, t_stop);
  return kExitOk;
}

}  // namespace startrack::daemon
