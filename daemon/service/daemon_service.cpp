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
#include "core/calib/head_set_fit.hpp"
#include "core/catalog/star_catalog.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/solve/frame_conditions.hpp"
#include "core/solve/solve_session.hpp"
#include "core/solve/solver_settings.hpp"
#include "daemon/calibration/calibration_manager.hpp"
#include "daemon/calibration/calibration_router.hpp"
#include "daemon/calibration/calibration_store.hpp"
#include "daemon/pipeline/bounded_thread.hpp"
#include "daemon/pipeline/pipeline.hpp"
#include "daemon/service/base_attitude_in_use.hpp"
#include "daemon/service/head_fusion.hpp"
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

// A head's calibration directory: calibration.dir with one head (the layout of a single
// head, unchanged), <calibration.dir>/<head id>/ each with several (docs/operations.md,
// "Several heads").
std::filesystem::path calibration_dir_of(const Settings& s, const HeadSettings& h) {
  return s.heads.size() > 1 ? s.calibration.dir / h.id : s.calibration.dir;
}

// The set calibration's directory with several heads (docs/operations.md, "Several heads"):
// <calibration.dir>/set.d (a name no head id can take: ids have no '.').
std::filesystem::path set_dir_of(const Settings& s) {
  return s.calibration.dir / "set.d";
}

// Several heads: a head starts with the set record current in set_dir_of when that was made
// current after the head's own calibration (made_current_ns; a head configured with a
// calibration_file keeps it). Returns the set's id when any head took it ("" otherwise).
std::string take_current_set(const Settings& s, std::vector<solve::ModelInUse*> models) {
  if (s.heads.size() < 2) return "";
  const std::filesystem::path dir = set_dir_of(s);
  std::optional<calib::HeadSetRecord> set;
  try {
    set = load_current_head_set(dir);
  } catch (const InputError& e) {
    spdlog::error("set calibration in {}: {}; the heads start with their own", dir.string(),
                  e.what());
    return "";
  }
  if (!set) return "";
  const std::optional<std::int64_t> set_time = made_current_ns(dir);
  bool taken = false;
  for (std::size_t i = 0; i < s.heads.size(); ++i) {
    const HeadSettings& h = s.heads[i];
    const auto it = std::find_if(set->heads.begin(), set->heads.end(),
                                 [&](const calib::HeadSetRecordHead& r) { return r.id == h.id; });
    const std::optional<std::int64_t> own = made_current_ns(calibration_dir_of(s, h));
    if (it == set->heads.end() || h.sensor_model.calibration_file ||
        (own && set_time && *own > *set_time))
      continue;
    const calib::NominalGeometry& g = h.sensor_model.model.geometry();
    if (it->model.geometry().width_px != g.width_px ||
        it->model.geometry().height_px != g.height_px) {
      spdlog::error("set calibration {} in {}: head {} is for another detector size; not used",
                    set->id, dir.string(), h.id);
      continue;
    }
    *models[i] = {std::make_shared<const calib::SensorModel>(
                      calib::model_with_mounting(it->model, h.base_from_head, it->base_from_head)),
                  set->id};
    spdlog::info("head {}: sensor model of the set calibration {} from {}", h.id, set->id,
                 dir.string());
    taken = true;
  }
  return taken ? set->id : "";
}

// The id of a head's configured sensor model (its commissioned installation).
std::string configured_model_id(const HeadSettings& h) {
  return h.sensor_model.calibration_id.empty()
             ? std::string("configured-") + h.sensor_model.model.name()
             : h.sensor_model.calibration_id;
}

// The calibration limits of a head; the commissioned installation is its configured sensor
// model's, its directory calibration_dir_of.
CalibrationLimits limits_of(const Settings& s, const HeadSettings& h) {
  const CalibrationSettings& c = s.calibration;
  CalibrationLimits l;
  l.commissioned = std::make_shared<const calib::SensorModel>(h.sensor_model.model);
  l.commissioned_id = configured_model_id(h);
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
  l.calibration_dir = calibration_dir_of(s, h);
  return l;
}

plugins::SourceContext source_context_of(const Settings& s, const SourceSettings& source) {
  return {source.key_path, s.config_dir.string(), s.state_dir.string(), s.source_name,
          [](plugins::LogLevel level, const std::string& line) {
            spdlog::log(
                level == plugins::LogLevel::kWarn ? spdlog::level::warn : spdlog::level::info, "{}",
                line);
          }};
}

// A head's frame source (its own section; "heads[1].source.aravis" in messages).
std::unique_ptr<plugins::FrameSource> make_head_source(const Settings& s, const HeadSettings& h) {
  SourceSettings source = h.source;
  if (!h.key_path.empty()) source.key_path = h.key_path + "." + source.key_path;
  return plugins::make_source(source.type, source.section, source_context_of(s, source));
}

// A head's model at start-up: its calibration folder's current one (calibration_dir_of),
// else (current.json or its target corrupt, or for another detector) the last good one, else
// the configured one. `fallback` (when given) gets why current.json was not used ("" when it
// was, or is absent).
solve::ModelInUse initial_model(const Settings& s, const HeadSettings& h,
                                std::string* fallback = nullptr) {
  const std::filesystem::path dir = calibration_dir_of(s, h);
  if (!h.sensor_model.calibration_file) {
    const calib::NominalGeometry& configured = h.sensor_model.model.geometry();
    const StartupCalibration start =
        load_startup_calibration(dir, [&](const calib::SensorModel& m) {
          if (m.geometry().width_px == configured.width_px &&
              m.geometry().height_px == configured.height_px)
            return std::string();
          return "is for a " + std::to_string(m.geometry().width_px) + " x " +
                 std::to_string(m.geometry().height_px) + " px detector, the configured one is " +
                 std::to_string(configured.width_px) + " x " +
                 std::to_string(configured.height_px) + " px";
        });
    if (!start.fallback_reason.empty()) {
      spdlog::error("calibration in {}: {}", dir.string(), start.fallback_reason);
      if (fallback) *fallback = start.fallback_reason;
    }
    if (start.calibration) {
      spdlog::info("sensor model: calibration {} ({}) from {}", start.calibration->id,
                   start.calibration->model->name(), start.calibration->path.string());
      return {start.calibration->model, start.calibration->id};
    }
  }
  return {std::make_shared<const calib::SensorModel>(h.sensor_model.model), configured_model_id(h)};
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
  const solve::ModelInUse model = initial_model(settings, settings.heads.front());
  for (const HeadSettings& head : settings.heads) {
    if (&head != &settings.heads.front()) (void)initial_model(settings, head);
    validate_limits(limits_of(settings, head));
  }
  // The plugin validates its own section; a source is built and dropped again at once.
  for (const HeadSettings& head : settings.heads) {
    auto source = make_head_source(settings, head);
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
        initial(initial_model(settings, settings.heads.front(), &calibration_fallback)) {
    spdlog::info("pattern database {} ({} stars)", settings.database.string(), db.stars().size());
    if (settings.time.iers_file)
      iers = astro::IersTable::load_finals2000a(*settings.time.iers_file);
    for (std::size_t i = 0; i < settings.heads.size(); ++i) {
      const HeadSettings& head = settings.heads[i];
      sources.push_back(make_head_source(settings, head));
      if (i > 0) {
        calibration_fallbacks.emplace_back();
        models.push_back(initial_model(settings, head, &calibration_fallbacks.back()));
      }
      spdlog::info("frame source {} ({}{})", sources.back()->name(),
                   head.id.empty() ? "" : "head " + head.id + ", ", head.source.key_path);
    }
    source = sources.front().get();
    std::vector<solve::ModelInUse*> all{&initial};
    for (solve::ModelInUse& m : models) all.push_back(&m);
    set_id = take_current_set(settings, all);
  }
  std::string calibration_fallback;  // why current.json was not used ("" when it was)
  ident::PatternDatabase db;
  solve::ModelInUse initial;
  std::optional<astro::IersTable> iers;
  // One per head, in settings.heads order; `source` is the first head's.
  std::vector<std::unique_ptr<plugins::FrameSource>> sources;
  plugins::FrameSource* source = nullptr;
  std::vector<solve::ModelInUse> models;           // of heads[1..] (heads[0]'s is `initial`)
  std::vector<std::string> calibration_fallbacks;  // of heads[1..], as calibration_fallback
  std::string set_id;  // several heads: the set record some head started with ("" none)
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
                        CalibrationRouter& calibration, StatusPublisher& write_status) {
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
      u.head = w.spec.head;
      u.calibration_id_in_use = calibration.calibration_id_in_use(w.spec.head);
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
        u.calibration_id_in_use = calibration.calibration_id_in_use(w.spec.head);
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
                   HealthReport& health, CalibrationRouter& calibration,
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
  calibration.on_frame(0, frame.solution, info);
  spdlog::debug("frame {}: {} {} stars {}/{} rms {:.2f}\" latency {:.1f} ms", frame.sequence,
                solve::to_string(frame.solution.status), ident::to_string(frame.solution.mode),
                frame.solution.matched.size(), frame.solution.stars_extracted,
                frame.solution.residual_rms_arcsec, 1e3 * frame.latency_s);
}

// One head at run time: its source, its session (model in use, tracking prior, its mounting
// in the solver options, its pixel correction), its health counters and its pipeline. A
// single-head sensor has one, with id "".
struct HeadRun {
  HeadRun(const HeadSettings& h, plugins::FrameSource& src, const ident::PatternDatabase& db,
          solve::SolverOptions options, solve::ModelInUse model, const std::string& sensor_id)
      : head(h),
        source(src),
        session(db, with_mounting(std::move(options), h), std::move(model)),
        pixel_correction(h.pixel_correction, session),
        health(sensor_id) {}
  const HeadSettings& head;
  plugins::FrameSource& source;
  solve::SolveSession session;
  // Dark, flat and the learned fixed-pattern map of this head's camera (its own file).
  PixelCorrectionKeeper pixel_correction;
  HealthReport health;
  std::unique_ptr<Pipeline> pipeline;

 private:
  // The head's mounting: the solver turns its head directions into the base frame by it.
  static solve::SolverOptions with_mounting(solve::SolverOptions o, const HeadSettings& h) {
    o.base_from_head = h.base_from_head;
    return o;
  }
};

// Stage (a head's publisher thread, in its sequence order) with two heads or more: the
// head's own attitude of the base (keyed by its id), then the fusion of every head's newest
// frame (head ""), the sensor's main output, also on ROS 2 (the fused frame; one head's
// thread at a time: `ros2_mutex`).
void publish_head_frame(std::size_t index, const ProcessedFrame& frame, const Settings& settings,
                        DdsEndpoints& dds, HeadRun& run, HeadFusion& fusion,
                        CalibrationRouter& calibration,
                        std::atomic<std::uint64_t>& attitude_write_errors, std::mutex& ros2_mutex) {
  const auto t_publish = std::chrono::steady_clock::now();
  // The fused samples this frame completes (none while the interpolation waits for a head's
  // frame after the fusion time; one with the INS's rate).
  const std::vector<HeadFusion::Result> fused = fusion.on_frame(index, frame);
  try {
    dds::Attitude own = attitude_message(frame, settings.sensor_id);
    dds::copy_bounded(own.head, run.head.id);
    own.heads_configured = static_cast<std::uint32_t>(settings.heads.size());
    dds.attitude_writer.write(own);
    for (const HeadFusion::Result& r : fused)
      dds.attitude_writer.write(
          fused_attitude_message(r, frame, settings.sensor_id, settings.heads.size()));
  } catch (const std::exception& e) {
    if (attitude_write_errors++ % 100 == 0) spdlog::error("Attitude not published: {}", e.what());
  }
  if (dds.ros2) {
    std::lock_guard lock(ros2_mutex);
    for (const HeadFusion::Result& r : fused) dds.ros2->publish_frame(r.frame);
  }
  // The publish stage: the fusion and both Attitudes on the wire.
  run.health.record(
      frame, std::chrono::duration<double>(std::chrono::steady_clock::now() - t_publish).count());
  {
    // Each head's calibration manager gets that head's frames (its own pipeline's matched
    // stars, solved with its own model and mounting).
    FrameInfo info;
    info.name = "head " + run.head.id + " frame " + std::to_string(frame.sequence);
    if (frame.conditions) info.conditions = *frame.conditions;
    calibration.on_frame(index, frame.solution, info);
  }
  spdlog::debug("head {} frame {}: {} stars {}/{}; {} fused, last {}: {} heads ({}), {} stars",
                run.head.id, frame.sequence, solve::to_string(frame.solution.status),
                frame.solution.matched.size(), frame.solution.stars_extracted, fused.size(),
                fused.empty() ? 0 : fused.back().sequence,
                fused.empty() ? 0 : fused.back().fused.heads_used, fusion.heads_status(),
                fused.empty() ? 0 : fused.back().fused.stars);
}

// The sensor's SensorHealth (head "") with several heads: the heads' counters summed, the
// worst head's camera state, each head's fusion outcome, the fused solutions' rate, each
// stage's time the slowest head's.
dds::SensorHealth sensor_health_of(const std::vector<dds::SensorHealth>& heads,
                                   const HeadFusion& fusion, std::uint64_t& last_fused_valid,
                                   std::chrono::steady_clock::time_point& last_report) {
  dds::SensorHealth h = heads.front();
  dds::copy_bounded(h.head, "");
  dds::copy_bounded(h.source, "heads");
  std::string detail;
  for (std::size_t i = 1; i < heads.size(); ++i) {
    const dds::SensorHealth& o = heads[i];
    h.frames_received += o.frames_received;
    h.frames_processed += o.frames_processed;
    h.frames_valid += o.frames_valid;
    h.dropped_queue_full += o.dropped_queue_full;
    h.dropped_incomplete += o.dropped_incomplete;
    h.dropped_timeout += o.dropped_timeout;
    h.dropped_other += o.dropped_other;
    h.camera_losses += o.camera_losses;
    h.reconnections += o.reconnections;
    h.frame_rate_hz += o.frame_rate_hz;
    h.latency_p50_s = std::max(h.latency_p50_s, o.latency_p50_s);
    h.latency_p95_s = std::max(h.latency_p95_s, o.latency_p95_s);
    h.latency_p99_s = std::max(h.latency_p99_s, o.latency_p99_s);
    h.latency_max_s = std::max(h.latency_max_s, o.latency_max_s);
    h.workers += o.workers;
    h.queue_depth += o.queue_depth;
    h.queue_capacity += o.queue_capacity;
    h.fixed_pattern_pixels += o.fixed_pattern_pixels;
    h.stage_window_frames += o.stage_window_frames;
    for (auto [mine, theirs] : {std::pair{&h.stage_copy_p50_s, o.stage_copy_p50_s},
                                {&h.stage_copy_p99_s, o.stage_copy_p99_s},
                                {&h.stage_receive_p50_s, o.stage_receive_p50_s},
                                {&h.stage_receive_p99_s, o.stage_receive_p99_s},
                                {&h.stage_conditions_p50_s, o.stage_conditions_p50_s},
                                {&h.stage_conditions_p99_s, o.stage_conditions_p99_s},
                                {&h.stage_extraction_p50_s, o.stage_extraction_p50_s},
                                {&h.stage_extraction_p99_s, o.stage_extraction_p99_s},
                                {&h.stage_identification_p50_s, o.stage_identification_p50_s},
                                {&h.stage_identification_p99_s, o.stage_identification_p99_s},
                                {&h.stage_solve_p50_s, o.stage_solve_p50_s},
                                {&h.stage_solve_p99_s, o.stage_solve_p99_s},
                                {&h.stage_handoff_p50_s, o.stage_handoff_p50_s},
                                {&h.stage_handoff_p99_s, o.stage_handoff_p99_s},
                                {&h.stage_publish_p50_s, o.stage_publish_p50_s},
                                {&h.stage_publish_p99_s, o.stage_publish_p99_s}}) {
      *mine = std::max(*mine, theirs);
    }
    // CameraState: STREAMING (1) is the good one; any other state of a head is the sensor's.
    if (o.camera_state != startrack_CAMERA_STREAMING) h.camera_state = o.camera_state;
  }
  for (const dds::SensorHealth& o : heads) {
    if (o.camera_state != startrack_CAMERA_STREAMING)
      detail += (detail.empty() ? "" : "; ") + dds::to_string(o.head) + ": " +
                dds::to_string(o.camera_detail);
  }
  dds::copy_bounded(h.camera_detail, detail);
  dds::copy_bounded(h.heads_status, fusion.heads_status());
  const auto now = std::chrono::steady_clock::now();
  const double interval_s =
      std::max(1e-6, std::chrono::duration<double>(now - last_report).count());
  const std::uint64_t valid = fusion.fused_valid();
  h.solve_rate_hz = static_cast<double>(valid - last_fused_valid) / interval_s;
  last_fused_valid = valid;
  last_report = now;
  return h;
}

// Stage: health reports, watchdog pings and signals until SIGTERM/SIGINT or the end of a
// finished source.
void supervise(const Settings& settings, systemd::SignalWaiter& signals,
               systemd::ServiceNotifier& notifier, std::vector<std::unique_ptr<HeadRun>>& runs,
               const HeadFusion* fusion, DdsEndpoints& dds, const BaseAttitudeInUse& base) {
  std::uint64_t last_fused_valid = 0;
  auto last_sensor_report = std::chrono::steady_clock::now();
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
    std::optional<std::string> stall_now;
    for (const auto& run : runs) {
      if (stall_now) break;
      stall_now = run->pipeline->stalled(settings.pipeline.stall_timeout_s);
      if (stall_now && !run->head.id.empty())
        stall_now = "head " + run->head.id + ": " + *stall_now;
    }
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
      std::vector<dds::SensorHealth> reports;
      std::string status;
      bool finished = true;
      for (const auto& run : runs) {
        plugins::SourceHealth sh = run->source.health();
        if (stall) sh.detail = "STALLED: " + *stall;
        const PipelineCounters pc = run->pipeline->counters();
        dds::SensorHealth h = run->health.report(run->source.name(), sh, pc);
        dds::copy_bounded(h.head, run->head.id);
        // One INS per ship: its counts are the sensor's, the same in every head's sample.
        set_base_attitude_counts(h, base.counters());
        h.fixed_pattern_pixels = static_cast<std::uint32_t>(run->session.fixed_pattern_flagged());
        run->pixel_correction.tick(now);
        reports.push_back(h);
        status += (status.empty() ? "" : " | ") +
                  (run->head.id.empty() ? std::string() : "head " + run->head.id + ": ") +
                  status_line(pc, sh, run->session.model(), h.solve_rate_hz);
        finished = finished && sh.state == plugins::CameraState::kFinished &&
                   pc.processed + pc.dropped_queue_full + pc.dropped_stale >= pc.received;
      }
      // One head: its report is the sensor's (head ""); several: each head's, then the sensor's.
      if (fusion) {
        reports.push_back(sensor_health_of(reports, *fusion, last_fused_valid, last_sensor_report));
      }
      for (const dds::SensorHealth& h : reports) {
        try {
          dds.health_writer.write(h);
        } catch (const std::exception& e) {
          spdlog::error("SensorHealth not published: {}", e.what());
        }
      }
      if (dds.ros2) dds.ros2->publish_health(reports.back());
      // Unsecured: said in every STATUS= line too (`systemctl status`), not only at start.
      notifier.status((stall ? "STALLED: " + *stall + "; " : std::string()) + status +
                      (settings.dds.security ? "" : "; DDS UNSECURED"));
      next_health = now + health_period;
      if (finished) {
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
void report_stopped(std::vector<std::unique_ptr<HeadRun>>& runs, DdsEndpoints& dds,
                    const BaseAttitudeInUse& base, std::chrono::steady_clock::time_point t_stop) {
  for (const auto& run : runs) {
    const PipelineCounters pc = run->pipeline->counters();
    const plugins::SourceHealth sh = run->source.health();
    try {
      dds::SensorHealth h = run->health.report(run->source.name(), sh, pc);
      dds::copy_bounded(h.head, run->head.id);
      set_base_attitude_counts(h, base.counters());
      dds.health_writer.write(h);
    } catch (const std::exception& e) {
      spdlog::error("final SensorHealth not published: {}", e.what());
    }
    const LatencyPercentiles lat = run->health.run_latency();
    spdlog::info(
        "{}stopped in {:.0f} ms: {} frames received, {} published ({} valid, {} degraded), {} "
        "dropped (queue {}, stale {}); latency p50 {:.1f} ms p99 {:.1f} ms",
        run->head.id.empty() ? std::string() : "head " + run->head.id + ": ",
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_stop)
            .count(),
        pc.received, pc.processed, pc.valid, pc.degraded, pc.dropped_queue_full + pc.dropped_stale,
        pc.dropped_queue_full, pc.dropped_stale, 1e3 * lat.p50_s, 1e3 * lat.p99_s);
  }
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
  for (const HeadSettings& head : settings.heads) {
    const std::filesystem::path dir = calibration_dir_of(settings, head);
    for (const std::string& name : remove_stale_temporaries(dir))
      spdlog::warn("removed {} in {}: the temporary file of an interrupted write", name,
                   dir.string());
  }
  if (settings.heads.size() > 1) {
    for (const std::string& name : remove_stale_temporaries(set_dir_of(settings)))
      spdlog::warn("removed {} in {}: the temporary file of an interrupted write", name,
                   set_dir_of(settings).string());
  }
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

  // The one model slot and tracking prior of each head: its session, with the head's
  // mounting and pixel correction. A refit of a head swaps the model in that head's.
  std::vector<std::unique_ptr<HeadRun>> runs;
  for (std::size_t i = 0; i < settings.heads.size(); ++i) {
    runs.push_back(
        std::make_unique<HeadRun>(settings.heads[i], *in.sources[i], in.db,
                                  solve::to_options(settings.solver, settings.pipeline.tracking),
                                  i == 0 ? in.initial : in.models[i - 1], settings.sensor_id));
  }
  // Two heads or more: the fusion stage (one head's attitude is the sensor's as it is).
  std::unique_ptr<HeadFusion> fusion;
  if (settings.heads.size() > 1) fusion = std::make_unique<HeadFusion>(settings);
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
  // One calibration manager per head: its own conditions (mounting), limits (commissioned
  // model, directory), model in use and apply callback (its own session's model slot).
  std::vector<CalibrationRouter::Head> calibration_heads;
  for (std::size_t i = 0; i < settings.heads.size(); ++i) {
    const HeadSettings& head = settings.heads[i];
    CalibrationRouter::Head h;
    h.id = head.id;
    h.limits = limits_of(settings, head);
    h.conditions.site_available = settings.site.has_value() || settings.position.from_dds;
    h.conditions.base_from_head = head.base_from_head;
    if (base.enabled() && settings.base_attitude.calibration_half_window_s > 0.0) {
      h.conditions.smoothed_base_reference = [&base, &settings](std::int64_t utc_ns) {
        return base.smoothed(utc_ns, settings.base_attitude.calibration_half_window_s);
      };
      h.conditions.smoothing_half_window_s = settings.base_attitude.calibration_half_window_s;
    }
    const solve::ModelInUse& start = i == 0 ? in.initial : in.models[i - 1];
    h.model_in_use = start.model;
    h.calibration_id_in_use = start.calibration_id;
    h.on_apply = [&session = runs[i]->session, id = head.id](
                     std::shared_ptr<const calib::SensorModel> model,
                     const std::string& calibration_id) {
      session.set_model({std::move(model), calibration_id});
      spdlog::info("sensor model{} swapped: now {}", id.empty() ? "" : " of head " + id,
                   calibration_id);
    };
    calibration_heads.push_back(std::move(h));
  }
  // Several heads: the set calibration, every head's model swapped in one call under one
  // lock (a frame solved meanwhile took its head's model before or after: never a half set).
  CalibrationRouter::Set calibration_set;
  std::mutex set_apply_mutex;
  if (settings.heads.size() > 1) {
    calibration_set.dir = set_dir_of(settings);
    calibration_set.id_in_use = in.set_id;
    calibration_set.on_apply = [&runs, &set_apply_mutex](
                                   const std::vector<std::shared_ptr<const calib::SensorModel>>& m,
                                   const std::string& set_id) {
      std::lock_guard swap(set_apply_mutex);
      for (std::size_t i = 0; i < runs.size() && i < m.size(); ++i)
        runs[i]->session.set_model({m[i], set_id});
      spdlog::info("sensor models of all {} heads swapped: now set {}", runs.size(), set_id);
    };
  }
  CalibrationRouter calibration(
      std::move(calibration_heads),
      [&](const CalibrationStatusUpdate& u) {
        // The idle state at start-up of a head that could not use its current.json says so.
        for (std::size_t i = 0; i < settings.heads.size(); ++i) {
          if (settings.heads[i].id != u.head) continue;
          const solve::ModelInUse& start = i == 0 ? in.initial : in.models[i - 1];
          write_status(with_start_up_reason(
              u, i == 0 ? in.calibration_fallback : in.calibration_fallbacks[i - 1],
              start.calibration_id));
          return;
        }
        write_status(u);
      },
      std::move(calibration_set));

  std::atomic<std::uint64_t> attitude_write_errors{0};
  std::mutex ros2_mutex;  // several heads: the fused frames to ROS 2 one at a time
  PipelineOptions pipeline_options;
  pipeline_options.workers = settings.pipeline.worker_count();
  pipeline_options.queue_capacity = static_cast<std::size_t>(settings.pipeline.queue_capacity);
  pipeline_options.max_frame_age_s = settings.pipeline.max_frame_age_s;
  pipeline_options.tile_helpers = settings.pipeline.tile_helpers;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    HeadRun& run = *runs[i];
    FrameSink sink = [&, i](const ProcessedFrame& frame) {
      if (fusion) {
        publish_head_frame(i, frame, settings, dds, *runs[i], *fusion, calibration,
                           attitude_write_errors, ros2_mutex);
      } else {
        publish_frame(frame, settings, dds, runs[i]->health, calibration, attitude_write_errors);
      }
    };
    run.pipeline = std::make_unique<Pipeline>(
        run.source, run.session, pipeline_options, conditions, std::move(sink),
        [id = run.head.id](std::uint64_t sequence, const std::string& cause) {
          spdlog::debug("{}frame {} dropped: {}", id.empty() ? "" : "head " + id + ": ", sequence,
                        cause);
        });
  }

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

  for (const auto& run : runs) run->pipeline->start();
  notifier.ready("started: source " + in.source->name() + ", model " + in.initial.calibration_id +
                 (runs.size() > 1 ? ", " + std::to_string(runs.size()) + " heads" : ""));
  spdlog::info("startrackd ready: {} worker(s), queue {}, sensor model {} ({}){}",
               pipeline_options.workers, pipeline_options.queue_capacity, in.initial.model->name(),
               in.initial.calibration_id,
               runs.size() > 1 ? ", " + std::to_string(runs.size()) + " heads fused" : "");

  supervise(settings, signals, notifier, runs, fusion.get(), dds, base);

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
    // Drains the queues: every frame taken is published.
    std::vector<std::string> abandoned;
    for (const auto& run : runs) {
      for (const std::string& name : run->pipeline->stop(deadline))
        abandoned.push_back(run->head.id.empty() ? name : "head " + run->head.id + " " + name);
    }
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
  for (const auto& run : runs) run->pixel_correction.save();
  report_stopped(runs, dds, base, t_stop);
  return kExitOk;
}

}  // namespace startrack::daemon
