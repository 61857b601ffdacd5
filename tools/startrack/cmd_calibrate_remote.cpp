// `startrack calibrate --remote`: asks a running startrackd to refit its sensor model
// (docs/interfaces.md). Publishes one startrack/CalibrationRequest with a fresh request id,
// follows startrack/CalibrationStatus for that id (a progress bar on stderr while
// collecting, then fitting / validating) and prints the final statistics on stdout.
//
// `--cancel ID` instead asks the daemon to cancel its running request ID.
//
// Exit codes: 0 applied (or dry run done; with --cancel: cancelled), 4 rejected (--cancel:
// ID was not running), 5 failed, 6 timeout (no daemon matched, or no final state in time),
// 7 daemon lost (its CalibrationStatus writer went away before a final state: the daemon
// stopped or died; seen within about 2 s, the writer's liveliness lease), 130 interrupted
// (the daemon goes on), 2 bad values (CLI11's own code, > 100, for a command line it cannot
// parse; also a DDS Security file that is missing or refused, or permissions that do not
// allow writing CalibrationRequest).
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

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
#include "tools/startrack/progress.hpp"
#include "tools/startrack/remote_request.hpp"

namespace startrack::cli {

namespace {

volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_interrupt(int) {
  g_interrupted = 1;
}

// SIGINT/SIGTERM set g_interrupted while it lives; the previous handlers come back after.
class InterruptScope {
 public:
  InterruptScope() {
    g_interrupted = 0;
    struct sigaction sa {};
    sa.sa_handler = on_interrupt;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~InterruptScope() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

struct RemoteArgs {
  bool remote = false;
  std::string sensor_id;
  unsigned frames = 0;
  double duration_s = 0.0;
  bool dry_run = false;
  bool installation_only = false;  // --installation-only (shared with the local fit)
  bool time_offset = false;        // --time-offset (likewise)
  std::optional<double> site_lon_deg, site_lat_deg, site_height_m;
  std::optional<double> pressure_hpa, temperature_c, humidity;
  std::optional<double> dut1_s;
  std::string requester;
  std::string head;       // --head: one head of several ("" = the sensor: its head, or the set)
  std::string cancel_id;  // --cancel: the request to cancel
  double timeout_s = 600.0;
  double match_timeout_s = 10.0;
  std::optional<dds_domainid_t> domain;
  bool json = false;
  SecurityArgs security;
};

}  // namespace

std::string default_requester() {
  const char* user = std::getenv("USER");
  char host[64] = {};
  gethostname(host, sizeof host - 1);
  return std::string(user != nullptr ? user : "unknown") + "@" + host;
}

// "req-YYYYMMDDThhmmssZ-<8 hex>": unique enough across requesters (random part), sortable.
std::string fresh_request_id() {
  std::string t = astro::format_utc_posix_ns(dds::utc_posix_ns_now(), 0);  // ...T..:..:..Z
  std::string compact;
  for (char ch : t) {
    if (ch != '-' && ch != ':') compact += ch;
  }
  std::random_device rd;
  char hex[16];
  std::snprintf(hex, sizeof hex, "%08x", static_cast<unsigned>(rd()));
  return "req-" + compact + "-" + hex;
}

namespace {

void check_range(const std::optional<double>& v, double lo, double hi, const char* what,
                 const char* option, const char* unit) {
  if (v && !(*v >= lo && *v <= hi)) {
    std::ostringstream range;
    range << "is outside [" << lo << ", " << hi << "] " << unit;
    throw_bad_value(what, *v, option, range.str());
  }
}

dds::CalibrationRequest build_cancel(const RemoteArgs& a) {
  if (a.sensor_id.empty()) throw InputError("calibrate --remote: --sensor-id is required");
  dds::CalibrationRequest r{};
  fill_bounded(r.sensor_id, a.sensor_id, "--sensor-id");
  fill_bounded(r.request_id, a.cancel_id, "--cancel");
  fill_bounded(r.requester, a.requester.empty() ? default_requester() : a.requester, "--requester");
  r.cancel = true;
  return r;
}

dds::CalibrationRequest build_request(const RemoteArgs& a, const std::string& mode,
                                      const std::string& model, const std::string& request_id) {
  if (a.sensor_id.empty()) throw InputError("calibrate --remote: --sensor-id is required");
  if ((a.frames > 0) == (a.duration_s > 0)) {
    throw InputError(
        "calibrate --remote: give exactly one of --frames N (> 0) or --duration S (> 0)");
  }
  if (!(a.duration_s >= 0 && std::isfinite(a.duration_s)))
    throw_bad_value("duration", a.duration_s, "--duration", "is not a positive number of seconds");
  check_range(a.site_lon_deg, -180, 360, "longitude", "--site-lon", "deg");
  check_range(a.site_lat_deg, -90, 90, "latitude", "--site-lat", "deg");
  check_range(a.site_height_m, -1000, 10000, "height", "--site-height", "m");
  check_range(a.pressure_hpa, 0, 1200, "pressure", "--pressure", "hPa");
  check_range(a.temperature_c, -90, 60, "temperature", "--temperature", "C");
  check_range(a.humidity, 0, 1, "relative humidity", "--humidity", "(a fraction)");
  check_range(a.dut1_s, -0.9, 0.9, "UT1 - UTC", "--dut1", "s");
  const bool site = a.site_lon_deg || a.site_lat_deg || a.site_height_m;
  if (site && !(a.site_lon_deg && a.site_lat_deg)) {
    throw InputError(
        "calibrate --remote: a site override needs --site-lon and --site-lat "
        "(--site-height defaults to 0 m)");
  }
  const bool weather = a.pressure_hpa || a.temperature_c || a.humidity;
  if (weather && !(a.pressure_hpa && a.temperature_c && a.humidity)) {
    throw InputError(
        "calibrate --remote: a weather override needs all of --pressure, "
        "--temperature and --humidity");
  }
  dds::CalibrationRequest r{};
  fill_bounded(r.sensor_id, a.sensor_id, "--sensor-id");
  fill_bounded(r.request_id, request_id, "the request id");
  fill_bounded(r.requester, a.requester.empty() ? default_requester() : a.requester, "--requester");
  r.mode = dds::calibration_mode_from_string(mode, "--mode");
  fill_bounded(r.model, model, "--model");
  r.frames = a.frames;
  r.duration_s = a.duration_s;
  r.site_override = site;
  r.site_lon_rad = deg_to_rad(a.site_lon_deg.value_or(0.0));
  r.site_lat_rad = deg_to_rad(a.site_lat_deg.value_or(0.0));
  r.site_height_m = a.site_height_m.value_or(0.0);
  r.weather_override = weather;
  r.pressure_hpa = a.pressure_hpa.value_or(0.0);
  r.temperature_c = a.temperature_c.value_or(0.0);
  r.relative_humidity = a.humidity.value_or(0.0);
  r.dut1_s = a.dut1_s.value_or(0.0);
  r.dry_run = a.dry_run;
  r.estimate_time_offset = a.time_offset;
  r.installation_only = a.installation_only;
  fill_bounded(r.head, a.head, "--head");
  return r;
}

void print_final(const dds::CalibrationStatus& s, bool json) {
  if (json) {
    std::printf("%s\n", dds::status_to_json(s).dump().c_str());
    return;
  }
  const std::string head = dds::to_string(s.head);
  std::printf("request %s%s: %s\n", dds::to_string(s.request_id).c_str(),
              head.empty() ? "" : (" (head " + head + ")").c_str(),
              dds::to_string(s.state).c_str());
  const std::string reason = dds::to_string(s.reason);
  if (!reason.empty()) std::printf("  reason: %s\n", reason.c_str());
  if (s.state == startrack_CALIBRATION_APPLIED || s.state == startrack_CALIBRATION_DRY_RUN_DONE) {
    std::printf("  model %s, %u frames collected, %u stars used, %u rejected as outliers\n",
                dds::to_string(s.model).c_str(), s.frames_collected, s.stars_used,
                s.stars_rejected);
    std::printf("  rms in-sample %.3f\"  out-of-sample %.3f\"  model before %.3f\"\n",
                rad_to_arcsec(s.rms_in_sample_rad), rad_to_arcsec(s.rms_out_of_sample_rad),
                rad_to_arcsec(s.rms_before_rad));
    std::printf("  new calibration %s; in use %s\n", dds::to_string(s.calibration_id_new).c_str(),
                dds::to_string(s.calibration_id_in_use).c_str());
  }
  std::fflush(stdout);
}

}  // namespace

int send_and_follow(const dds::CalibrationRequest& request, const FollowOptions& a) {
  if (!(a.timeout_s > 0)) throw_bad_value("timeout", a.timeout_s, "--timeout", "is not > 0 s");
  const bool cancel = request.cancel;
  const std::string request_id = dds::to_string(request.request_id);
  const std::string sensor_id = dds::to_string(request.sensor_id);

  dds::Participant participant(a.domain, a.security);
  dds::Topic<dds::CalibrationStatus> status_topic(participant);
  dds::Topic<dds::CalibrationRequest> request_topic(participant);
  // The writer first: its discovery goes out before the reader's (see below).
  dds::Writer<dds::CalibrationRequest> writer(participant, request_topic);
  dds::Reader<dds::CalibrationStatus> status(participant, status_topic, 64);  // every state change

  const InterruptScope interrupts;

  const auto start = std::chrono::steady_clock::now();
  const auto deadline = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                    std::chrono::duration<double>(a.timeout_s));
  const double match_s = std::min(a.match_timeout_s, a.timeout_s);
  std::fprintf(stderr, "waiting up to %.0f s for startrackd (%s) to subscribe to %s ...\n", match_s,
               sensor_id.c_str(), dds::Topic<dds::CalibrationRequest>::name());
  if (!writer.wait_for_readers(1, std::chrono::milliseconds(std::llround(match_s * 1e3)))) {
    std::fprintf(stderr,
                 "startrack calibrate: no startrackd subscribed to %s within %.0f s: check that "
                 "it runs, --domain and CYCLONEDDS_URI\n",
                 dds::Topic<dds::CalibrationRequest>::name(), match_s);
    return kExitTimeout;
  }
  // The status writer too, so the first state is not missed (it is transient-local anyway).
  status.wait_for_writers(1, std::chrono::milliseconds(std::llround(match_s * 1e3)));
  // Our writer matching the daemon's reader does not mean the daemon's reader has matched
  // our writer yet: a request sent in between is dropped by it (seen under load). The
  // daemon's current CalibrationStatus (transient-local) arrives once the daemon has
  // discovered our endpoints, so the request waits for it (within --match-timeout).
  std::optional<dds_instance_handle_t> daemon_writer;
  const auto match_deadline =
      start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                  std::chrono::duration<double>(match_s));
  while (!daemon_writer && std::chrono::steady_clock::now() < match_deadline) {
    if (!status.wait(std::chrono::milliseconds(50))) continue;
    std::vector<dds_instance_handle_t> writers;
    const std::vector<dds::CalibrationStatus> earlier = status.take(256, &writers);
    for (std::size_t k = 0; k < earlier.size(); ++k) {
      if (dds::to_string(earlier[k].sensor_id) == sensor_id) daemon_writer = writers[k];
    }
  }
  writer.write(request);
  if (cancel) {
    std::printf("cancel of request %s sent to %s\n", request_id.c_str(), sensor_id.c_str());
  } else {
    std::printf("request %s sent to %s %s\n", request_id.c_str(), sensor_id.c_str(),
                a.description.c_str());
  }
  std::fflush(stdout);

  std::optional<ProgressBar> bar;
  std::optional<startrack_CalibrationState> last_state;
  // The daemon's CalibrationStatus writer, known from its first sample for this sensor (the
  // transient-local current state arrives on matching); watched until the final state.
  while (g_interrupted == 0 && std::chrono::steady_clock::now() < deadline) {
    if (daemon_writer && !status.writer_alive(*daemon_writer)) {
      if (bar) bar->finish();
      std::fprintf(stderr,
                   "startrack calibrate: startrackd (%s) is gone: its CalibrationStatus writer "
                   "lost liveliness before request %s ended (last state: %s); the request did "
                   "not complete\n",
                   sensor_id.c_str(), request_id.c_str(),
                   last_state ? dds::to_string(*last_state).c_str() : "none received");
      return kExitDaemonLost;
    }
    if (!status.wait(std::chrono::milliseconds(100))) continue;
    std::vector<dds_instance_handle_t> writers;
    const std::vector<dds::CalibrationStatus> samples = status.take(256, &writers);
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const dds::CalibrationStatus& s = samples[k];
      if (dds::to_string(s.sensor_id) != sensor_id) continue;
      daemon_writer = writers[k];
      if (dds::to_string(s.request_id) != request_id) continue;
      if (s.state == startrack_CALIBRATION_COLLECTING) {
        const std::size_t total = s.frames_wanted > 0 ? s.frames_wanted : 100;
        if (!bar) bar.emplace("collecting", total);
        bar->update(s.frames_wanted > 0 ? s.frames_collected
                                        : static_cast<std::size_t>(std::lround(
                                              100.0 * static_cast<double>(s.progress))));
      } else if (!dds::is_final(s.state) && (!last_state || *last_state != s.state)) {
        if (bar) bar->finish();
        std::fprintf(stderr, "%s ...\n", dds::to_string(s.state).c_str());
      }
      last_state = s.state;
      if (!dds::is_final(s.state)) continue;
      if (bar) bar->finish();
      print_final(s, a.json);
      if (cancel) {
        const bool cancelled = s.state == startrack_CALIBRATION_FAILED &&
                               dds::to_string(s.reason).rfind("cancelled", 0) == 0;
        return cancelled ? 0 : kExitRejected;
      }
      switch (s.state) {
        case startrack_CALIBRATION_APPLIED:
        case startrack_CALIBRATION_DRY_RUN_DONE:
          return 0;
        case startrack_CALIBRATION_REJECTED:
          return kExitRejected;
        default:
          return kExitFailed;
      }
    }
  }
  if (bar) bar->finish();
  if (g_interrupted != 0) {
    std::fprintf(stderr,
                 "startrack calibrate: interrupted; startrackd goes on with request %s (follow "
                 "it with `startrack monitor --sensor-id %s`)\n",
                 request_id.c_str(), sensor_id.c_str());
    return kExitInterrupted;
  }
  std::fprintf(stderr,
               "startrack calibrate: no final state for request %s within %.0f s (last: %s)\n",
               request_id.c_str(), a.timeout_s,
               last_state ? dds::to_string(*last_state).c_str() : "none received");
  return kExitTimeout;
}

namespace {

int run_remote(const RemoteArgs& a, const std::string& mode, const std::string& model) {
  const bool cancel = !a.cancel_id.empty();
  const std::string request_id = cancel ? a.cancel_id : fresh_request_id();
  const dds::CalibrationRequest request =
      cancel ? build_cancel(a) : build_request(a, mode, model, request_id);
  FollowOptions follow;
  follow.timeout_s = a.timeout_s;
  follow.match_timeout_s = a.match_timeout_s;
  follow.domain = a.domain;
  follow.security = security_from(a.security);
  follow.json = a.json;
  follow.description =
      "(" + (a.head.empty() ? std::string() : "head " + a.head + ", ") + mode + ", " + model +
      ", " +
      (a.frames > 0 ? std::to_string(a.frames) + " frames" : std::to_string(a.duration_s) + " s") +
      (a.dry_run ? ", dry run" : "") + ")";
  return send_and_follow(request, follow);
}

}  // namespace

// Adds --remote and its options to the `calibrate` subcommand and sets its callback: with
// --remote it runs the remote request, else `offline` (the local fit). `mode` and `model`
// are the values of calibrate's own --mode and --model options.
void add_calibrate_remote_options(CLI::App& c, std::shared_ptr<const std::string> mode,
                                  std::shared_ptr<const std::string> model,
                                  std::function<void()> offline) {
  auto a = std::make_shared<RemoteArgs>();
  CLI::Option* remote = c.add_flag(
      "--remote", a->remote,
      "ask a running startrackd over DDS instead of fitting here: publish a CalibrationRequest, "
      "follow CalibrationStatus. Exit code 0 applied (or dry run done), 4 rejected, 5 failed, "
      "6 timeout, 7 daemon lost (startrackd stopped or died before the final state; seen within "
      "about 2 s), 130 interrupted");
  const auto remote_only = [&](CLI::Option* o) { o->needs(remote); };
  remote_only(c.add_option("--sensor-id", a->sensor_id, "the sensor to calibrate"));
  remote_only(c.add_option("--cancel", a->cancel_id,
                           "cancel the daemon's running request ID instead (exit 0 cancelled, 4 "
                           "not running)"));
  remote_only(c.add_option("--frames", a->frames, "frames to collect"));
  remote_only(c.add_option("--duration", a->duration_s, "or collect for S seconds"));
  remote_only(c.add_flag("--dry-run", a->dry_run, "fit and validate, do not apply the result"));
  // Shared with the local fit (cmd_calibrate.cpp describes them and drops the --remote need).
  remote_only(c.add_flag("--installation-only", a->installation_only,
                         "leading, physical model: fit the installation angles only"));
  remote_only(c.add_flag("--time-offset", a->time_offset,
                         "leading: also fit a constant time offset of the base attitudes"));
  remote_only(c.add_option("--site-lon", a->site_lon_deg, "site override: east longitude, deg"));
  remote_only(c.add_option("--site-lat", a->site_lat_deg, "geodetic latitude, deg"));
  remote_only(c.add_option("--site-height", a->site_height_m, "height above WGS84, m"));
  remote_only(c.add_option("--pressure", a->pressure_hpa, "weather override: hPa"));
  remote_only(c.add_option("--temperature", a->temperature_c, "deg C"));
  remote_only(c.add_option("--humidity", a->humidity, "relative humidity, 0..1"));
  remote_only(c.add_option("--dut1", a->dut1_s, "UT1 - UTC override, s"));
  remote_only(c.add_option("--head", a->head,
                           "calibrate this head alone (a configured head id); without it: the "
                           "sensor (its one head; with several heads the whole set)"));
  remote_only(c.add_option("--requester", a->requester,
                           "who asks, for the daemon's log (default: USER@host)"));
  remote_only(
      c.add_option("--timeout", a->timeout_s, "give up after S seconds in all (default 600)"));
  remote_only(c.add_option("--match-timeout", a->match_timeout_s,
                           "wait at most S seconds for the daemon to subscribe "
                           "(default 10)"));
  remote_only(c.add_option("--domain", a->domain, "DDS domain id"));
  for (CLI::Option* o : add_security_options(c, a->security)) remote_only(o);
  for (const char* name :
       {"FRAMES", "--holdout", "--out", "--report", "--fix", "--loss", "--validate"}) {
    if (CLI::Option* o = c.get_option_no_throw(name)) remote->excludes(o);
  }
  c.callback([a, mode, model, offline = std::move(offline), &c] {
    if (!a->remote) {
      offline();
      return;
    }
    a->json = c.get_option("--json")->count() > 0;
    const int code = run_remote(*a, *mode, *model);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace startrack::cli
