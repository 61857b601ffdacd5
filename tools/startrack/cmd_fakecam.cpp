// `startrack fakecam`: a GigE Vision camera simulator (tools/fakecam) serving on 127.0.0.1
// the sky core/sim renders live (--config with a sim section, or --sensor and friends), the
// images of a folder (--frames-from) or a test pattern; with packet loss (--drop-fraction),
// a truth file (--truth, JSON lines) and a scripted outage (--stop-after, --restart-after).
// Prints "fakecam: ready ..." on stdout once it serves; stops on SIGINT/SIGTERM.
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#include <yaml-cpp/yaml.h>

#include "adapters/config/yaml_reader.hpp"
#include "core/common/input_error.hpp"
#include "plugins/sim/sim_settings.hpp"
#include "tools/fakecam/fake_camera.hpp"
#include "tools/fakecam/scene_renderer.hpp"
#include "tools/startrack/commands.hpp"
#include "tools/startrack/state_paths.hpp"

namespace startrack::cli {
namespace {

volatile std::sig_atomic_t g_fakecam_stop = 0;
extern "C" void on_fakecam_signal(int) {
  g_fakecam_stop = 1;
}

struct FakecamArgs {
  std::string config;
  std::string sensor;
  std::string catalog;
  bool synthetic_sky = false;
  double ra_deg = 0.0, dec_deg = 0.0, roll_deg = 0.0;
  std::string frames_from;
  std::string sensor_size;  // WxH, test pattern and folder
  std::string address = "127.0.0.1";
  std::string serial = "STARTRACK-FAKE";
  std::string pixel_format;
  std::string pixel_formats = "Mono8,Mono12,Mono16,Mono12p,Mono12Packed";
  bool no_exposure_feature = false;
  bool no_gain_feature = false;
  double frame_rate_hz = 0.0;  // 0: the config's, else 10
  double exposure_s = 0.0;     // 0: the config's, else 0.1
  double gain_db = 0.0;
  double drop_fraction = 0.0;
  std::string truth;
  double stop_after_s = 0.0;
  double restart_after_s = 0.0;
};

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    if (!item.empty()) parts.push_back(item);
  }
  return parts;
}

void parse_size(const std::string& text, int& width, int& height) {
  const auto x = text.find('x');
  try {
    if (x == std::string::npos) throw std::invalid_argument(text);
    std::size_t used = 0;
    width = std::stoi(text.substr(0, x), &used);
    height = std::stoi(text.substr(x + 1));
  } catch (const std::exception&) {
    throw_bad_value("sensor size", "'" + text + "'", "--sensor-size", "is not WIDTHxHEIGHT");
  }
}

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// The renderer and the camera options the arguments describe.
std::unique_ptr<fakecam::SceneRenderer> build(const FakecamArgs& a,
                                              fakecam::FakeCameraOptions& options) {
  options.address = a.address;
  options.serial = a.serial;
  options.genicam.pixel_formats = split(a.pixel_formats);
  options.genicam.exposure_feature = !a.no_exposure_feature;
  options.genicam.gain_feature = !a.no_gain_feature;
  options.gain_db = a.gain_db;
  options.packet_loss_fraction = a.drop_fraction;
  options.truth_path = a.truth;
  options.frame_rate_hz = a.frame_rate_hz > 0.0 ? a.frame_rate_hz : 10.0;
  options.exposure_s = a.exposure_s > 0.0 ? a.exposure_s : 0.1;
  options.pixel_format = a.pixel_format.empty() ? "Mono16" : a.pixel_format;

  const int sources = (!a.config.empty()) + (!a.sensor.empty()) + (!a.frames_from.empty());
  if (sources > 1) {
    throw InputError("fakecam: give only one of --config, --sensor and --frames-from");
  }
  if (!a.config.empty() || !a.sensor.empty()) {
    YAML::Node section;
    plugins::SourceContext context;
    context.state_dir = state_dir().string();
    if (!a.config.empty()) {
      const YAML::Node file = config::load_yaml_file(a.config);
      context.source_name = a.config;
      // A daemon config (source.sim), a file with a sim: section, or the section itself.
      if (file["source"] && file["source"]["sim"]) {
        section = file["source"]["sim"];
        context.key_path = "source.sim";
      } else if (file["sim"]) {
        section = file["sim"];
        context.key_path = "sim";
      } else {
        section = file;
        context.key_path = "";
      }
      context.config_dir = std::filesystem::absolute(a.config).parent_path().string();
    } else {
      section["sensor_file"] = std::filesystem::absolute(a.sensor).string();
      if (a.synthetic_sky) {
        section["synthetic_sky"] = true;
      } else if (!a.catalog.empty()) {
        section["catalog"] = std::filesystem::absolute(a.catalog).string();
      }
      section["motion"]["profile"] = "static";
      section["motion"]["ra_deg"] = a.ra_deg;
      section["motion"]["dec_deg"] = a.dec_deg;
      section["motion"]["roll_deg"] = a.roll_deg;
      context.key_path = "fakecam options";
      context.config_dir = std::filesystem::current_path().string();
    }
    auto settings = plugins::parse_sim_settings(section, context);
    auto stars = plugins::make_star_source(settings, context);
    const std::int64_t wall = now_ns();
    const std::int64_t start = settings.start_utc_ns.value_or(wall);
    auto sky = std::make_shared<const sim::SkySequence>(
        plugins::make_sky_sequence(settings, std::move(stars), start));
    options.sensor_width = settings.sensor.detector.width_px;
    options.sensor_height = settings.sensor.detector.height_px;
    if (a.frame_rate_hz <= 0.0) options.frame_rate_hz = settings.frame_rate_hz;
    if (a.exposure_s <= 0.0) options.exposure_s = settings.exposure_s;
    if (a.truth.empty()) options.truth_path = settings.truth_file;
    if (a.pixel_format.empty()) {
      const int bits = settings.sensor.detector.bit_depth;
      options.pixel_format = bits == 8 ? "Mono8" : bits == 12 ? "Mono12" : "Mono16";
    }
    return fakecam::make_sky_renderer(sky, start - wall);
  }
  options.sensor_width = 1024;
  options.sensor_height = 1024;
  if (!a.sensor_size.empty())
    parse_size(a.sensor_size, options.sensor_width, options.sensor_height);
  if (!a.frames_from.empty()) return fakecam::make_folder_renderer(a.frames_from, 0.1);
  return fakecam::make_test_pattern(0.1);
}

// Sleeps until `seconds` passed (forever when <= 0) or a stop signal.
void serve_for(double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!g_fakecam_stop && (seconds <= 0.0 || std::chrono::steady_clock::now() < end)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

void run(const FakecamArgs& a) {
  if (a.restart_after_s > 0.0 && a.stop_after_s <= 0.0) {
    throw InputError("fakecam: --restart-after needs --stop-after");
  }
  fakecam::FakeCameraOptions options;
  auto renderer = build(a, options);
  g_fakecam_stop = 0;
  std::signal(SIGINT, on_fakecam_signal);
  std::signal(SIGTERM, on_fakecam_signal);
  auto camera = std::make_unique<fakecam::FakeCamera>(options, std::move(renderer));
  std::printf("fakecam: ready: %s, %s at %.6g Hz, exposure %.6g s\n", camera->describe().c_str(),
              options.pixel_format.c_str(), options.frame_rate_hz, options.exposure_s);
  std::fflush(stdout);
  if (a.stop_after_s <= 0.0) {
    serve_for(0.0);
    return;
  }
  serve_for(a.stop_after_s);
  if (g_fakecam_stop) return;
  camera.reset();
  std::printf("fakecam: stopped after %.6g s\n", a.stop_after_s);
  std::fflush(stdout);
  if (a.restart_after_s <= 0.0) return;
  serve_for(a.restart_after_s);
  if (g_fakecam_stop) return;
  options.truth_append = true;
  camera = std::make_unique<fakecam::FakeCamera>(options, build(a, options));
  std::printf("fakecam: ready again after %.6g s down\n", a.restart_after_s);
  std::fflush(stdout);
  serve_for(0.0);
}

}  // namespace

void add_fakecam_command(CLI::App& app) {
  auto args = std::make_shared<FakecamArgs>();
  CLI::App* cmd = app.add_subcommand(
      "fakecam",
      "A GigE Vision camera simulator (Aravis fake camera, real GVCP/GVSP) on 127.0.0.1.\n"
      "Frames: the sky rendered live (--config or --sensor), images of a folder\n"
      "(--frames-from) or a test pattern (default). The client's ExposureTime (us), Gain (dB)\n"
      "and PixelFormat (Mono8, Mono12, Mono16, Mono12p, Mono12Packed) change the rendering.\n"
      "Examples:\n"
      "  startrack fakecam --config sim.yaml --truth truth.jsonl\n"
      "  startrack fakecam --sensor config/sensors/seed-2deg.yaml --synthetic-sky --ra-deg 80 "
      "--dec-deg 20\n"
      "  startrack fakecam --sensor-size 2048x2048 --drop-fraction 0.01 --frame-rate 20\n"
      "Prints 'fakecam: ready: ...' once it serves; stops on SIGINT/SIGTERM.");
  cmd->add_option("--config", args->config,
                  "YAML file: a sim section (keys of docs/frame-sources.md), a file with a "
                  "'sim:' map, or a daemon config with source.sim");
  cmd->add_option("--sensor", args->sensor,
                  "sensor YAML (config/sensors/*.yaml): the sky, static pointing");
  cmd->add_option("--catalog", args->catalog,
                  "star catalog (.stcat) for --sensor (default: the state dir's)");
  cmd->add_flag("--synthetic-sky", args->synthetic_sky,
                "a synthetic star field instead of a catalog");
  cmd->add_option("--ra-deg", args->ra_deg, "boresight RA for --sensor, deg")
      ->capture_default_str();
  cmd->add_option("--dec-deg", args->dec_deg, "boresight Dec for --sensor, deg")
      ->capture_default_str();
  cmd->add_option("--roll-deg", args->roll_deg, "roll for --sensor, deg")->capture_default_str();
  cmd->add_option("--frames-from", args->frames_from,
                  "folder of .png/.tif/.pgm images, looped in name order");
  cmd->add_option("--sensor-size", args->sensor_size,
                  "WIDTHxHEIGHT for the test pattern and --frames-from (default 1024x1024)");
  cmd->add_option("--address", args->address, "listening IPv4 address (GVCP port 3956)")
      ->capture_default_str();
  cmd->add_option("--serial", args->serial, "serial number")->capture_default_str();
  cmd->add_option("--pixel-format", args->pixel_format,
                  "pixel format at power-up (default: the sensor's bit depth, else Mono16)");
  cmd->add_option("--pixel-formats", args->pixel_formats,
                  "comma-separated formats the camera offers")
      ->capture_default_str();
  cmd->add_flag("--no-exposure-feature", args->no_exposure_feature,
                "serve a camera without ExposureTime");
  cmd->add_flag("--no-gain-feature", args->no_gain_feature, "serve a camera without Gain");
  cmd->add_option("--frame-rate", args->frame_rate_hz,
                  "frames per second (default: the config's, else 10)");
  cmd->add_option("--exposure", args->exposure_s,
                  "exposure at power-up, s (default: the config's, else 0.1)");
  cmd->add_option("--gain", args->gain_db, "gain at power-up, dB [0, 24]")->capture_default_str();
  cmd->add_option("--drop-fraction", args->drop_fraction,
                  "fraction of GVSP packets dropped at random, [0, 1) (0.01 = 1%)")
      ->capture_default_str();
  cmd->add_option("--truth", args->truth,
                  "truth JSON lines, one per frame (frame_id, source_sequence, utc, attitude)");
  cmd->add_option("--stop-after", args->stop_after_s,
                  "stop serving after S seconds (like a pulled cable)");
  cmd->add_option("--restart-after", args->restart_after_s,
                  "with --stop-after: serve again S seconds later");
  cmd->callback([args] { run(*args); });
}

}  // namespace startrack::cli
