// `startrack monitor`: subscribes to startrack/Attitude, startrack/SensorHealth and
// startrack/CalibrationStatus and prints one line per sample (docs/interfaces.md).
//
// Human lines by default, or --json: one JSON object per line with a "topic" field
// ("attitude", "health", "calibration_status") and the fields of adapters/dds/json.hpp.
// Ends after --count attitude samples, after --timeout seconds, or on SIGINT/SIGTERM; the exit
// code is 0 when at least one attitude sample arrived, else 1 (with a hint on stderr).
#include <csignal>
#include <cstdio>
#include <optional>
#include <string>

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

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_stop_signal(int) {
  g_stop = 1;
}

// Installs SIGINT/SIGTERM handlers that set g_stop; restores the previous ones on exit.
class StopSignals {
 public:
  StopSignals() {
    g_stop = 0;
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~StopSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

struct MonitorArgs {
  std::string sensor_id;
  std::string head;  // "": every sample; "fused": the sensor's own (head ""); else a head's id
  std::optional<dds_domainid_t> domain;
  bool json = false;
  long long count = 0;
  double timeout_s = 0.0;
  SecurityArgs security;
};

void print_json(const char* topic, nlohmann::json j) {
  j["topic"] = topic;
  std::printf("%s\n", j.dump().c_str());
  std::fflush(stdout);
}

// " [head port]" for a head's own sample, " [fused zenith,port of 2]" for the fused one of a
// sensor of several heads, "" for a single head's.
std::string head_label(const dds::Attitude& a) {
  const std::string head = dds::to_string(a.head);
  if (!head.empty()) return " [head " + head + "]";
  if (a.heads_configured <= 1) return "";
  return " [fused " + dds::to_string(a.heads_used) + " of " + std::to_string(a.heads_configured) +
         "]";
}

void print_attitude(const dds::Attitude& a) {
  std::printf("attitude %s%s #%llu %s %s %s", dds::to_string(a.sensor_id).c_str(),
              head_label(a).c_str(), static_cast<unsigned long long>(a.sequence),
              astro::format_utc_posix_ns(a.frame_time.utc_posix_ns, 3).c_str(),
              dds::to_string(a.status).c_str(), dds::to_string(a.mode).c_str());
  if (a.status == startrack_ATTITUDE_VALID || a.status == startrack_ATTITUDE_DEGRADED) {
    std::printf("  RA %.6f Dec %+.6f roll %.5f deg  sigma %.2f\" cross, %.2f\" roll",
                rad_to_deg(a.boresight_ra_rad), rad_to_deg(a.boresight_dec_rad),
                rad_to_deg(a.boresight_roll_rad), rad_to_arcsec(a.sigma_cross_boresight_rad),
                rad_to_arcsec(a.sigma_roll_rad));
    if (a.local_level_valid) {
      std::printf("  yaw %.4f pitch %+.4f roll %+.4f deg", rad_to_deg(a.yaw_rad),
                  rad_to_deg(a.pitch_rad), rad_to_deg(a.roll_rad));
    }
    std::printf("  rms %.2f\"", rad_to_arcsec(a.residual_rms_rad));
  }
  std::printf("  stars %u/%u  latency %.1f ms  cal %s", a.stars_matched, a.stars_extracted,
              static_cast<double>(a.latency_ns) * 1e-6, dds::to_string(a.calibration_id).c_str());
  const std::string reason = dds::to_string(a.reason);
  if (!reason.empty()) std::printf("  (%s)", reason.c_str());
  // Star minus INS, or why the INS reference is missing.
  if (a.star_minus_base_valid) {
    std::printf("  star-INS yaw %+.4f pitch %+.4f roll %+.4f deg (sigma %.0f/%.0f/%.0f\")",
                rad_to_deg(a.star_minus_base_rad[0]), rad_to_deg(a.star_minus_base_rad[1]),
                rad_to_deg(a.star_minus_base_rad[2]), rad_to_arcsec(a.star_minus_base_sigma_rad[0]),
                rad_to_arcsec(a.star_minus_base_sigma_rad[1]),
                rad_to_arcsec(a.star_minus_base_sigma_rad[2]));
  }
  const std::string base_reason = dds::to_string(a.base_reference_reason);
  if (!a.base_reference_valid && !base_reason.empty())
    std::printf("  (no INS reference: %s)", base_reason.c_str());
  std::printf("\n");
  std::fflush(stdout);
}

void print_health(const dds::SensorHealth& h) {
  std::printf(
      "health   %s%s %s camera %s  received %llu processed %llu valid %llu  dropped "
      "queue/incomplete/timeout/other %llu/%llu/%llu/%llu  %.2f Hz, solved %.2f Hz  latency "
      "p50/p95/p99 %.1f/%.1f/%.1f ms  queue %u/%u",
      dds::to_string(h.sensor_id).c_str(),
      h.head[0] == '\0' ? "" : (" [head " + dds::to_string(h.head) + "]").c_str(),
      dds::to_string(h.source).c_str(), dds::to_string(h.camera_state).c_str(),
      static_cast<unsigned long long>(h.frames_received),
      static_cast<unsigned long long>(h.frames_processed),
      static_cast<unsigned long long>(h.frames_valid),
      static_cast<unsigned long long>(h.dropped_queue_full),
      static_cast<unsigned long long>(h.dropped_incomplete),
      static_cast<unsigned long long>(h.dropped_timeout),
      static_cast<unsigned long long>(h.dropped_other), h.frame_rate_hz, h.solve_rate_hz,
      h.latency_p50_s * 1e3, h.latency_p95_s * 1e3, h.latency_p99_s * 1e3, h.queue_depth,
      h.queue_capacity);
  const std::string detail = dds::to_string(h.camera_detail);
  if (!detail.empty()) std::printf("  (%s)", detail.c_str());
  if (h.star_minus_base_count > 0) {
    std::printf(
        "  star-INS over %u: mean yaw/pitch/roll %+.4f/%+.4f/%+.4f deg spread %.4f/%.4f/%.4f",
        h.star_minus_base_count, rad_to_deg(h.star_minus_base_mean_rad[0]),
        rad_to_deg(h.star_minus_base_mean_rad[1]), rad_to_deg(h.star_minus_base_mean_rad[2]),
        rad_to_deg(h.star_minus_base_spread_rad[0]), rad_to_deg(h.star_minus_base_spread_rad[1]),
        rad_to_deg(h.star_minus_base_spread_rad[2]));
  }
  const unsigned long long refused = h.base_refused_non_finite + h.base_refused_not_rotation +
                                     h.base_refused_bad_sigma + h.base_refused_out_of_order +
                                     h.base_refused_future;
  if (h.base_samples_accepted > 0 || refused > 0) {
    std::printf(
        "  INS samples %llu refused %llu (nan/rot/sigma/order/future %llu/%llu/%llu/%llu/%llu)",
        static_cast<unsigned long long>(h.base_samples_accepted), refused,
        static_cast<unsigned long long>(h.base_refused_non_finite),
        static_cast<unsigned long long>(h.base_refused_not_rotation),
        static_cast<unsigned long long>(h.base_refused_bad_sigma),
        static_cast<unsigned long long>(h.base_refused_out_of_order),
        static_cast<unsigned long long>(h.base_refused_future));
  }
  const std::string heads = dds::to_string(h.heads_status);
  if (!heads.empty()) std::printf("  heads: %s", heads.c_str());
  std::printf("\n");
  std::fflush(stdout);
}

void print_status(const dds::CalibrationStatus& s) {
  std::printf("calib    %s request %s %s", dds::to_string(s.sensor_id).c_str(),
              dds::to_string(s.request_id).c_str(), dds::to_string(s.state).c_str());
  if (s.state == startrack_CALIBRATION_COLLECTING) {
    std::printf(" %.0f%% (%u/%u frames)", 100.0 * static_cast<double>(s.progress),
                s.frames_collected, s.frames_wanted);
  }
  std::printf("  in use %s", dds::to_string(s.calibration_id_in_use).c_str());
  const std::string reason = dds::to_string(s.reason);
  if (!reason.empty()) std::printf("  (%s)", reason.c_str());
  std::printf("\n");
  std::fflush(stdout);
}

void run(const MonitorArgs& args) {
  if (args.count < 0) throw_bad_value("count", args.count, "--count", "is negative");
  if (args.timeout_s < 0) throw_bad_value("timeout", args.timeout_s, "--timeout", "is negative");
  dds::Participant participant(args.domain, security_from(args.security));
  dds::Topic<dds::Attitude> attitude_topic(participant);
  dds::Topic<dds::SensorHealth> health_topic(participant);
  dds::Topic<dds::CalibrationStatus> status_topic(participant);
  dds::Reader<dds::Attitude> attitude(participant, attitude_topic);
  dds::Reader<dds::SensorHealth> health(participant, health_topic);
  dds::Reader<dds::CalibrationStatus> status(participant, status_topic, 64);  // every state change
  const StopSignals signals;

  const auto start = std::chrono::steady_clock::now();
  const auto deadline = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                    std::chrono::duration<double>(args.timeout_s));
  const auto wanted = [&](const char(&id)[33]) {
    return args.sensor_id.empty() || dds::to_string(id) == args.sensor_id;
  };
  // --head: "fused" = the sensor's own samples (head ""), an id = that head's.
  const auto wanted_head = [&](const char(&head)[17]) {
    if (args.head.empty()) return true;
    return dds::to_string(head) == (args.head == "fused" ? std::string() : args.head);
  };
  long long attitudes = 0;
  while (g_stop == 0) {
    const auto now = std::chrono::steady_clock::now();
    if (args.timeout_s > 0 && now >= deadline) break;
    auto slice = std::chrono::steady_clock::duration(std::chrono::milliseconds(100));
    if (args.timeout_s > 0 && deadline - now < slice) slice = deadline - now;
    attitude.wait(slice);
    for (const auto& s : status.take()) {
      if (!wanted(s.sensor_id)) continue;
      if (args.json)
        print_json("calibration_status", dds::status_to_json(s));
      else
        print_status(s);
    }
    for (const auto& h : health.take()) {
      if (!wanted(h.sensor_id) || !wanted_head(h.head)) continue;
      if (args.json)
        print_json("health", dds::health_to_json(h));
      else
        print_health(h);
    }
    for (const auto& a : attitude.take()) {
      if (!wanted(a.sensor_id) || !wanted_head(a.head)) continue;
      if (args.json)
        print_json("attitude", dds::attitude_to_json(a));
      else
        print_attitude(a);
      if (++attitudes == args.count) break;
    }
    if (args.count > 0 && attitudes >= args.count) break;
  }
  if (attitudes > 0) return;
  const double waited_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const char* uri = std::getenv("CYCLONEDDS_URI");
  std::fprintf(stderr,
               "startrack monitor: no attitude arrived in %.1f s%s%s (attitude writers matched: "
               "%u, refused for incompatible QoS: %u; health writers matched: %u).\n"
               "Check that startrackd runs, the DDS domain (--domain), and CYCLONEDDS_URI "
               "(now: %s).\n",
               waited_s, args.sensor_id.empty() ? "" : " for sensor ", args.sensor_id.c_str(),
               attitude.matched_writers(), attitude.incompatible_qos_count(),
               health.matched_writers(), uri != nullptr ? uri : "unset, Cyclone's defaults");
  throw CLI::RuntimeError(1);
}

}  // namespace

void add_monitor_command(CLI::App& app) {
  auto args = std::make_shared<MonitorArgs>();
  CLI::App* c = app.add_subcommand(
      "monitor",
      "Print startrackd's DDS output live: attitude (startrack/Attitude), health\n"
      "(startrack/SensorHealth) and calibration state (startrack/CalibrationStatus), one line\n"
      "per sample. The current health and calibration state of each sensor arrive at once\n"
      "(transient-local topics); attitude from the next frame on.\n"
      "Ends after --count attitude samples, after --timeout seconds, or on Ctrl-C/SIGTERM.\n"
      "Exit code: 0 if at least one attitude sample arrived, 1 if none did (with a hint),\n"
      "2 on bad values (also a DDS Security file that is missing or refused). The network\n"
      "comes from CYCLONEDDS_URI (docs/interfaces.md); the identity on a secured domain from\n"
      "--security (docs/operations.md, DDS Security).");
  c->add_option("--sensor-id", args->sensor_id, "show only this sensor (default: every sensor)");
  c->add_option("--head", args->head,
                "with several heads: 'fused' = only the sensor's fused samples, or a head's id "
                "= only that head's own (default: every sample)");
  c->add_option("--domain", args->domain, "DDS domain id (default: Cyclone's configured one, 0)");
  c->add_flag("--json", args->json,
              "one JSON object per line, with a \"topic\" field: attitude, health, "
              "calibration_status (angles in deg/arcsec, names carry units)");
  c->add_option("--count", args->count, "stop after N attitude samples (0: no limit)");
  c->add_option("--timeout", args->timeout_s, "stop after S seconds (0: no limit)");
  add_security_options(*c, args->security);
  c->callback([args] { run(*args); });
}

}  // namespace startrack::cli
