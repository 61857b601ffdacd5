#include "plugins/sim/sim_settings.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "adapters/sim_output/sensor_file.hpp"
#include "core/astro/posix_time.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/sim/synthetic_sky.hpp"
#include "plugins/sim/section_reader.hpp"

namespace startrack::plugins {
namespace {

std::filesystem::path resolve(const std::string& path, const std::string& base_dir) {
  const std::filesystem::path p(path);
  if (p.is_absolute() || base_dir.empty()) return p;
  return std::filesystem::path(base_dir) / p;
}

// A number within [low, high] (inclusive), or nullopt when absent.
std::optional<double> number_in(SectionReader& r, const std::string& key, double low, double high,
                                const char* range) {
  const std::optional<double> value = r.number(key);
  if (value && !(*value >= low && *value <= high)) {
    r.fail(key, number_text(*value), std::string("is outside ") + range);
  }
  return value;
}

double positive(SectionReader& r, const std::string& key, double fallback) {
  const std::optional<double> value = r.number(key);
  if (!value) return fallback;
  if (!(*value > 0.0)) r.fail(key, number_text(*value), "must be > 0");
  return *value;
}

// Keys of the profiles other than `profile` must not be given (they would be silently unused).
void refuse_unused(SectionReader& r, const std::string& key, sim::MotionProfile profile) {
  if (r.has(key)) {
    r.fail(key, "(given)",
           std::string("is not used by the '") + sim::to_string(profile) + "' motion profile");
  }
}

void parse_motion(SectionReader m, sim::MotionSpec& motion) {
  const std::string profile_text = m.text("profile").value_or("static");
  try {
    motion.profile = sim::motion_profile_from_string(profile_text, m.path_of("profile"));
  } catch (const InputError&) {
    m.fail("profile", "'" + profile_text + "'", "is not one of static, leading, ship");
  }
  const bool is_static = motion.profile == sim::MotionProfile::kStatic;
  const bool is_ship = motion.profile == sim::MotionProfile::kShip;
  for (const char* key : {"ra_deg", "dec_deg", "roll_deg"}) {
    if (!is_static) refuse_unused(m, key, motion.profile);
  }
  for (const char* key :
       {"heading_deg", "heading_rate_deg_s", "roll_amplitude_deg", "roll_period_s",
        "pitch_amplitude_deg", "pitch_period_s", "yaw_amplitude_deg", "yaw_period_s"}) {
    if (!is_ship) refuse_unused(m, key, motion.profile);
  }
  if (is_static) {
    const auto ra = number_in(m, "ra_deg", 0.0, 360.0, "[0, 360] deg");
    const auto dec = number_in(m, "dec_deg", -90.0, 90.0, "[-90, 90] deg");
    if (!ra) m.fail("ra_deg", "(missing)", "is required by the 'static' motion profile");
    if (!dec) m.fail("dec_deg", "(missing)", "is required by the 'static' motion profile");
    motion.ra_rad = deg_to_rad(*ra);
    motion.dec_rad = deg_to_rad(*dec);
    motion.roll_rad =
        deg_to_rad(number_in(m, "roll_deg", -360.0, 360.0, "[-360, 360] deg").value_or(0.0));
  }
  if (is_ship) {
    motion.heading_rad =
        deg_to_rad(number_in(m, "heading_deg", -360.0, 360.0, "[-360, 360] deg").value_or(0.0));
    motion.heading_rate_rad_per_s = deg_to_rad(
        number_in(m, "heading_rate_deg_s", -30.0, 30.0, "[-30, 30] deg/s").value_or(0.0));
    const auto oscillation = [&](const std::string& name, double max_amplitude_deg,
                                 double default_period_s, double& amplitude_rad, double& period_s) {
      const std::string range = "[0, " + number_text(max_amplitude_deg) + "] deg";
      amplitude_rad =
          deg_to_rad(number_in(m, name + "_amplitude_deg", 0.0, max_amplitude_deg, range.c_str())
                         .value_or(0.0));
      period_s = positive(m, name + "_period_s", default_period_s);
    };
    oscillation("roll", 90.0, 10.0, motion.roll_amplitude_rad, motion.roll_period_s);
    oscillation("pitch", 90.0, 8.0, motion.pitch_amplitude_rad, motion.pitch_period_s);
    oscillation("yaw", 180.0, 60.0, motion.yaw_amplitude_rad, motion.yaw_period_s);
  }
  m.finish();
}

}  // namespace

double real_sky_stars_per_sq_deg(double magnitude_limit) {
  // log10 N(<V) per sq deg through ~0.12 at V = 6 (about 5000 naked-eye stars) and ~12 at
  // V = 10.5 (Tycho-2 / Hipparcos-era star counts, averaged over the sky).
  return std::pow(10.0, 0.444 * magnitude_limit - 3.59);
}

SimSettings parse_sim_settings(const YAML::Node& section, const SourceContext& context) {
  SectionReader r(section, context.key_path);
  SimSettings s;

  const std::optional<std::string> sensor_file = r.text("sensor_file");
  if (!sensor_file || sensor_file->empty()) {
    r.fail("sensor_file", "(missing)",
           "is required: a sensor description (YAML, e.g. config/sensors/wide-10deg.yaml), "
           "relative to the config file's folder");
  }
  s.sensor_file = resolve(*sensor_file, context.config_dir);
  try {
    s.sensor = sim_output::load_sensor_description(s.sensor_file);
  } catch (const InputError& e) {
    throw InputError(r.path_of("sensor_file") + ": '" + *sensor_file + "': " + e.what());
  }

  s.synthetic_sky = r.flag("synthetic_sky").value_or(false);
  const std::optional<std::string> catalog = r.text("catalog");
  if (s.synthetic_sky) {
    if (catalog)
      r.fail("catalog", "'" + *catalog + "'", "and synthetic_sky: true exclude each other");
    s.synthetic_stars_per_sq_deg =
        positive(r, "synthetic_stars_per_sq_deg",
                 real_sky_stars_per_sq_deg(s.sensor.optics.magnitude_limit));
    if (s.synthetic_stars_per_sq_deg > 10000.0) {
      r.fail("synthetic_stars_per_sq_deg", number_text(s.synthetic_stars_per_sq_deg),
             "is above 10000 stars per square degree");
    }
  } else {
    if (r.has("synthetic_stars_per_sq_deg")) {
      r.fail("synthetic_stars_per_sq_deg", "(given)", "is only used with synthetic_sky: true");
    }
    s.catalog = catalog ? resolve(*catalog, context.config_dir)
                        : std::filesystem::path(context.state_dir) / "catalog.stcat";
    std::error_code error;
    if (!std::filesystem::is_regular_file(s.catalog, error)) {
      r.fail("catalog", "'" + s.catalog.string() + "'",
             catalog ? "is not a readable file"
                     : "(the default, <state_dir>/catalog.stcat) does not exist: give "
                       "catalog: <file>, or synthetic_sky: true");
    }
  }

  s.frame_rate_hz = positive(r, "frame_rate_hz", 2.0);
  if (s.frame_rate_hz > 1000.0) {
    r.fail("frame_rate_hz", number_text(s.frame_rate_hz), "is above 1000 Hz");
  }
  const std::string start = r.text("start_time").value_or("now");
  if (start != "now") {
    try {
      s.start_utc_ns = astro::posix_ns_from_iso8601(start, r.path_of("start_time"));
    } catch (const InputError&) {
      r.fail("start_time", "'" + start + "'",
             "is neither 'now' nor an ISO 8601 UTC time (YYYY-MM-DDThh:mm:ss[.fff]Z)");
    }
  }
  s.frames = r.count("frames").value_or(0);
  s.sequence.seed = r.count("seed").value_or(1);
  s.exposure_s = positive(r, "exposure_s", s.sensor.exposure_s);
  if (s.exposure_s > 3600.0) r.fail("exposure_s", number_text(s.exposure_s), "is above 3600 s");
  s.sequence.earth_orientation.dut1_s =
      number_in(r, "dut1_s", -astro::kMaxAbsDut1_s, astro::kMaxAbsDut1_s, "[-0.9, 0.9] s")
          .value_or(0.0);

  if (const auto steps = r.count("smear_steps")) {
    if (*steps < 1 || *steps > 64)
      r.fail("smear_steps", std::to_string(*steps), "is outside [1, 64]");
    s.sequence.smear_steps = static_cast<int>(*steps);
  }
  parse_motion(r.child("motion"), s.sequence.motion);

  if (r.has("site")) {
    SectionReader site = r.child("site");
    const auto lon = number_in(site, "lon_deg", -180.0, 360.0, "[-180, 360] deg");
    const auto lat = number_in(site, "lat_deg", -90.0, 90.0, "[-90, 90] deg");
    const double height =
        number_in(site, "height_m", -500.0, 20000.0, "[-500, 20000] m").value_or(0.0);
    if (!lon) site.fail("lon_deg", "(missing)", "is required in a site");
    if (!lat) site.fail("lat_deg", "(missing)", "is required in a site");
    site.finish();
    s.sequence.site = astro::make_site_deg(*lon, *lat, height, site.key_path());
  } else {
    (void)r.child("site");
  }
  if (s.sequence.motion.profile != sim::MotionProfile::kStatic && !s.sequence.site) {
    r.fail("site", "(missing)",
           std::string("is required by the '") + sim::to_string(s.sequence.motion.profile) +
               "' motion profile (lon_deg, lat_deg, height_m)");
  }

  SectionReader weather = r.child("weather");
  s.sequence.weather.pressure_hpa =
      number_in(weather, "pressure_hpa", 0.0, 1200.0, "[0, 1200] hPa").value_or(0.0);
  s.sequence.weather.temperature_c =
      number_in(weather, "temperature_c", -90.0, 60.0, "[-90, 60] C").value_or(10.0);
  s.sequence.weather.relative_humidity =
      number_in(weather, "relative_humidity", 0.0, 1.0, "[0, 1]").value_or(0.5);
  s.sequence.weather.wavelength_um =
      number_in(weather, "wavelength_um", 0.3, 30.0, "[0.3, 30] um").value_or(0.55);
  weather.finish();
  astro::validate_weather(s.sequence.weather, weather.key_path());

  if (const auto truth = r.text("truth_file")) {
    if (truth->empty()) r.fail("truth_file", "''", "is empty");
    s.truth_file = resolve(*truth, context.config_dir);
    const std::filesystem::path folder =
        s.truth_file.has_parent_path() ? s.truth_file.parent_path() : ".";
    std::error_code error;
    if (!std::filesystem::is_directory(folder, error)) {
      r.fail("truth_file", "'" + s.truth_file.string() + "'", "is in a folder that does not exist");
    }
  }
  r.finish();
  return s;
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
