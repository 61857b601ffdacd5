#include "plugins/sim/sim_settings.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "adapters/sim_output/sensor_file.hpp"
#include "core/astro/posix_time.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/sim/synthetic_sky.hpp"

namespace startrack::plugins {
namespace {

using config::Bounds;
using config::MapReader;

// Keys of the profiles other than `profile` must not be given (they would be silently unused).
void refuse_unused(MapReader& m, const char* key, sim::MotionProfile profile) {
  if (m.has(key)) {
    m.fail(key, std::string("is not used by the '") + sim::to_string(profile) + "' motion profile");
  }
}

double degrees_in(MapReader& m, const std::string& key, double lo, double hi, double fallback) {
  return m.real(key, Bounds::closed(lo, hi), "deg").value_or(fallback);
}

void parse_motion(MapReader m, sim::MotionSpec& motion) {
  using sim::MotionProfile;
  motion.profile =
      m.enumeration<MotionProfile>(
           "profile", {{sim::to_string(MotionProfile::kStatic), MotionProfile::kStatic},
                       {sim::to_string(MotionProfile::kLeading), MotionProfile::kLeading},
                       {sim::to_string(MotionProfile::kShip), MotionProfile::kShip}})
          .value_or(MotionProfile::kStatic);
  const bool is_static = motion.profile == MotionProfile::kStatic;
  const bool is_ship = motion.profile == MotionProfile::kShip;
  for (const char* key : {"ra_deg", "dec_deg", "roll_deg"}) {
    if (!is_static) refuse_unused(m, key, motion.profile);
  }
  for (const char* key :
       {"heading_deg", "heading_rate_deg_s", "roll_amplitude_deg", "roll_period_s",
        "pitch_amplitude_deg", "pitch_period_s", "yaw_amplitude_deg", "yaw_period_s", "turns"}) {
    if (!is_ship) refuse_unused(m, key, motion.profile);
  }
  if (is_static) {
    const auto ra = m.real("ra_deg", Bounds::closed(0.0, 360.0), "deg");
    const auto dec = m.real("dec_deg", Bounds::closed(-90.0, 90.0), "deg");
    if (!ra) m.fail_missing("ra_deg", "required by the 'static' motion profile");
    if (!dec) m.fail_missing("dec_deg", "required by the 'static' motion profile");
    motion.ra_rad = deg_to_rad(*ra);
    motion.dec_rad = deg_to_rad(*dec);
    motion.roll_rad = deg_to_rad(degrees_in(m, "roll_deg", -360.0, 360.0, 0.0));
  }
  if (is_ship) {
    motion.heading_rad = deg_to_rad(degrees_in(m, "heading_deg", -360.0, 360.0, 0.0));
    motion.heading_rate_rad_per_s = deg_to_rad(
        m.real("heading_rate_deg_s", Bounds::closed(-30.0, 30.0), "deg/s").value_or(0.0));
    const auto oscillation = [&](const std::string& name, double max_amplitude_deg,
                                 double default_period_s, double& amplitude_rad, double& period_s) {
      amplitude_rad =
          deg_to_rad(degrees_in(m, name + "_amplitude_deg", 0.0, max_amplitude_deg, 0.0));
      period_s = m.real(name + "_period_s", Bounds::positive(), "s").value_or(default_period_s);
    };
    oscillation("roll", 90.0, 10.0, motion.roll_amplitude_rad, motion.roll_period_s);
    oscillation("pitch", 90.0, 8.0, motion.pitch_amplitude_rad, motion.pitch_period_s);
    oscillation("yaw", 180.0, 60.0, motion.yaw_amplitude_rad, motion.yaw_period_s);
    // turns: [{start_s, duration_s, heading_change_deg}, ...] (core/sim/sky_sequence.hpp).
    if (m.has("turns")) {
      const YAML::Node turns = m.node("turns");
      if (!turns.IsSequence())
        m.fail("turns", "must be a list of {start_s, duration_s, heading_change_deg}");
      for (std::size_t i = 0; i < turns.size(); ++i) {
        MapReader t(turns[i], m.path_of("turns") + "[" + std::to_string(i) + "]", m.origin());
        t.allow({"start_s", "duration_s", "heading_change_deg"});
        sim::ShipTurn turn;
        const auto start = t.real("start_s", Bounds::any(), "s");
        const auto duration = t.real("duration_s", Bounds::positive(), "s");
        const auto change = t.real("heading_change_deg", Bounds::closed(-3600.0, 3600.0), "deg");
        if (!start) t.fail_missing("start_s", "when the turn begins, seconds after the start");
        if (!duration) t.fail_missing("duration_s", "how long the turn takes, seconds");
        if (!change) t.fail_missing("heading_change_deg", "the turn's change of heading");
        turn.start_s = *start;
        turn.duration_s = *duration;
        turn.heading_change_rad = deg_to_rad(*change);
        motion.turns.push_back(turn);
      }
    }
  }
  m.finish();
}

std::optional<astro::Site> parse_site(MapReader& r) {
  if (!r.has("site")) return std::nullopt;
  MapReader site = r.map("site");
  const auto lon = site.real("lon_deg", Bounds::closed(-180.0, 360.0), "deg");
  const auto lat = site.real("lat_deg", Bounds::closed(-90.0, 90.0), "deg");
  const double height = site.real("height_m", Bounds::closed(-500.0, 20000.0), "m").value_or(0.0);
  if (!lon) site.fail_missing("lon_deg", "required in a site");
  if (!lat) site.fail_missing("lat_deg", "required in a site");
  site.finish();
  return astro::make_site_deg(*lon, *lat, height, site.key_path() + " in " + site.where());
}

astro::Weather parse_weather(MapReader weather) {
  astro::Weather w;
  w.pressure_hpa = weather.real("pressure_hpa", Bounds::closed(0.0, 1200.0), "hPa").value_or(0.0);
  w.temperature_c = weather.real("temperature_c", Bounds::closed(-90.0, 60.0), "C").value_or(10.0);
  w.relative_humidity = weather.real("relative_humidity", Bounds::closed(0.0, 1.0)).value_or(0.5);
  w.wavelength_um = weather.real("wavelength_um", Bounds::closed(0.3, 30.0), "um").value_or(0.55);
  weather.finish();
  astro::validate_weather(w, weather.key_path() + " in " + weather.where());
  return w;
}

// "now" (nullopt) or an ISO 8601 UTC time.
std::optional<std::int64_t> parse_start_time(MapReader& r) {
  const std::string start = r.text("start_time").value_or("now");
  if (start == "now") return std::nullopt;
  try {
    return astro::posix_ns_from_iso8601(start, r.path_of("start_time"));
  } catch (const InputError&) {
    r.fail("start_time", "is neither 'now' nor an ISO 8601 UTC time (YYYY-MM-DDThh:mm:ss[.fff]Z)");
  }
}

}  // namespace

double real_sky_stars_per_sq_deg(double magnitude_limit) {
  // log10 N(<V) per sq deg through ~0.12 at V = 6 (about 5000 naked-eye stars) and ~12 at
  // V = 10.5 (Tycho-2 / Hipparcos-era star counts, averaged over the sky).
  return std::pow(10.0, 0.444 * magnitude_limit - 3.59);
}

SimSettings parse_sim_settings(config::MapReader r, const SourceContext& context) {
  SimSettings s;
  if (!r.has("sensor_file")) {
    r.fail_missing("sensor_file",
                   "required: a sensor description (YAML, e.g. config/sensors/wide-10deg.yaml), "
                   "relative to the config file's folder");
  }
  s.sensor_file = *r.existing_file("sensor_file");
  try {
    s.sensor = sim_output::load_sensor_description(s.sensor_file);
  } catch (const InputError& e) {
    throw InputError(r.path_of("sensor_file") + " (from " + r.where("sensor_file") +
                     "): " + e.what());
  }

  s.synthetic_sky = r.boolean("synthetic_sky").value_or(false);
  if (s.synthetic_sky) {
    if (r.has("catalog")) r.fail("catalog", "and synthetic_sky: true exclude each other");
    s.synthetic_stars_per_sq_deg =
        r.real("synthetic_stars_per_sq_deg", Bounds::above(0.0, 10000.0), "stars per square degree")
            .value_or(real_sky_stars_per_sq_deg(s.sensor.optics.magnitude_limit));
  } else {
    if (r.has("synthetic_stars_per_sq_deg")) {
      r.fail("synthetic_stars_per_sq_deg", "is only used with synthetic_sky: true");
    }
    if (const auto catalog = r.existing_file("catalog")) {
      s.catalog = *catalog;
    } else {
      s.catalog = std::filesystem::path(context.state_dir) / "catalog.stcat";
      std::error_code error;
      if (!std::filesystem::is_regular_file(s.catalog, error)) {
        r.fail("catalog", "is not given, and the default <state_dir>/catalog.stcat (" +
                              s.catalog.string() +
                              ") does not exist: give catalog: <file>, or synthetic_sky: true");
      }
    }
  }

  s.frame_rate_hz = r.real("frame_rate_hz", Bounds::positive(), "Hz").value_or(2.0);
  if (s.frame_rate_hz > 1000.0) r.fail("frame_rate_hz", "is above 1000 Hz");
  s.start_utc_ns = parse_start_time(r);
  constexpr long long kMax = std::numeric_limits<long long>::max();
  s.frames = static_cast<std::uint64_t>(r.integer("frames", 0, kMax, "0 = unlimited").value_or(0));
  s.sequence.seed = static_cast<std::uint64_t>(r.integer("seed", 0, kMax).value_or(1));
  s.exposure_s =
      r.real("exposure_s", Bounds::above(0.0, 3600.0), "s").value_or(s.sensor.exposure_s);
  s.sequence.earth_orientation.dut1_s =
      r.real("dut1_s", Bounds::closed(-astro::kMaxAbsDut1_s, astro::kMaxAbsDut1_s), "s")
          .value_or(0.0);
  s.sequence.smear_steps =
      static_cast<int>(r.integer("smear_steps", 1, 64).value_or(s.sequence.smear_steps));
  parse_motion(r.map("motion"), s.sequence.motion);
  s.sequence.site = parse_site(r);
  if (s.sequence.motion.profile != sim::MotionProfile::kStatic && !s.sequence.site) {
    r.fail_missing("site", std::string("required by the '") +
                               sim::to_string(s.sequence.motion.profile) +
                               "' motion profile (lon_deg, lat_deg, height_m)");
  }
  s.sequence.weather = parse_weather(r.map("weather"));

  if (const auto truth = r.path("truth_file")) {
    s.truth_file = *truth;
    const std::filesystem::path folder =
        s.truth_file.has_parent_path() ? s.truth_file.parent_path() : ".";
    std::error_code error;
    if (!std::filesystem::is_directory(folder, error)) {
      r.fail("truth_file", "is in a folder that does not exist (" + folder.string() + ")");
    }
  }
  r.finish();
  return s;
}

SimSettings parse_sim_settings(const YAML::Node& section, const SourceContext& context) {
  return parse_sim_settings(section_reader(section, context), context);
}

sim::StarSource make_star_source(const SimSettings& settings, const SourceContext& context) {
  if (settings.synthetic_sky) {
    const double limit = settings.sensor.optics.magnitude_limit;
    return sim::synthetic_sky({settings.synthetic_stars_per_sq_deg, std::min(3.0, limit - 1.0),
                               settings.sensor.optics.magnitude_limit, settings.sequence.seed});
  }
  try {
    return sim::catalog_star_source(settings.catalog);
  } catch (const InputError& e) {
    throw InputError(context.key_path + ".catalog: '" + settings.catalog.string() +
                     "': " + e.what());
  }
}

sim::SkySequence make_sky_sequence(const SimSettings& settings, sim::StarSource stars,
                                   std::int64_t start_utc_ns) {
  sim::SequenceSpec spec = settings.sequence;
  spec.epoch_utc_ns = start_utc_ns;
  return sim::SkySequence(settings.sensor, std::move(stars), std::move(spec));
}

}  // namespace startrack::plugins
