// Load benchmark of startrackd: the real daemon (sim source) driven at increasing frame
// rates and frame sizes, observed over loopback DDS. Prints, per run: frames per second
// processed, drops (queue full, stale), daemon CPU use, and latency percentiles (frame
// mid-exposure to publication, as the daemon stamps it, and to arrival at this subscriber;
// "beyond" = the latency minus half the exposure: the host's own share), then the per-stage
// table of the last SensorHealth (p50 and p99 of each stage over its last 10 s).
//
//   build/bench/daemon/bench_daemon_load [--source sim|replay] [--seconds 12]
//       [--sizes 1024,2048] [--rates 2,4,8,16] [--workers 0] [--tile-helpers 1]
//       [--frames-dir DIR] [--daemon-prefix '/usr/bin/chrt -f 20'] [--daemon PATH]
//       [--database build/state/wide-10deg.stpdb]
//
// --tile-helpers 0 turns off pipeline.tile_helpers (each frame's extraction on one worker):
// the same binary with and without the idle workers' help. --frames-dir keeps the replay's
// rendered frames in DIR/frames-<size> and reuses them when they are there (rendering 12
// frames of 4096^2 takes minutes). --daemon-prefix runs the daemon under a command (words
// split at spaces, the first a path), e.g. '/usr/bin/chrt -f 20' for the real-time FIFO policy a
// systemd unit's CPUSchedulingPolicy=fifo gives (docs/operations.md, "Latency"). --daemon
// runs another startrackd binary (default: this build's), e.g. a copy of the one before a
// change, so both are measured in the same minute on a machine whose load varies.
//
// Every run is a 10 deg field of view (so one pattern database serves every size; the pixel
// scale changes), a ship rolling at the seed's site, and the 10 deg sensor's true model.
// `sim` renders every frame live inside the daemon (rendering then costs more CPU than
// solving); `replay` serves 12 frames rendered beforehand (`startrack simulate`) in a loop,
// decoded once into memory before the first frame (preload: true), so the figures are the
// pipeline's own.
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/participant.hpp"
#include "adapters/dds/timestamp.hpp"
#include "adapters/dds/topic.hpp"
#include "tests/integration/support/child_process.hpp"

namespace {

using namespace std::chrono_literals;

std::vector<int> parse_list(const std::string& text) {
  std::vector<int> out;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) out.push_back(std::stoi(item));
  return out;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto rank =
      static_cast<std::size_t>(std::max(1.0, std::ceil(p * static_cast<double>(v.size()))));
  return v[std::min(v.size(), rank) - 1];
}

double process_cpu_s(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');
  if (close == std::string::npos) return 0.0;
  std::stringstream s(text.substr(close + 2));
  std::string field;
  std::vector<std::string> fields;
  while (s >> field) fields.push_back(field);
  // After the command: state is field 3; utime and stime are fields 14 and 15 (1-based).
  if (fields.size() < 13) return 0.0;
  const double ticks = static_cast<double>(sysconf(_SC_CLK_TCK));
  return (std::stod(fields[11]) + std::stod(fields[12])) / ticks;
}

std::string sensor_file(const std::string& dir, int size_px) {
  const std::string path = dir + "/sensor-" + std::to_string(size_px) + ".yaml";
  std::ofstream out(path);
  out << "name: bench-" << size_px << "\n"
      << "detector: {width_px: " << size_px << ", height_px: " << size_px
      << ", pixel_pitch_um: 5.5, bit_depth: 16, gain_e_per_adu: 0.5, read_noise_e: 5.0,"
      << " dark_current_e_per_s: 2.0, full_well_e: 30000, bias_adu: 200, psf_sigma_px: 1.0,"
      << " hot_pixel_fraction: 2.0e-5}\n"
      << "optics: {fov_deg: 10.0, zero_point_e_per_s: 2.0e6, magnitude_limit: 7.0}\n"
      << "sky: {mag_per_arcsec2: 20.5}\nexposure_s: 0.1\n"
      << "true_model: {type: physical, k1: -0.05, rx_arcsec: 60.0, ry_arcsec: 30.0,"
      << " rz_arcsec: -90.0}\n";
  return path;
}

// The per-stage table of one SensorHealth (its window: the last 10 s of frames).
void print_stages(const startrack::dds::SensorHealth& h) {
  struct Row {
    const char* name;
    double p50_s, p99_s;
  };
  const Row rows[] = {
      {"copy", h.stage_copy_p50_s, h.stage_copy_p99_s},
      {"receive", h.stage_receive_p50_s, h.stage_receive_p99_s},
      {"conditions", h.stage_conditions_p50_s, h.stage_conditions_p99_s},
      {"extraction", h.stage_extraction_p50_s, h.stage_extraction_p99_s},
      {"identification", h.stage_identification_p50_s, h.stage_identification_p99_s},
      {"solve", h.stage_solve_p50_s, h.stage_solve_p99_s},
      {"handoff", h.stage_handoff_p50_s, h.stage_handoff_p99_s},
      {"publish", h.stage_publish_p50_s, h.stage_publish_p99_s},
  };
  std::printf("    stages over the daemon's last %u frames:  %-15s %9s %9s\n",
              h.stage_window_frames, "stage", "p50", "p99");
  double sum50 = 0.0;
  for (const Row& r : rows) {
    std::printf("    %42s  %-15s %7.3fms %7.3fms\n", "", r.name, 1e3 * r.p50_s, 1e3 * r.p99_s);
    sum50 += r.p50_s;
  }
  std::printf("    %42s  %-15s %7.3fms\n", "", "sum of p50", 1e3 * sum50);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"startrackd load benchmark: frame rate x frame size through the real daemon"};
  double seconds = 12.0;
  std::string sizes_text = "1024,2048";
  std::string rates_text = "2,4,8,16";
  int workers = 0;
  int tile_helpers = 1;
  std::string frames_root;
  std::string daemon_prefix;
  std::string daemon_bin = STARTRACKD_BIN;
  std::string state = STARTRACK_STATE_DIR;
  std::string database = state + "/wide-10deg.stpdb";
  std::string source = "sim";
  app.add_option("--seconds", seconds, "run time per point")->capture_default_str();
  app.add_option("--sizes", sizes_text, "frame sizes, px (square)")->capture_default_str();
  app.add_option("--rates", rates_text, "frame rates, Hz")->capture_default_str();
  app.add_option("--workers", workers, "daemon workers (0 = cores)")->capture_default_str();
  app.add_option("--tile-helpers", tile_helpers, "pipeline.tile_helpers (1 = on, 0 = off)")
      ->check(CLI::Range(0, 1))
      ->capture_default_str();
  app.add_option("--daemon-prefix", daemon_prefix,
                 "command the daemon runs under, e.g. '/usr/bin/chrt -f 20' (words split at "
                 "spaces; the first a path)");
  app.add_option("--daemon", daemon_bin, "the startrackd binary to run")->capture_default_str();
  app.add_option("--frames-dir", frames_root,
                 "replay frames kept in DIR/frames-<size>, reused when present (default: a "
                 "new temporary folder)");
  app.add_option("--database", database, "10 deg pattern database")->capture_default_str();
  app.add_option("--source", source, "sim (live rendering) or replay (pre-rendered frames)")
      ->check(CLI::IsMember({"sim", "replay"}))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (getenv("CYCLONEDDS_URI") == nullptr) {
    setenv(
        "CYCLONEDDS_URI",
        (std::string("file://") + STARTRACK_SOURCE_DIR + "/config/cyclonedds-loopback.xml").c_str(),
        1);
  }
  char dir_template[] = "/tmp/startrack-bench-XXXXXX";
  const std::string dir = mkdtemp(dir_template);
  startrack::dds::Participant participant;
  startrack::dds::Topic<startrack::dds::Attitude> attitude_topic(participant);
  startrack::dds::Topic<startrack::dds::SensorHealth> health_topic(participant);
  startrack::dds::Reader<startrack::dds::Attitude> attitudes(participant, attitude_topic, 256);
  startrack::dds::Reader<startrack::dds::SensorHealth> health(participant, health_topic);

  std::printf(
      "startrackd load, %s source (%.0f s per point, workers %s, tile helpers %s, %u cores)\n",
      source.c_str(), seconds, workers == 0 ? "= cores" : std::to_string(workers).c_str(),
      tile_helpers != 0 ? "on" : "off", std::thread::hardware_concurrency());
  if (!daemon_prefix.empty()) std::printf("daemon run under: %s\n", daemon_prefix.c_str());
  if (daemon_bin != STARTRACKD_BIN) std::printf("daemon: %s\n", daemon_bin.c_str());
  const auto header = [] {
    std::printf("%6s %6s | %8s %8s %8s %6s %6s | %6s | %9s %9s %9s | %9s %9s | %9s %9s\n", "size",
                "rate", "recv/s", "publ/s", "valid/s", "dropQ", "dropS", "CPU%", "lat p50",
                "lat p95", "lat p99", "beyond50", "beyond99", "e2e p50", "e2e p99");
  };
  header();
  for (const int size : parse_list(sizes_text)) {
    const std::string sensor = sensor_file(dir, size);
    const std::string frames_dir =
        (frames_root.empty() ? dir : frames_root) + "/frames-" + std::to_string(size);
    std::error_code listed;
    const bool have_frames = !frames_root.empty() &&
                             std::filesystem::is_directory(frames_dir, listed) &&
                             !std::filesystem::is_empty(frames_dir, listed);
    if (source == "replay" && !have_frames) {
      startrack::testing::ChildProcess simulate(
          {STARTRACK_BIN, "simulate", "--sensor", sensor, "--out", frames_dir, "--count", "12",
           "--motion", "random", "--time", "2026-12-13T20:00:00Z", "--catalog",
           state + "/catalog.stcat", "--no-png"},
          {}, dir + "/simulate-" + std::to_string(size));
      if (simulate.wait(600s).value_or(-1) != 0) {
        std::printf("simulate failed: %s\n", simulate.stderr_text().c_str());
        return 1;
      }
    }
    for (const int rate : parse_list(rates_text)) {
      const std::string sensor_id = "bench-" + std::to_string(size) + "-" + std::to_string(rate);
      const std::string config = dir + "/" + sensor_id + ".yaml";
      {
        std::ofstream out(config);
        out << "sensor_id: " << sensor_id << "\nlog_level: warn\nstate_dir: " << dir
            << "\ncatalog: " << state << "/catalog.stcat\ndatabase: " << database
            << "\nsensor_model: {type: physical, width_px: " << size << ", height_px: " << size
            << ", fov_deg: 10.0, params: {k1: -0.05, rx_arcsec: 60.0, ry_arcsec: 30.0,"
            << " rz_arcsec: -90.0}}\n"
            << "site: {lon_deg: 121.394444, lat_deg: 38.522222, height_m: 50.0}\n"
            << "pipeline: {workers: " << workers
            << ", queue_capacity: 4, tile_helpers: " << (tile_helpers != 0 ? "true" : "false")
            << "}\n";
        if (source == "replay") {
          out << "source:\n  type: replay\n  replay:\n    folder: " << frames_dir
              << "\n    pattern: '*.fits'\n    loop: true\n    preload: true\n    frame_rate_hz: "
              << rate << "\n";
        } else {
          out << "source:\n  type: sim\n  sim:\n    sensor_file: " << sensor
              << "\n    catalog: " << state << "/catalog.stcat\n    frame_rate_hz: " << rate
              << "\n    site: {lon_deg: 121.394444, lat_deg: 38.522222, height_m: 50.0}\n"
              << "    motion: {profile: ship, heading_deg: 30.0, roll_amplitude_deg: 3.0,"
              << " roll_period_s: 12.0, pitch_amplitude_deg: 1.5, pitch_period_s: 9.0}\n";
        }
      }
      std::vector<std::string> command;
      {
        std::istringstream words(daemon_prefix);
        for (std::string word; words >> word;) command.push_back(word);
      }
      command.insert(command.end(), {daemon_bin, "--config", config});
      startrack::testing::ChildProcess daemon(command, {}, dir + "/" + sensor_id);
      // Wait for the first attitude, then measure a steady window.
      std::vector<double> latency_s, e2e_s;
      std::size_t valid = 0;
      const auto t_start = std::chrono::steady_clock::now();
      bool first = false;
      while (!first && std::chrono::steady_clock::now() - t_start < 60s && daemon.running()) {
        attitudes.wait(100ms);
        for (const auto& a : attitudes.take())
          first = first || startrack::dds::to_string(a.sensor_id) == sensor_id;
      }
      if (!first) {
        std::printf("%6d %6d | no attitude within 60 s: %s\n", size, rate,
                    daemon.stderr_text().c_str());
        continue;
      }
      const double cpu0 = process_cpu_s(daemon.pid());
      startrack::dds::SensorHealth h0{}, h1{};
      for (const auto& h : health.take()) h0 = h;
      const auto t0 = std::chrono::steady_clock::now();
      while (std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(seconds)) {
        attitudes.wait(100ms);
        const std::int64_t now_ns = startrack::dds::utc_posix_ns_now();
        for (const auto& a : attitudes.take()) {
          if (startrack::dds::to_string(a.sensor_id) != sensor_id) continue;
          latency_s.push_back(1e-9 * static_cast<double>(a.latency_ns));
          if (a.status == startrack_ATTITUDE_VALID) ++valid;
          // Arrival here minus frame time: only meaningful when the frame time is now (sim).
          if (source == "sim") {
            e2e_s.push_back(1e-9 * static_cast<double>(now_ns - a.frame_time.utc_posix_ns));
          }
        }
        for (const auto& h : health.take()) {
          if (startrack::dds::to_string(h.sensor_id) == sensor_id) h1 = h;
        }
      }
      const double elapsed_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double cpu1 = process_cpu_s(daemon.pid());
      daemon.signal(SIGTERM);
      daemon.wait(10s);
      if (startrack::dds::to_string(h0.sensor_id) != sensor_id) h0 = {};
      const double dt = elapsed_s;
      // The host's share: latency minus half the exposure the daemon reports (0.1 s here).
      const double half_exposure_s = 0.5 * (h1.exposure_s > 0.0 ? h1.exposure_s : 0.1);
      std::vector<double> beyond_s = latency_s;
      for (double& b : beyond_s) b -= half_exposure_s;
      // e2e: only the sim source stamps its frames with the present (replay keeps its files'
      // times): "-" where it does not apply rather than a zero that reads as a measurement.
      char e2e[64];
      if (e2e_s.empty()) {
        std::snprintf(e2e, sizeof e2e, "%9s %9s", "-", "-");
      } else {
        std::snprintf(e2e, sizeof e2e, "%7.1fms %7.1fms", 1e3 * percentile(e2e_s, 0.5),
                      1e3 * percentile(e2e_s, 0.99));
      }
      std::printf(
          "%6d %6d | %8.2f %8.2f %8.2f %6llu %6llu | %6.0f | %7.1fms %7.1fms %7.1fms | %7.2fms "
          "%7.2fms | %s\n",
          size, rate, static_cast<double>(h1.frames_received - h0.frames_received) / dt,
          static_cast<double>(latency_s.size()) / dt, static_cast<double>(valid) / dt,
          static_cast<unsigned long long>(h1.dropped_queue_full - h0.dropped_queue_full),
          static_cast<unsigned long long>(h1.dropped_other - h0.dropped_other),
          100.0 * (cpu1 - cpu0) / dt, 1e3 * percentile(latency_s, 0.5),
          1e3 * percentile(latency_s, 0.95), 1e3 * percentile(latency_s, 0.99),
          1e3 * percentile(beyond_s, 0.5), 1e3 * percentile(beyond_s, 0.99), e2e);
      print_stages(h1);
      header();
      std::fflush(stdout);
    }
  }
  return 0;
}
