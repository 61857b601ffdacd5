// `startrack status`: one-shot, like `chronyc tracking`. Reads the latest
// startrack/SensorHealth and startrack/CalibrationStatus of every startrackd on DDS (both
// transient-local, keep last 1 per sensor: a new reader gets each sensor's current sample
// as soon as it matches the writer), prints one table row per sensor (or --json) and exits
// with a code by state.
//
// It waits until every matched SensorHealth writer has delivered its sample and every sensor
// seen has its CalibrationStatus (with --sensor-id: until that sensor has both), at most
// --wait seconds (discovery on the network, then the transient-local data).
//
// A sensor is degraded when its camera is not streaming (connecting, lost, reconnecting;
// a finished replay is not degraded), its pipeline reports STALLED, none of the frames it
// processed since start solved, or its health is older than --max-age.
//
// Exit codes: 0 every sensor seen is healthy, 1 at least one is degraded, 2 bad values
// (run_cli's code for InputError; CLI11's own for a command line it cannot parse), 3 internal
// error (run_cli's), 4 no sensor seen (or not the --sensor-id one) within --wait.
#include <chrono>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/enum_names.hpp"
#include "adapters/dds/json.hpp"
#include "adapters/dds/timestamp.hpp"
#include "adapters/dds/topic.hpp"
#include "core/astro/posix_time.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "tools/startrack/commands.hpp"
#include "tools/startrack/dds_security_options.hpp"

namespace startrack::cli {

namespace {

constexpr int kExitDegraded = 1;
constexpr int kExitNoSensor = 4;

struct StatusArgs {
  std::string sensor_id;
  std::optional<dds_domainid_t> domain;
  SecurityArgs security;
  bool json = false;
  double wait_s = 5.0;
  double max_age_s = 5.0;
};

struct SensorState {
  std::optional<dds::SensorHealth> health;
  std::optional<dds::CalibrationStatus> calibration;
  std::vector<std::string> problems;  // why degraded (empty: healthy)
  double health_age_s = 0.0;
};

// Why `s` is degraded (empty: healthy), with its health `age_s` old.
std::vector<std::string> problems_of(const SensorState& s, double age_s, double max_age_s) {
  std::vector<std::string> p;
  if (!s.health) {
    p.push_back("no SensorHealth (only its CalibrationStatus was seen)");
    return p;
  }
  const dds::SensorHealth& h = *s.health;
  if (h.camera_state != startrack_CAMERA_STREAMING && h.camera_state != startrack_CAMERA_FINISHED)
    p.push_back("camera " + dds::to_string(h.camera_state));
  const std::string detail = dds::to_string(h.camera_detail);
  if (detail.rfind("STALLED", 0) == 0) p.push_back(detail);
  if (h.frames_processed > 0 && h.frames_valid == 0)
    p.push_back("none of " + std::to_string(h.frames_processed) + " frames solved since start");
  if (age_s > max_age_s) {
    char text[96];
    std::snprintf(text, sizeof text, "health %.1f s old (--max-age %.1f s)", age_s, max_age_s);
    p.push_back(text);
  }
  return p;
}

std::string joined(const std::vector<std::string>& parts) {
  std::string out;
  for (const std::string& part : parts) out += (out.empty() ? "" : "; ") + part;
  return out;
}

void print_table(const std::map<std::string, SensorState>& sensors) {
  std::printf("%-20s %-9s %-8s %-10s %9s %7s %7s %9s  %-20s %-14s %s\n", "SENSOR", "STATE",
              "SOURCE", "CAMERA", "FRAMES", "RX Hz", "OK Hz", "P95 ms", "CALIBRATION",
              "LAST REQUEST", "VERSION / PROBLEMS");
  for (const auto& [id, s] : sensors) {
    const char* state = s.problems.empty() ? "healthy" : "degraded";
    std::string source = "-", camera = "-", frames = "-", version;
    double rx_hz = 0, ok_hz = 0, p95_ms = 0;
    if (s.health) {
      const dds::SensorHealth& h = *s.health;
      source = dds::to_string(h.source);
      camera = dds::to_string(h.camera_state);
      frames = std::to_string(h.frames_received);
      rx_hz = h.frame_rate_hz;
      ok_hz = h.solve_rate_hz;
      p95_ms = 1e3 * h.latency_p95_s;
      version = dds::to_string(h.software_version);
    }
    std::string in_use = "-", request = "-";
    if (s.calibration) {
      in_use = dds::to_string(s.calibration->calibration_id_in_use);
      request = dds::to_string(s.calibration->state);
    }
    const std::string last = s.problems.empty() ? version : joined(s.problems);
    std::printf("%-20s %-9s %-8s %-10s %9s %7.2f %7.2f %9.1f  %-20s %-14s %s\n", id.c_str(), state,
                source.c_str(), camera.c_str(), frames.c_str(), rx_hz, ok_hz, p95_ms,
                in_use.c_str(), request.c_str(), last.c_str());
  }
}

nlohmann::json to_json(const std::map<std::string, SensorState>& sensors, double elapsed_s) {
  nlohmann::json out{{"elapsed_s", elapsed_s}, {"sensors", nlohmann::json::array()}};
  for (const auto& [id, s] : sensors) {
    nlohmann::json j{{"sensor_id", id},
                     {"state", s.problems.empty() ? "healthy" : "degraded"},
                     {"problems", s.problems}};
    if (s.health) {
      j["health"] = dds::health_to_json(*s.health);
      j["health_age_s"] = s.health_age_s;
    }
    if (s.calibration) j["calibration"] = dds::status_to_json(*s.calibration);
    out["sensors"].push_back(std::move(j));
  }
  return out;
}

int run(const StatusArgs& args) {
  if (!(args.wait_s > 0)) throw_bad_value("wait", args.wait_s, "--wait", "is not > 0 s");
  if (!(args.max_age_s > 0))
    throw_bad_value("maximum age", args.max_age_s, "--max-age", "is not > 0 s");
  const auto start = std::chrono::steady_clock::now();
  dds::Participant participant(args.domain, security_from(args.security));
  dds::Topic<dds::SensorHealth> health_topic(participant);
  dds::Topic<dds::CalibrationStatus> status_topic(participant);
  dds::Reader<dds::SensorHealth> health(participant, health_topic);
  dds::Reader<dds::CalibrationStatus> status(participant, status_topic);

  const auto deadline = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                    std::chrono::duration<double>(args.wait_s));
  std::map<std::string, SensorState> sensors;
  std::map<dds_instance_handle_t, bool> health_writers;  // writers that delivered a sample
  const auto wanted = [&](const std::string& id) {
    return args.sensor_id.empty() || id == args.sensor_id;
  };
  const auto complete = [&] {
    if (!args.sensor_id.empty()) {
      const auto it = sensors.find(args.sensor_id);
      return it != sensors.end() && it->second.health && it->second.calibration;
    }
    if (sensors.empty() || health_writers.size() < health.matched_writers()) return false;
    for (const auto& [id, s] : sensors) {
      if (!s.health || !s.calibration) return false;
    }
    return true;
  };
  while (std::chrono::steady_clock::now() < deadline) {
    (void)health.wait(std::chrono::milliseconds(20));
    std::vector<dds_instance_handle_t> writers;
    const std::vector<dds::SensorHealth> hs = health.take(256, &writers);
    for (std::size_t k = 0; k < hs.size(); ++k) {
      health_writers[writers[k]] = true;
      const std::string id = dds::to_string(hs[k].sensor_id);
      if (wanted(id)) sensors[id].health = hs[k];
    }
    for (const dds::CalibrationStatus& s : status.take()) {
      const std::string id = dds::to_string(s.sensor_id);
      if (wanted(id)) sensors[id].calibration = s;
    }
    if (complete()) break;
  }
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (sensors.empty()) {
    const char* uri = std::getenv("CYCLONEDDS_URI");
    std::fprintf(stderr,
                 "startrack status: no %s%s%s seen in %.1f s (SensorHealth writers matched: %u). "
                 "Check that startrackd runs, the DDS domain (--domain), and CYCLONEDDS_URI "
                 "(now: %s); a slow network may need a longer --wait.\n",
                 args.sensor_id.empty() ? "sensor" : "sensor '", args.sensor_id.c_str(),
                 args.sensor_id.empty() ? "" : "'", elapsed_s, health.matched_writers(),
                 uri != nullptr ? uri : "unset, Cyclone's defaults");
    if (args.json) std::printf("%s\n", to_json(sensors, elapsed_s).dump().c_str());
    return kExitNoSensor;
  }
  const std::int64_t now_ns = dds::utc_posix_ns_now();
  bool degraded = false;
  for (auto& [id, s] : sensors) {
    if (s.health) s.health_age_s = 1e-9 * static_cast<double>(now_ns - s.health->time.utc_posix_ns);
    s.problems = problems_of(s, s.health_age_s, args.max_age_s);
    degraded = degraded || !s.problems.empty();
  }
  if (args.json) {
    std::printf("%s\n", to_json(sensors, elapsed_s).dump().c_str());
  } else {
    print_table(sensors);
  }
  std::fflush(stdout);
  return degraded ? kExitDegraded : 0;
}

}  // namespace

void add_status_command(CLI::App& app) {
  auto args = std::make_shared<StatusArgs>();
  CLI::App* c = app.add_subcommand(
      "status",
      "The latest health and calibration state of every startrackd on DDS, then exit (like\n"
      "`chronyc tracking`): one row per sensor from startrack/SensorHealth and\n"
      "startrack/CalibrationStatus (transient-local: each daemon's current sample arrives on\n"
      "discovery). Waits until every sensor seen has both, at most --wait seconds.\n"
      "A sensor is degraded when its camera is not streaming (a finished replay is fine), its\n"
      "pipeline is STALLED, none of its frames solved since start, or its health is older\n"
      "than --max-age.\n"
      "Exit code: 0 all healthy, 1 at least one degraded, 2 bad values, 3 internal error,\n"
      "4 no sensor seen within --wait. The network comes from CYCLONEDDS_URI.");
  c->add_option("--sensor-id", args->sensor_id, "only this sensor (default: every sensor)");
  c->add_option("--domain", args->domain, "DDS domain id (default: Cyclone's configured one, 0)");
  add_security_options(*c, args->security);
  c->add_flag("--json", args->json,
              "one JSON object: {elapsed_s, sensors: [{sensor_id, state, problems, health, "
              "health_age_s, calibration}]} (fields of `startrack monitor --json`)");
  c->add_option("--wait", args->wait_s,
                "wait at most S seconds for discovery and the samples (default 5)");
  c->add_option("--max-age", args->max_age_s,
                "health older than S seconds is degraded (default 5)");
  c->callback([args] {
    const int code = run(*args);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace startrack::cli
