#pragma once
// The settings of a simulated camera: the `sim` frame source's configuration section, also
// read by the fake GigE camera (tools/fakecam). Keys, units and defaults: docs/frame-sources.md.

#include <cstdint>
#include <filesystem>
#include <optional>

#include <yaml-cpp/yaml.h>

#include "adapters/config/yaml_reader.hpp"
#include "core/sim/sensor_description.hpp"
#include "core/sim/sky_scene.hpp"
#include "core/sim/sky_sequence.hpp"
#include "plugins/frame_source.hpp"
#include "plugins/section_reader.hpp"

namespace startrack::plugins {

struct SimSettings {
  std::filesystem::path sensor_file;  // resolved against context.config_dir
  sim::SensorDescription sensor;      // loaded from sensor_file: the TRUE sensor
  // Star source: the catalog file (resolved; default <state_dir>/catalog.stcat), or a
  // synthetic sky (core/sim/synthetic_sky.hpp) when synthetic_sky is true.
  std::filesystem::path catalog;
  bool synthetic_sky = false;
  // V uniform in [min(3, limit - 1), limit]; default: real_sky_stars_per_sq_deg(limit).
  double synthetic_stars_per_sq_deg = 0.0;
  double frame_rate_hz = 2.0;                // > 0
  std::optional<std::int64_t> start_utc_ns;  // nullopt = "now" (when the source starts)
  std::uint64_t frames = 0;                  // frame slots before the end; 0 = unlimited
  double exposure_s = 0.0;                   // resolved: the sensor's when not given
  // Motion, site, weather, DUT1 and seed. sequence.epoch_utc_ns is set by the user of the
  // settings to the start time once it is known.
  sim::SequenceSpec sequence;
  std::filesystem::path truth_file;  // JSON-lines truth output; empty = none
};

// Parses and validates the section `r` reads (a map; absent or null is refused for the missing
// sensor_file). Every error is an InputError naming the key path, the bad value, the file
// and line (adapters/config/yaml_reader.hpp): unknown keys, missing sensor_file, an unreadable or
// invalid sensor file, a missing catalog file, frame_rate_hz <= 0, exposure_s <= 0, a bad
// start_time, an unknown motion profile, angles out of range, a non-positive period with a non-zero
// amplitude, a site profile (leading, ship) without a site, an impossible site or weather, |dut1_s|
// > 0.9, an unwritable truth_file folder.
SimSettings parse_sim_settings(config::MapReader r, const SourceContext& context);
// The same through section_reader(section, context).
SimSettings parse_sim_settings(const YAML::Node& section, const SourceContext& context);

// About the number of real stars per square degree down to V = magnitude_limit (the sky
// average): the default density of the synthetic sky, 0.33 at V 7, 12 at V 10.5.
double real_sky_stars_per_sq_deg(double magnitude_limit);

// The star source of the settings: opens the catalog (InputError naming
// context.key_path + ".catalog" when it cannot) or builds the synthetic sky.
sim::StarSource make_star_source(const SimSettings& settings, const SourceContext& context);

// The frame generator of the settings with its motion epoch at `start_utc_ns`.
sim::SkySequence make_sky_sequence(const SimSettings& settings, sim::StarSource stars,
                                   std::int64_t start_utc_ns);

}  // namespace startrack::plugins
