#include "daemon/service/daemon_service.hpp"

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/participant.hpp"
#include "adapters/dds/topic.hpp"
#include "adapters/systemd/service_notifier.hpp"
#include "core/astro/earth_orientation.hpp"
#include "core/astro/time_scales.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/ident/pattern_database.hpp"
#include "daemon/calibration/calibration_manager.hpp"
#include "daemon/config/solver_options.hpp"
#include "daemon/pipeline/pipeline.hpp"
#include "daemon/service/health_report.hpp"
#include "daemon/service/messages.hpp"
#include "plugins/frame_source.hpp"

namespace startrack::daemon {

namespace {

using namespace std::chrono_literals;

CalibrationLimits limits_of(const CalibrationSettings& c) {
  CalibrationLimits l;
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

astro::TwoPartJd utc_of_posix_ns(std::int64_t utc_posix_ns) {
  // POSIX time counts UTC days of exactly 86400 s: JD = 2440587.5 + t / 86400.
  const std::int64_t ns_per_day = 86'400'000'000'000LL;
  const std::int64_t days = utc_posix_ns / ns_per_day;
  const std::int64_t rest = utc_posix_ns % ns_per_day;
  return {2440587.5 + static_cast<double>(days), static_cast<double>(rest) / 8.64e13};
}

plugins::SourceContext source_context_of(const Settings& s) {
  return {s.source.key_path, s.config_dir.string(), s.state_dir.string(), s.source_name};
}

// The model at start-up: the calibration folder's current one, else the configured one.
ActiveModel initial_model(const Settings& s) {
  if (!s.sensor_model.calibration_file) {
    if (auto current = CalibrationManager::load_current(s.calibration.dir)) {
      if (current->model->geometry().width_px == s.sensor_model.model.geometry().width_px &&
          current->model->geometry().height_px == s.sensor_model.model.geometry().height_px) {
        spdlog::info("sensor model: current calibration {} ({}) from {}", current->id,
                     current->model->name(), current->path.string());
        return {current->model, current->id};
      }
      spdlog::warn("calibration {} in {} is for another detector size; using the configured model",
                   current->id, s.calibration.dir.string());
    }
  }
  const std::string id = s.sensor_model.calibration_id.empty()
                             ? std::string("configured-") + s.sensor_model.model.name()
                             : s.sensor_model.calibration_id;
  return {std::make_shared<const calib::SensorModel>(s.sensor_model.model), id};
}

std::string status_line(const PipelineCounters& c, const plugins::SourceHealth& h,
                        const ActiveModel& model, double solve_rate_hz) {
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
  const ident::PatternDatabase db = ident::PatternDatabase::open(settings.database);
  const ActiveModel model = initial_model(settings);
  validate_limits(limits_of(settings.calibration));
  // The plugin validates its own section; a source is built and dropped again at once.
  {
    auto source = plugins::make_source(settings.source.type, settings.source.section,
                                       source_context_of(settings));
  }
  return "configuration " + settings.source_name + " is valid: sensor " + settings.sensor_id +
         ", source " + settings.source.type + ", model " + model.model->name() + " (" +
         model.calibration_id + "), database " + settings.database.string() + " (" +
         std::to_string(db.stars().size()) + " stars)";
}

int run_service(const Settings& settings, systemd::SignalWaiter& signals) {
  systemd::ServiceNotifier notifier;
  notifier.status("starting");

  // Everything that can be refused by the configuration, before any thread starts.
  const ident::PatternDatabase db = ident::PatternDatabase::open(settings.database);
  spdlog::info("pattern database {} ({} stars)", settings.database.string(), db.stars().size());
  const ActiveModel initial = initial_model(settings);
  std::optional<astro::IersTable> iers;
  if (settings.time.iers_file) iers = astro::IersTable::load_finals2000a(*settings.time.iers_file);
  std::unique_ptr<plugins::FrameSource> source = plugins::make_source(
      settings.source.type, settings.source.section, source_context_of(settings));
  spdlog::info("frame source {} ({})", source->name(), settings.source.key_path);

  // DDS.
  dds::Participant participant(static_cast<dds_domainid_t>(settings.dds.domain_id));
  dds::Topic<dds::Attitude> attitude_topic(participant);
  dds::Topic<dds::SensorHealth> health_topic(participant);
  dds::Topic<dds::CalibrationStatus> status_topic(participant);
  dds::Topic<dds::CalibrationRequest> request_topic(participant);
  dds::Writer<dds::Attitude> attitude_writer(participant, attitude_topic);
  dds::Writer<dds::SensorHealth> health_writer(participant, health_topic);
  // Every state of every request reaches a live subscriber (a burst of rejections must not
  // overwrite each other); requests are never lost in the reader's cache before they are
  // answered (a flood is rejected one by one).
  dds::Writer<dds::CalibrationStatus> status_writer(participant, status_topic, 64);
  dds::Reader<dds::CalibrationRequest> request_reader(participant, request_topic, 1024);
  dds::Topic<dds::ShipPosition> position_topic(participant);
  dds::Reader<dds::ShipPosition> position_reader(participant, position_topic);
  spdlog::info("DDS domain {} up; publishing as sensor '{}'", participant.domain_id(),
               settings.sensor_id);

  const solve::SolverOptions options_of_solver = solver_options(settings);
  PipelineOptions pipeline_options;
  pipeline_options.workers = settings.pipeline.worker_count();
  pipeline_options.queue_capacity = static_cast<std::size_t>(settings.pipeline.queue_capacity);
  pipeline_options.max_frame_age_s = settings.pipeline.max_frame_age_s;

  // The newest ShipPosition for this sensor (position.from_dds), and when it arrived.
  std::mutex position_mutex;
  std::optional<astro::Site> dds_site;
  std::chrono::steady_clock::time_point dds_site_received;
  const auto current_site = [&]() -> std::optional<astro::Site> {
    if (settings.position.from_dds) {
      std::lock_guard lock(position_mutex);
      if (dds_site &&
          std::chrono::duration<double>(std::chrono::steady_clock::now() - dds_site_received)
                  .count() <= settings.position.max_age_s) {
        return dds_site;
      }
    }
    return settings.site;
  };
  const auto conditions = [&settings, &iers, &current_site](std::int64_t utc_posix_ns) {
    solve::FrameConditions c;
    const astro::TwoPartJd utc = utc_of_posix_ns(utc_posix_ns);
    if (iers) {
      c.time = astro::time_scales_from_iers(utc, *iers);
      c.eop = iers->at(utc);
    } else {
      c.time = astro::time_scales_from_utc(utc, settings.time.dut1_s, "time.dut1_s");
    }
    c.site = current_site();
    c.weather = settings.weather;  // yaw/pitch/roll against observed places (refraction)
    return c;
  };

  std::mutex status_write_mutex;
  const auto write_status = [&](const CalibrationStatusUpdate& u) {
    const dds::CalibrationStatus m = status_message(u, settings.sensor_id);
    try {
      std::lock_guard lock(status_write_mutex);
      status_writer.write(m);
    } catch (const std::exception& e) {
      spdlog::error("CalibrationStatus not published: {}", e.what());
    }
    if (u.state == CalibrationState::kRejected || u.state == CalibrationState::kFailed) {
      spdlog::warn("calibration {}: {}: {}", u.request_id, to_string(u.state), u.reason);
    } else if (u.state != CalibrationState::kCollecting) {
      spdlog::info("calibration {}: {}{}{}", u.request_id, to_string(u.state),
                   u.reason.empty() ? "" : ": ", u.reason);
    }
  };

  Pipeline* pipeline_ptr = nullptr;
  CalibrationConditions calibration_conditions;
  calibration_conditions.site = settings.site;
  calibration_conditions.weather = settings.weather;
  calibration_conditions.dut1_s = settings.time.dut1_s;
  CalibrationManager calibration(
      limits_of(settings.calibration), calibration_conditions, initial.model,
      initial.calibration_id, write_status,
      [&pipeline_ptr](std::shared_ptr<const calib::SensorModel> model, const std::string& id) {
        if (pipeline_ptr != nullptr) pipeline_ptr->set_model({std::move(model), id});
        spdlog::info("sensor model swapped: now {}", id);
      });

  HealthReport health(settings.sensor_id);
  std::atomic<std::uint64_t> attitude_write_errors{0};
  Pipeline pipeline(
      *source, db, options_of_solver, pipeline_options, initial, conditions,
      [&](const ProcessedFrame& frame) {
        health.record(frame);
        try {
          attitude_writer.write(attitude_message(frame, settings.sensor_id));
        } catch (const std::exception& e) {
          if (attitude_write_errors++ % 100 == 0)
            spdlog::error("Attitude not published: {}", e.what());
        }
        FrameTimeInfo info;
        info.name = "frame " + std::to_string(frame.sequence);
        try {
          info.time = conditions(frame.utc_mid_exposure_ns).time;
        } catch (const std::exception&) {
          // A frame time outside the IERS table: not usable for calibration.
        }
        calibration.on_frame(frame.solution, info);
        spdlog::debug("frame {}: {} {} stars {}/{} rms {:.2f}\" latency {:.1f} ms", frame.sequence,
                      solve::to_string(frame.solution.status), frame.solution.mode,
                      frame.solution.matched.size(), frame.solution.stars_extracted,
                      frame.solution.residual_rms_arcsec, 1e3 * frame.latency_s);
      },
      [](std::uint64_t sequence, const std::string& cause) {
        spdlog::debug("frame {} dropped: {}", sequence, cause);
      });
  pipeline_ptr = &pipeline;

  // Calibration requests from the wire, on their own thread.
  std::atomic<bool> stopping{false};
  std::thread requests([&] {
    while (!stopping) {
      try {
        for (const dds::ShipPosition& p : position_reader.take()) {
          if (!settings.position.from_dds || dds::to_string(p.sensor_id) != settings.sensor_id) {
            continue;
          }
          try {
            astro::Site site{p.lon_rad, p.lat_rad, p.height_m};
            astro::validate_site(site, "ShipPosition");
            std::lock_guard lock(position_mutex);
            if (!dds_site)
              spdlog::info("ship position from DDS: {:.6f} {:.6f} deg, {:.1f} m",
                           rad_to_deg(p.lon_rad), rad_to_deg(p.lat_rad), p.height_m);
            dds_site = site;
            dds_site_received = std::chrono::steady_clock::now();
          } catch (const InputError& e) {
            spdlog::warn("ShipPosition refused: {}", e.what());
          }
        }
        if (!request_reader.wait(200ms)) continue;
        for (const dds::CalibrationRequest& m : request_reader.take()) {
          const WireRequest w = request_from_message(m);
          if (w.sensor_id != settings.sensor_id) continue;  // another sensor's request
          spdlog::info("calibration request {} from '{}': {} {} frames {} duration {} s{}",
                       w.spec.request_id, w.spec.requester, calib::to_string(w.spec.mode),
                       w.spec.model, w.spec.frames, w.spec.duration_s,
                       w.spec.dry_run ? " (dry run)" : "");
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
          calibration.submit(w.spec);
        }
      } catch (const std::exception& e) {
        spdlog::error("calibration requests: {}", e.what());
        std::this_thread::sleep_for(200ms);
      }
    }
  });

  pipeline.start();
  notifier.ready("started: source " + source->name() + ", model " + initial.calibration_id);
  spdlog::info("startrackd ready: {} worker(s), queue {}, sensor model {} ({})",
               pipeline_options.workers, pipeline_options.queue_capacity, initial.model->name(),
               initial.calibration_id);

  const auto health_period = std::chrono::milliseconds(
      static_cast<std::int64_t>(std::llround(settings.health.period_s * 1000.0)));
  std::optional<std::chrono::microseconds> watchdog =
      settings.systemd.watchdog ? notifier.watchdog_ping_interval() : std::nullopt;
  auto next_health = std::chrono::steady_clock::now() + health_period;
  auto next_watchdog = std::chrono::steady_clock::now();
  int exit_code = kExitOk;
  while (true) {
    const auto now = std::chrono::steady_clock::now();
    if (watchdog && now >= next_watchdog) {
      notifier.watchdog();
      next_watchdog = now + *watchdog;
    }
    if (now >= next_health) {
      const plugins::SourceHealth sh = source->health();
      const PipelineCounters pc = pipeline.counters();
      const dds::SensorHealth h = health.report(source->name(), sh, pc);
      try {
        health_writer.write(h);
      } catch (const std::exception& e) {
        spdlog::error("SensorHealth not published: {}", e.what());
      }
      notifier.status(status_line(pc, sh, pipeline.model(), h.solve_rate_hz));
      next_health = now + health_period;
      if (sh.state == plugins::CameraState::kFinished &&
          pc.processed + pc.dropped_queue_full + pc.dropped_stale >= pc.received) {
        spdlog::info("frame source finished; stopping");
        break;
      }
    }
    auto wait = next_health - std::chrono::steady_clock::now();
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
      break;
    }
  }

  notifier.stopping();
  const auto t_stop = std::chrono::steady_clock::now();
  stopping = true;
  pipeline.stop();  // drains the queue: every frame taken is published
  calibration.stop();
  if (requests.joinable()) requests.join();
  const PipelineCounters pc = pipeline.counters();
  const plugins::SourceHealth sh = source->health();
  try {
    health_writer.write(health.report(source->name(), sh, pc));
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
  pipeline_ptr = nullptr;
  return exit_code;
}

}  // namespace startrack::daemon
