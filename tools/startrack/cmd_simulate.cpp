// startrack simulate: simulated star-sensor frames with exact ground truth (FITS + JSON truth
// sidecar + quick-look PNG), one frame or a sequence (random pointings or a ship's motion:
// core/sim/sky_sequence's ship profile, with its INS stream written beside the frames as an
// INS file, core/sim/ins_stream and adapters/ins_file).

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "adapters/ins_file/ins_file.hpp"
#include "adapters/sim_output/sensor_file.hpp"
#include "adapters/sim_output/sim_fits.hpp"
#include "adapters/sim_output/truth_json.hpp"
#include "core/astro/posix_time.hpp"
#include "core/astro/site.hpp"
#include "core/astro/time_scales.hpp"
#include "core/catalog/star_catalog.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/sim/ins_stream.hpp"
#include "core/sim/sky_scene.hpp"
#include "core/sim/sky_sequence.hpp"
#include "core/sim/synthetic_sky.hpp"
#include "tools/startrack/commands.hpp"
#include "tools/startrack/ins_options.hpp"
#include "tools/startrack/progress.hpp"
#include "tools/startrack/state_paths.hpp"

namespace startrack::cli {
namespace {

struct SimulateOptions {
  std::string sensor_path;
  std::string out_dir;
  // ICRS pointing
  std::optional<double> ra_deg, dec_deg;
  double roll_deg = 0.0;
  // Site pointing
  bool zenith = false;
  std::optional<double> lon_deg, lat_deg;
  double height_m = 0.0;
  std::string time;
  double dut1_s = 0.0;
  double yaw_deg = 0.0, pitch_deg = 0.0, roll_base_deg = 0.0;
  double pressure_hpa = 1013.25, temperature_c = 10.0, humidity = 0.5, wavelength_um = 0.55;
  // Exposure, sequence, extras
  std::optional<double> exposure_s;
  int count = 1;
  std::string motion;  // "", "random" or "ship"
  double interval_s = 1.0;
  double yaw_amplitude_deg = 2.0, yaw_period_s = 60.0;
  double pitch_amplitude_deg = 3.0, pitch_period_s = 8.0;
  double roll_amplitude_deg = 8.0, roll_period_s = 12.0;
  std::vector<std::string> turns;  // ship: "START_S,DURATION_S,CHANGE_DEG" each
  // ship: the INS file beside the frames (ins.jsonl), its rate, noise, bias and latency.
  bool ins = true;
  InsOptions ins_options;
  int false_stars = 0;
  bool planet = false;
  int streaks = 0;
  int cosmic_rays = 0;
  double missing_fraction = 0.0;
  int bit_depth = 0;  // 0 = the sensor's
  std::uint64_t seed = 1;
  std::string catalog_path;
  double synthetic_sky_density = 0.0;  // > 0: synthetic stars instead of the catalog
  bool png = true;
};

// The star source: the catalog (kept open by the returned pointer) or a synthetic sky.
sim::StarSource make_star_source(const SimulateOptions& o,
                                 std::shared_ptr<catalog::StarCatalog>& keep_open) {
  if (o.synthetic_sky_density > 0.0) {
    return sim::synthetic_sky({o.synthetic_sky_density, 3.0, 12.0, o.seed});
  }
  const std::string path = o.catalog_path.empty() ? default_catalog_path() : o.catalog_path;
  keep_open = std::make_shared<catalog::StarCatalog>(catalog::StarCatalog::open(path));
  const std::shared_ptr<catalog::StarCatalog> cat = keep_open;
  return [cat](const Eigen::Vector3d& centre, double radius_rad, double mag_limit) {
    std::vector<std::uint32_t> indices;
    cat->cone(centre, radius_rad, mag_limit, indices);
    std::vector<sim::SkyStar> stars;
    stars.reserve(indices.size());
    for (const std::uint32_t i : indices) {
      const catalog::CatalogStar& s = (*cat)[i];
      stars.push_back({s.id, static_cast<double>(s.vmag), catalog::to_astrometry(s)});
    }
    return stars;
  };
}

// --bit-depth other than the sensor's: the ADC range changes by 2^(native - new); the gain
// (e-/ADU) changes by the square root of that, halfway in log. So an 8-bit frame of a 16-bit
// sensor has 16x the gain: the range spans 1/16 of the 16-bit range in electrons, faint stars
// keep a few ADU above the noise and bright ones saturate earlier, as on an 8-bit camera run
// at high gain. The bias keeps its value in electrons.
void apply_bit_depth(sim::SensorDescription& sensor, int bit_depth) {
  if (bit_depth == 0 || bit_depth == sensor.detector.bit_depth) return;
  if (bit_depth != 8 && bit_depth != 16) {
    throw_bad_value("bit depth", bit_depth, "--bit-depth", "must be 8 or 16");
  }
  const double scale = std::sqrt(std::ldexp(1.0, sensor.detector.bit_depth - bit_depth));
  sensor.detector.gain_e_per_adu *= scale;
  sensor.detector.bias_adu /= scale;
  sensor.detector.bit_depth = bit_depth;
}

bool site_mode(const SimulateOptions& o) {
  return o.zenith || o.lon_deg || o.lat_deg;
}

void check_options(const SimulateOptions& o) {
  if (o.count < 1) throw_bad_value("frame count", o.count, "--count", "must be >= 1");
  if (!o.motion.empty() && o.motion != "random" && o.motion != "ship") {
    throw_bad_value("motion", o.motion, "--motion", "must be random or ship");
  }
  if (site_mode(o)) {
    if (o.ra_deg || o.dec_deg) {
      throw InputError(
          "--ra/--dec and a site pointing (--zenith, --lon, --lat) exclude each other");
    }
    if (!o.lon_deg || !o.lat_deg) throw InputError("a site pointing needs --lon and --lat");
    if (o.time.empty()) throw InputError("a site pointing needs --time (UTC, ISO 8601)");
  } else {
    if (o.motion == "ship") {
      throw InputError("--motion ship needs a site pointing (--zenith --lon --lat --time)");
    }
    if (o.motion != "random" && (!o.ra_deg || !o.dec_deg)) {
      throw InputError(
          "give a pointing: --ra --dec [--roll], or --zenith --lon --lat --time, or "
          "--motion random");
    }
  }
  if (!(o.missing_fraction >= 0.0 && o.missing_fraction <= 1.0)) {
    throw_bad_value("missing-star fraction", o.missing_fraction, "--missing-fraction",
                    "must be in [0, 1]");
  }
  if (o.false_stars < 0 || o.streaks < 0 || o.cosmic_rays < 0) {
    throw InputError("--false-stars, --streaks and --cosmic-rays must not be negative");
  }
  if (!(o.interval_s > 0.0))
    throw_bad_value("frame interval", o.interval_s, "--interval", "must be > 0 s");
  if (o.motion == "ship" && (o.pitch_deg != 0.0 || o.roll_base_deg != 0.0)) {
    throw InputError(
        "--motion ship oscillates about a level base (core/sim/sky_sequence's ship profile): "
        "--pitch and --roll-base must be 0 with it");
  }
  if (!o.turns.empty() && o.motion != "ship") throw InputError("--turn needs --motion ship");
}

// A --turn "START_S,DURATION_S,CHANGE_DEG".
sim::ShipTurn turn_of(const std::string& text) {
  sim::ShipTurn t;
  double change_deg = 0.0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%lf,%lf,%lf%c", &t.start_s, &t.duration_s, &change_deg, &tail) !=
      3)
    throw_bad_value("turn", "'" + text + "'", "--turn", "is not START_S,DURATION_S,CHANGE_DEG");
  t.heading_change_rad = deg_to_rad(change_deg);
  return t;
}

// The ship's motion as core/sim/sky_sequence's ship profile (the daemon's sim source and
// `startrack navsim` move the same way): heading --yaw at --time, the oscillations, the turns.
sim::SequenceSpec ship_sequence_spec(const SimulateOptions& o) {
  sim::SequenceSpec spec;
  spec.motion.profile = sim::MotionProfile::kShip;
  spec.motion.heading_rad = deg_to_rad(o.yaw_deg);
  spec.motion.yaw_amplitude_rad = deg_to_rad(o.yaw_amplitude_deg);
  spec.motion.yaw_period_s = o.yaw_period_s;
  spec.motion.pitch_amplitude_rad = deg_to_rad(o.pitch_amplitude_deg);
  spec.motion.pitch_period_s = o.pitch_period_s;
  spec.motion.roll_amplitude_rad = deg_to_rad(o.roll_amplitude_deg);
  spec.motion.roll_period_s = o.roll_period_s;
  for (const std::string& t : o.turns) spec.motion.turns.push_back(turn_of(t));
  spec.site = astro::make_site_deg(*o.lon_deg, *o.lat_deg, o.height_m, "--lon/--lat/--height");
  spec.earth_orientation.dut1_s = o.dut1_s;
  spec.epoch_utc_ns = astro::posix_ns_from_iso8601(o.time, "--time");
  spec.seed = o.seed;
  return spec;
}

// The INS stream of the ship's motion from 1 s before the first frame to 1 s after the last,
// written to <out>/ins.jsonl with its truth.
void write_ins_file(const SimulateOptions& o, const sim::SkySequence& ship) {
  const sim::InsSpec spec = ins_spec_of(o.ins_options, o.seed);
  const std::int64_t t0 = ship.spec().epoch_utc_ns - astro::kNsPerSecond;
  const std::int64_t t1 =
      ship.spec().epoch_utc_ns +
      static_cast<std::int64_t>(std::llround((o.count - 1) * o.interval_s * 1e9)) +
      astro::kNsPerSecond;
  std::vector<ins_file::InsRecord> records;
  for (const sim::InsSample& s : sim::simulate_ins(ship, spec, t0, t1))
    records.push_back(ins_record_of(s, "simulate"));
  const std::filesystem::path path = std::filesystem::path(o.out_dir) / "ins.jsonl";
  ins_file::write_ins_file(path, records);
  std::printf("%s: %zu INS samples at %.1f Hz\n", path.string().c_str(), records.size(),
              o.ins_options.rate_hz);
}

// The pointing of frame i.
std::variant<sim::IcrsPointing, sim::SitePointing> pointing_of_frame(const SimulateOptions& o,
                                                                     int i, std::mt19937_64& rng,
                                                                     const sim::SkySequence* ship) {
  std::optional<astro::TwoPartJd> utc;
  if (!o.time.empty()) {
    utc = astro::parse_utc_iso8601(o.time, "--time");
    utc->jd2 += i * o.interval_s / kSecondsPerDay;
  }
  std::uniform_real_distribution<double> u(0.0, 1.0);
  if (!site_mode(o)) {
    sim::IcrsPointing p;
    p.utc = utc;
    p.dut1_s = o.dut1_s;
    if (o.motion == "random") {
      p.sky.ra_rad = kTwoPi * u(rng);
      p.sky.dec_rad = std::asin(2.0 * u(rng) - 1.0);
      p.sky.roll_rad = kTwoPi * u(rng);
    } else {
      p.sky = {deg_to_rad(*o.ra_deg), deg_to_rad(*o.dec_deg), deg_to_rad(o.roll_deg)};
    }
    return p;
  }
  sim::SitePointing p;
  p.site = astro::make_site_deg(*o.lon_deg, *o.lat_deg, o.height_m, "--lon/--lat/--height");
  p.utc = *utc;
  p.dut1_s = o.dut1_s;
  p.weather = {o.pressure_hpa, o.temperature_c, o.humidity, o.wavelength_um};
  astro::validate_weather(p.weather, "--pressure/--temperature/--humidity/--wavelength");
  double yaw = o.yaw_deg, pitch = o.pitch_deg, roll = o.roll_base_deg;
  if (o.motion == "random") {
    yaw = 360.0 * u(rng);
    pitch += o.pitch_amplitude_deg * (2.0 * u(rng) - 1.0);
    roll += o.roll_amplitude_deg * (2.0 * u(rng) - 1.0);
  } else if (o.motion == "ship") {
    const std::int64_t t_ns =
        ship->spec().epoch_utc_ns + static_cast<std::int64_t>(std::llround(i * o.interval_s * 1e9));
    p.base = *ship->base_angles_at(t_ns);
    return p;
  }
  p.base = {deg_to_rad(yaw), deg_to_rad(pitch), deg_to_rad(roll)};
  return p;
}

void run_simulate(const SimulateOptions& o) {
  check_options(o);
  sim::SensorDescription sensor = sim_output::load_sensor_description(o.sensor_path);
  apply_bit_depth(sensor, o.bit_depth);
  std::shared_ptr<catalog::StarCatalog> catalog_file;
  const sim::StarSource stars = make_star_source(o, catalog_file);
  std::error_code error;
  std::filesystem::create_directories(o.out_dir, error);
  if (error) throw InputError("output folder " + o.out_dir + " (--out): " + error.message());

  // The ship's motion (and its INS) from the one motion model, core/sim/sky_sequence.
  std::optional<sim::SkySequence> ship;
  if (o.motion == "ship") {
    ship.emplace(sensor, stars, ship_sequence_spec(o));
    if (o.ins) write_ins_file(o, *ship);
  }
  std::mt19937_64 pointing_rng(o.seed);
  std::optional<ProgressBar> bar;
  if (o.count > 1) bar.emplace("simulate", static_cast<std::size_t>(o.count));
  for (int i = 0; i < o.count; ++i) {
    sim::SceneSpec spec;
    spec.pointing = pointing_of_frame(o, i, pointing_rng, ship ? &*ship : nullptr);
    spec.exposure_s = o.exposure_s;
    spec.extras = {o.false_stars, o.planet, o.streaks, o.cosmic_rays, o.missing_fraction};
    spec.seed = o.seed + static_cast<std::uint64_t>(i);
    const sim::SceneTruth truth = sim::compute_scene(sensor, spec, stars);
    const image::Image frame = sim::render_scene(sensor, truth);

    char stem[32];
    std::snprintf(stem, sizeof stem, "frame_%04d", i);
    const std::filesystem::path dir(o.out_dir);
    const std::string fits_name = std::string(stem) + ".fits";
    const std::string truth_name = std::string(stem) + ".truth.json";
    sim_output::write_sim_fits(dir / fits_name, frame, sensor, truth, truth_name);
    sim_output::write_truth_json(dir / truth_name,
                                 sim_output::truth_to_json(truth, sensor, fits_name));
    if (o.png) sim_output::write_quicklook_png(dir / (std::string(stem) + ".png"), frame);

    std::size_t on_detector = 0, rendered = 0;
    for (const sim::TruthStar& t : truth.stars) {
      on_detector += t.on_detector ? 1 : 0;
      rendered += (t.on_detector && t.rendered) ? 1 : 0;
    }
    std::printf(
        "%s: %zu stars on the detector (%zu rendered), %zu false objects, boresight RA "
        "%.6f Dec %.6f roll %.4f deg (%s places)\n",
        (dir / fits_name).string().c_str(), on_detector, rendered, truth.false_objects.size(),
        rad_to_deg(truth.pointing.ra_rad), rad_to_deg(truth.pointing.dec_rad),
        rad_to_deg(truth.pointing.roll_rad), sim::to_string(truth.place));
    if (bar) bar->update(static_cast<std::size_t>(i + 1));
  }
}

}  // namespace

void add_simulate_command(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "simulate",
      "Simulated star-sensor frames with exact ground truth: FITS + truth JSON + PNG per frame.\n"
      "Pointing: --ra --dec [--roll] (ICRS boresight; roll = position angle of the detector +y\n"
      "axis on the sky, from north through east), or a site: --zenith --lon --lat --time\n"
      "[--yaw --pitch --roll-base] (base attitude to local north-east-down; 0,0,0 = leveled,\n"
      "north-aligned, boresight at the zenith; observed places with refraction from the weather).");
  cmd->add_option("--sensor", o->sensor_path, "sensor description (YAML, config/sensors/)")
      ->required();
  cmd->add_option("--out", o->out_dir, "output folder")->required();
  cmd->add_option("--ra", o->ra_deg, "boresight right ascension, ICRS, deg");
  cmd->add_option("--dec", o->dec_deg, "boresight declination, ICRS, deg");
  cmd->add_option("--roll", o->roll_deg, "position angle of detector +y, N through E, deg");
  cmd->add_flag("--zenith", o->zenith, "site pointing (base attitude relative to local NED)");
  cmd->add_option("--lon", o->lon_deg, "site east longitude, deg");
  cmd->add_option("--lat", o->lat_deg, "site geodetic latitude, deg");
  cmd->add_option("--height", o->height_m, "site height above the WGS84 ellipsoid, m");
  cmd->add_option("--time", o->time,
                  "UTC mid-exposure, ISO 8601 (site mode: required; ICRS mode: apparent places)");
  cmd->add_option("--dut1", o->dut1_s, "UT1 - UTC, s");
  cmd->add_option("--yaw", o->yaw_deg, "base yaw (heading), deg");
  cmd->add_option("--pitch", o->pitch_deg, "base pitch, nose up positive, deg");
  cmd->add_option("--roll-base", o->roll_base_deg, "base roll, starboard down positive, deg");
  cmd->add_option("--pressure", o->pressure_hpa, "air pressure, hPa (0 = no refraction)");
  cmd->add_option("--temperature", o->temperature_c, "air temperature, C");
  cmd->add_option("--humidity", o->humidity, "relative humidity, 0..1");
  cmd->add_option("--wavelength", o->wavelength_um, "effective wavelength, um");
  cmd->add_option("--exposure", o->exposure_s, "exposure, s (default: the sensor file's)");
  cmd->add_option("--count", o->count, "number of frames");
  cmd->add_option("--motion", o->motion,
                  "random (random pointings; in site mode random yaw, pitch/roll within the "
                  "amplitudes) or ship (heading --yaw with its oscillation and turns, pitch and "
                  "roll oscillations about level; writes the INS file ins.jsonl beside the "
                  "frames)");
  cmd->add_option("--interval", o->interval_s, "time between frames, s");
  cmd->add_option("--yaw-amplitude", o->yaw_amplitude_deg, "ship yaw amplitude, deg");
  cmd->add_option("--yaw-period", o->yaw_period_s, "ship yaw period, s");
  cmd->add_option("--pitch-amplitude", o->pitch_amplitude_deg, "ship pitch amplitude, deg");
  cmd->add_option("--pitch-period", o->pitch_period_s, "ship pitch period, s");
  cmd->add_option("--roll-amplitude", o->roll_amplitude_deg, "ship roll amplitude, deg");
  cmd->add_option("--roll-period", o->roll_period_s, "ship roll period, s");
  cmd->add_option("--turn", o->turns,
                  "ship: a smooth turn START_S,DURATION_S,CHANGE_DEG (repeatable; + = to "
                  "starboard)");
  cmd->add_flag("!--no-ins", o->ins, "ship: do not write the INS file ins.jsonl");
  add_ins_options(*cmd, o->ins_options, "ins-", "ship: ", true);
  cmd->add_option("--false-stars", o->false_stars, "star-like false objects per frame");
  cmd->add_flag("--planet", o->planet, "add a planet-bright (V = -2) spot");
  cmd->add_option("--streaks", o->streaks, "satellite streaks per frame");
  cmd->add_option("--cosmic-rays", o->cosmic_rays, "cosmic-ray hits per frame");
  cmd->add_option("--missing-fraction", o->missing_fraction,
                  "probability that a star is not rendered, 0..1");
  cmd->add_option("--bit-depth", o->bit_depth, "8 or 16 (default: the sensor's)");
  cmd->add_option("--seed", o->seed, "random seed (frame i uses seed + i)");
  cmd->add_option("--catalog", o->catalog_path, "star catalog file (default: the state dir's)");
  cmd->add_option("--synthetic-sky", o->synthetic_sky_density,
                  "use a synthetic sky of this many stars per sq deg instead of the catalog");
  cmd->add_flag("!--no-png", o->png, "do not write the quick-look PNG");
  cmd->callback([o] { run_simulate(*o); });
}

}  // namespace startrack::cli
