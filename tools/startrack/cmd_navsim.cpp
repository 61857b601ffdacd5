// `startrack navsim`: a ship's navigation system simulated, publishing its INS stream as
// startrack/BaseAttitude over DDS (idl/startrack.idl) for a startrackd on its sim source: the
// same motion (the daemon configuration's source.sim section: profile, turns, site), the same
// epoch (its start_time, else now), with the INS's rate, noise, bias and latency
// (core/sim/ins_stream.hpp, the stream `startrack simulate` writes to an INS file). Samples
// are published in real time on a clock running from the epoch as the daemon's sim source
// does (stamp = now + (epoch - the wall clock at start)), --lead-s ahead of it, so a daemon
// started a little later finds the samples about each frame. Stops on SIGINT/SIGTERM or after
// --duration-s; prints "navsim: publishing ..." once its writer is up. With --ins-file the
// samples also go to an INS file (adapters/ins_file: JSON lines with the truth), written at the
// end; --no-publish writes the file of --duration-s at once, without DDS or waiting.
//
// A helper executable (startrack-navsim) like monitor and fakecam: it loads Cyclone DDS,
// which a one-image `startrack` process must not, and it is a process of its own so a test
// runs it beside startrackd as the ship's navigation would be.
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "adapters/config/yaml_reader.hpp"
#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/participant.hpp"
#include "adapters/dds/timestamp.hpp"
#include "adapters/dds/topic.hpp"
#include "adapters/ins_file/ins_file.hpp"
#include "core/astro/posix_time.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/sim/ins_stream.hpp"
#include "plugins/sim/sim_settings.hpp"
#include "tools/startrack/commands.hpp"
#include "tools/startrack/dds_security_options.hpp"
#include "tools/startrack/ins_options.hpp"
#include "tools/startrack/state_paths.hpp"

namespace startrack::cli {
namespace {

volatile std::sig_atomic_t g_navsim_stop = 0;
extern "C" void on_navsim_signal(int) {
  g_navsim_stop = 1;
}

struct NavsimArgs {
  std::string config;  // a startrackd configuration with source.sim
  std::optional<dds_domainid_t> domain;
  std::string base_id;
  std::string source_name = "navsim";
  InsOptions ins;
  std::uint64_t seed = 1;
  double duration_s = 0.0;  // 0 = until stopped
  double lead_s = 0.5;
  std::string ins_file;  // also write the samples here
  bool no_publish = false;
  SecurityArgs security;
};

constexpr double kChunkS = 5.0;  // samples simulated this far ahead at a time

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

dds::BaseAttitude message_of(const sim::InsSample& s, const std::string& base_id,
                             const std::string& source) {
  dds::BaseAttitude m{};
  dds::copy_bounded(m.base_id, base_id);
  m.time = dds::timestamp_from_utc_posix_ns(s.utc_ns);
  Eigen::Quaterniond q(frames::ned_from_base_of(s.measured));
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  m.q_ned_from_base[0] = q.w();
  m.q_ned_from_base[1] = q.x();
  m.q_ned_from_base[2] = q.y();
  m.q_ned_from_base[3] = q.z();
  // The INS states roll, pitch, yaw sigmas: about base x, y, z (BaseAttitude.sigma_rad).
  for (int i = 0; i < 3; ++i) m.sigma_rad[i] = s.sigma_rad[i];
  dds::copy_bounded(m.source, source);
  return m;
}

void run(const NavsimArgs& a) {
  if (!(a.ins.rate_hz > 0.0)) throw_bad_value("rate", a.ins.rate_hz, "--rate-hz", "must be > 0");
  if (a.duration_s < 0.0) throw_bad_value("duration", a.duration_s, "--duration-s", "is negative");
  if (!a.ins_file.empty() && !(a.duration_s > 0.0))
    throw InputError("navsim: --ins-file needs --duration-s (the file holds every sample)");
  if (a.no_publish && a.ins_file.empty()) throw InputError("navsim: --no-publish needs --ins-file");
  const YAML::Node file = config::load_yaml_file(a.config);
  if (!(file["source"] && file["source"]["sim"]))
    throw InputError("navsim: " + a.config + " has no source.sim section");
  plugins::SourceContext context;
  context.state_dir = state_dir().string();
  context.source_name = a.config;
  context.key_path = "source.sim";
  context.config_dir = std::filesystem::absolute(a.config).parent_path().string();
  const plugins::SimSettings settings = plugins::parse_sim_settings(file["source"]["sim"], context);
  if (!settings.sequence.site)
    throw InputError("navsim: " + a.config + " source.sim has no site (an INS needs local level)");
  const std::string base_id =
      !a.base_id.empty() ? a.base_id
                         : (file["sensor_id"] ? file["sensor_id"].as<std::string>() : "startrack");
  const std::int64_t wall0 = wall_ns();
  const std::int64_t epoch = settings.start_utc_ns.value_or(wall0);
  const std::int64_t offset_ns = epoch - wall0;  // simulated time = wall + offset
  // The motion alone: the INS needs no stars.
  const sim::SkySequence sequence = plugins::make_sky_sequence(
      settings, [](const Eigen::Vector3d&, double, double) { return std::vector<sim::SkyStar>{}; },
      epoch);

  sim::InsSpec spec = ins_spec_of(a.ins, a.seed);

  std::vector<ins_file::InsRecord> records;
  if (a.no_publish) {
    for (const sim::InsSample& s : sim::simulate_ins(
             sequence, spec, epoch, epoch + static_cast<std::int64_t>(a.duration_s * 1e9)))
      records.push_back(ins_record_of(s, a.source_name));
    ins_file::write_ins_file(a.ins_file, records);
    std::printf("navsim: %zu samples written to %s\n", records.size(), a.ins_file.c_str());
    return;
  }
  dds::Participant participant(a.domain, security_from(a.security));
  dds::Topic<dds::BaseAttitude> topic(participant);
  dds::Writer<dds::BaseAttitude> writer(participant, topic);
  std::signal(SIGINT, on_navsim_signal);
  std::signal(SIGTERM, on_navsim_signal);
  std::printf(
      "navsim: publishing startrack/BaseAttitude base '%s' source '%s' at %.1f Hz, epoch %s\n",
      base_id.c_str(), a.source_name.c_str(), a.ins.rate_hz,
      astro::format_utc_posix_ns(epoch, 3).c_str());
  std::fflush(stdout);

  const auto lead_ns = static_cast<std::int64_t>(a.lead_s * 1e9);
  const auto end_ns = a.duration_s > 0.0
                          ? wall0 + offset_ns + static_cast<std::int64_t>(a.duration_s * 1e9)
                          : std::numeric_limits<std::int64_t>::max();
  std::int64_t chunk_t0 = wall0 + offset_ns;
  std::int64_t last_ns = std::numeric_limits<std::int64_t>::min();
  std::uint64_t chunk = 0, published = 0;
  while (g_navsim_stop == 0 && chunk_t0 < end_ns) {
    const std::int64_t chunk_t1 = chunk_t0 + static_cast<std::int64_t>(kChunkS * 1e9);
    spec.seed = a.seed + chunk++;
    for (const sim::InsSample& s : sim::simulate_ins(sequence, spec, chunk_t0, chunk_t1)) {
      if (s.utc_ns <= last_ns || s.utc_ns >= end_ns) continue;
      // Due when the simulated clock is within lead_s of its stamp.
      while (g_navsim_stop == 0 && wall_ns() + offset_ns + lead_ns < s.utc_ns)
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      if (g_navsim_stop != 0) break;
      writer.write(message_of(s, base_id, a.source_name));
      if (!a.ins_file.empty()) records.push_back(ins_record_of(s, a.source_name));
      last_ns = s.utc_ns;
      ++published;
    }
    chunk_t0 = chunk_t1;
  }
  std::printf("navsim: %llu samples published\n", static_cast<unsigned long long>(published));
  if (!a.ins_file.empty()) ins_file::write_ins_file(a.ins_file, records);
}

}  // namespace

void add_navsim_command(CLI::App& app) {
  auto args = std::make_shared<NavsimArgs>();
  CLI::App* c = app.add_subcommand(
      "navsim",
      "Publish a simulated INS stream (startrack/BaseAttitude) for a startrackd on its sim "
      "source: the same ship motion and epoch, with rate, noise, bias and latency");
  c->add_option("--config", args->config,
                "startrackd configuration whose source.sim section gives the motion, site and "
                "start_time")
      ->required()
      ->check(CLI::ExistingFile);
  c->add_option("--domain", args->domain, "DDS domain id (default: CYCLONEDDS_URI's, else 0)");
  c->add_option("--base-id", args->base_id,
                "BaseAttitude.base_id (default: the configuration's sensor_id)");
  c->add_option("--source-name", args->source_name, "BaseAttitude.source")->capture_default_str();
  add_ins_options(*c, args->ins, "", "", false);
  c->add_option("--seed", args->seed, "noise seed")->capture_default_str();
  c->add_option("--duration-s", args->duration_s, "stop after this much simulated time (0: never)")
      ->capture_default_str();
  c->add_option("--lead-s", args->lead_s,
                "publish each sample this long before its stamp on the simulated clock")
      ->capture_default_str();
  c->add_option("--ins-file", args->ins_file,
                "also write the samples (with the truth) to this INS file (JSON lines); needs "
                "--duration-s");
  c->add_flag("--no-publish", args->no_publish,
              "no DDS: write the --ins-file of --duration-s at once");
  add_security_options(*c, args->security);
  c->callback([args] { run(*args); });
}

}  // namespace startrack::cli
