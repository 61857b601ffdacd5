#include "daemon/config/settings.hpp"

#include <algorithm>
#include <thread>
#include <vector>

#include "adapters/config/dds_security_yaml.hpp"
#include "adapters/config/mounting_yaml.hpp"
#include "adapters/config/sensor_model_yaml.hpp"
#include "adapters/config/yaml_reader.hpp"
#include "adapters/ros2/ros_names.hpp"
#include "core/astro/time_scales.hpp"
#include "core/calib/calibration_file.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "generated/install_paths.hpp"
#include "plugins/registry.hpp"

namespace startrack::daemon {

const char* to_string(LogLevel level) {
  switch (level) {
    case LogLevel::kTrace:
      return "trace";
    case LogLevel::kDebug:
      return "debug";
    case LogLevel::kInfo:
      return "info";
    case LogLevel::kWarn:
      return "warn";
    case LogLevel::kError:
      break;
  }
  return "error";
}

int PipelineSettings::worker_count() const {
  if (workers > 0) return workers;
  const unsigned cores = std::thread::hardware_concurrency();
  return cores == 0 ? 1 : static_cast<int>(std::min(cores, 64U));
}

namespace {

using config::Bounds;
using config::MapReader;

bool valid_sensor_id(const std::string& id) {
  if (id.empty() || id.size() > 32) return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-';
  });
}

std::string list_of(const std::vector<std::string>& names, const char* last_separator = ", ") {
  std::string list;
  for (std::size_t i = 0; i < names.size(); ++i) {
    list += (i == 0 ? "" : i + 1 == names.size() ? last_separator : ", ") + names[i];
  }
  return list;
}

// ---- sensor_model ------------------------------------------------------------------------

SensorModelSettings read_calibration_model(MapReader& sm) {
  const std::filesystem::path file = *sm.existing_file("calibration_file");
  try {
    const calib::CalibrationRecord record = calib::read_calibration_file(file);
    SensorModelSettings out;
    out.model = record.model;
    out.calibration_file = file;
    out.calibration_id = record.id;
    return out;
  } catch (const InputError& e) {
    throw InputError(sm.path_of("calibration_file") + " (from " + sm.where("calibration_file") +
                     ") cannot be used: " + e.what());
  }
}

SensorModelSettings read_sensor_model_section(MapReader& root) {
  if (!root.has("sensor_model")) {
    root.fail_missing("sensor_model",
                      "give sensor_model.calibration_file, or sensor_model.type with width_px, "
                      "height_px and focal_px or fov_deg");
  }
  MapReader sm = root.map("sensor_model");
  if (sm.has("calibration_file")) {
    for (const std::string& key : sm.keys()) {
      if (key != "calibration_file") {
        sm.fail(key,
                "cannot be combined with sensor_model.calibration_file (the calibration holds "
                "the whole model)");
      }
    }
    return read_calibration_model(sm);
  }
  SensorModelSettings out;
  out.model = config::read_sensor_model(sm);
  return out;
}

// ---- the other sections ----------------------------------------------------------------

astro::Site read_site(MapReader& r) {
  r.allow({"lon_deg", "lat_deg", "height_m"});
  double value[3] = {0.0, 0.0, 0.0};
  const char* keys[3] = {"lon_deg", "lat_deg", "height_m"};
  for (int i = 0; i < 3; ++i) {
    const std::optional<double> v = r.real(keys[i]);
    if (!v) {
      if (i == 2) continue;  // height_m defaults to 0
      r.fail_missing(keys[i], "a static site needs lon_deg and lat_deg");
    }
    value[i] = *v;
    // Validated one at a time so that the message names the key.
    double probe[3] = {0.0, 0.0, 0.0};
    probe[i] = value[i];
    astro::make_site_deg(probe[0], probe[1], probe[2],
                         r.path_of(keys[i]) + " in " + r.where(keys[i]));
  }
  return astro::make_site_deg(value[0], value[1], value[2], r.where() + " site");
}

TimeSettings read_time(MapReader& r) {
  r.allow({"dut1_s", "iers_file"});
  TimeSettings t;
  t.dut1_s =
      r.real("dut1_s", Bounds::open(-astro::kMaxAbsDut1_s, astro::kMaxAbsDut1_s), "s", "UT1 - UTC")
          .value_or(t.dut1_s);
  t.iers_file = r.existing_file("iers_file");
  return t;
}

astro::Weather read_weather(MapReader& r) {
  r.allow({"pressure_hpa", "temperature_c", "relative_humidity", "wavelength_um"});
  astro::Weather w;
  const auto field = [&](const char* key, double astro::Weather::*member) {
    if (const std::optional<double> v = r.real(key)) {
      astro::Weather probe;  // the defaults are valid: one value at a time names the key
      probe.*member = *v;
      astro::validate_weather(probe, r.path_of(key) + " in " + r.where(key));
      w.*member = *v;
    }
  };
  field("pressure_hpa", &astro::Weather::pressure_hpa);
  field("temperature_c", &astro::Weather::temperature_c);
  field("relative_humidity", &astro::Weather::relative_humidity);
  field("wavelength_um", &astro::Weather::wavelength_um);
  astro::validate_weather(w, r.where() + " weather");
  return w;
}

PipelineSettings read_pipeline(MapReader& r) {
  r.allow({"workers", "queue_capacity", "max_frame_age_s", "tracking", "stall_timeout_s",
           "stop_timeout_s", "tile_helpers"});
  PipelineSettings s;
  s.workers =
      static_cast<int>(r.integer("workers", 0, 64, "0 = one worker per core").value_or(s.workers));
  s.queue_capacity =
      static_cast<int>(r.integer("queue_capacity", 1, 1024, "frames").value_or(s.queue_capacity));
  s.max_frame_age_s =
      r.real("max_frame_age_s", Bounds::above(0.0, 3600.0), "s").value_or(s.max_frame_age_s);
  s.tracking = r.boolean("tracking").value_or(s.tracking);
  s.stall_timeout_s =
      r.real("stall_timeout_s", Bounds::closed(0.5, 600.0), "s").value_or(s.stall_timeout_s);
  s.stop_timeout_s =
      r.real("stop_timeout_s", Bounds::closed(0.1, 60.0), "s").value_or(s.stop_timeout_s);
  s.tile_helpers = r.boolean("tile_helpers").value_or(s.tile_helpers);
  return s;
}

// solver.*: every key, range and default from core/solve/solver_settings.hpp's table (the
// one `startrack solve` registers its flags from); errors name the key path, file and line.
// Integers by the reader's integer rule (the range in the message), reals by its number rule
// and then the table's range.
SolverSettings read_solver(MapReader& r) {
  std::vector<std::string> keys;
  for (const solve::SolverSettingSpec& spec : solve::solver_setting_specs())
    keys.push_back(spec.key);
  r.allow(keys);
  SolverSettings s;
  for (const solve::SolverSettingSpec& spec : solve::solver_setting_specs()) {
    std::optional<double> value;
    if (spec.integer()) {
      if (const auto n = r.integer(spec.key, static_cast<long long>(spec.lo),
                                   static_cast<long long>(spec.hi), spec.help)) {
        value = static_cast<double>(*n);
      }
    } else {
      value = r.real(spec.key, Bounds::any(), spec.unit);
    }
    if (!value) continue;
    solve::check(spec, *value, r.path_of(spec.key) + " in " + r.where(spec.key));
    spec.set(s, *value);
  }
  return s;
}

CalibrationSettings read_calibration(MapReader& r, const std::filesystem::path& state_dir) {
  r.allow({"dir", "max_frames", "max_duration_s", "min_frames", "holdout_every",
           "accept_max_rms_out_of_sample_arcsec", "accept_max_rms_ratio",
           "accept_max_installation_change_arcsec", "max_requests_per_minute",
           "allow_request_overrides", "max_collection_s"});
  CalibrationSettings s;
  s.dir = r.path("dir").value_or(state_dir / "calibrations");
  const auto integer = [&](const char* key, int& out, int lo, int hi, const char* note = "") {
    out = static_cast<int>(r.integer(key, lo, hi, note).value_or(out));
  };
  integer("max_frames", s.max_frames, 1, 100000);
  s.max_duration_s =
      r.real("max_duration_s", Bounds::above(0.0, 86400.0), "s").value_or(s.max_duration_s);
  integer("min_frames", s.min_frames, 1, 100000);
  integer("holdout_every", s.holdout_every, 2, 1000, "every k-th frame held out");
  s.accept_max_rms_out_of_sample_arcsec =
      r.real("accept_max_rms_out_of_sample_arcsec", Bounds::above(0.0, 3600.0), "arcsec")
          .value_or(s.accept_max_rms_out_of_sample_arcsec);
  s.accept_max_rms_ratio = r.real("accept_max_rms_ratio", Bounds::above(0.0, 100.0), "")
                               .value_or(s.accept_max_rms_ratio);
  s.accept_max_installation_change_arcsec =
      r.real("accept_max_installation_change_arcsec", Bounds::above(0.0, 648000.0), "arcsec")
          .value_or(s.accept_max_installation_change_arcsec);
  integer("max_requests_per_minute", s.max_requests_per_minute, 1, 600);
  s.allow_request_overrides =
      r.boolean("allow_request_overrides").value_or(s.allow_request_overrides);
  s.max_collection_s =
      r.real("max_collection_s", Bounds::above(0.0, 86400.0), "s").value_or(s.max_collection_s);
  const bool min_given = r.has("min_frames");
  if (s.min_frames < s.holdout_every) {
    r.fail(min_given ? "min_frames" : "holdout_every",
           "must satisfy calibration.min_frames (" + std::to_string(s.min_frames) +
               ") >= calibration.holdout_every (" + std::to_string(s.holdout_every) +
               "): at least one collected frame is held out for validation");
  }
  if (s.min_frames > s.max_frames) {
    r.fail(min_given ? "min_frames" : "max_frames",
           "must satisfy calibration.min_frames (" + std::to_string(s.min_frames) +
               ") <= calibration.max_frames (" + std::to_string(s.max_frames) + ")");
  }
  return s;
}

// dds.security (the six files) or dds.security_file (a file of them); neither = unsecured.
std::optional<dds::SecurityFiles> read_dds_security(MapReader& dds) {
  const bool inline_given = dds.has("security") && !dds.node("security").IsNull();
  if (inline_given && dds.has("security_file")) {
    dds.fail("security_file",
             "cannot be combined with dds.security: give the identity's files in one place");
  }
  if (inline_given) {
    MapReader security = dds.map("security");
    return config::read_security_files(security);
  }
  if (const std::optional<std::filesystem::path> file = dds.existing_file("security_file")) {
    try {
      return config::load_security_file(*file);
    } catch (const InputError& e) {
      throw InputError(dds.path_of("security_file") + " (from " + dds.where("security_file") +
                       ") cannot be used: " + e.what());
    }
  }
  return std::nullopt;
}

// ros2: the switch, the namespace and the frame id, checked by ROS 2's own name rules.
Ros2Settings read_ros2(MapReader& r) {
  r.allow({"enabled", "namespace", "frame_id"});
  Ros2Settings s;
  s.enabled = r.boolean("enabled").value_or(s.enabled);
  if (const auto ns = r.text("namespace")) {
    if (const std::string problem = ros2::namespace_problem(*ns); !problem.empty()) {
      r.fail("namespace",
             "is not a ROS 2 namespace: " + problem + " (e.g. /startrack or /ship/startrack)");
    }
    const std::string imu = ros2::qualified_name(*ns, "imu");
    if (const std::string problem = ros2::topic_name_problem(imu); !problem.empty()) {
      r.fail("namespace", "gives the topic " + imu + ", not a ROS 2 topic name: " + problem);
    }
    s.ns = *ns;
  }
  if (const auto id = r.text("frame_id")) {
    if (const std::string problem = ros2::frame_id_problem(*id); !problem.empty()) {
      r.fail("frame_id", "is not a tf2 frame id: " + problem + " (e.g. startrack_base)");
    }
    s.frame_id = *id;
  }
  return s;
}

// source: the type, one of the plugin registry's names, and its section, handed to the
// plugin untouched (the sections of the other types are allowed and not read).
SourceSettings read_source(MapReader& root) {
  const std::vector<std::string>& types = plugins::source_types();
  if (!root.has("source")) {
    root.fail_missing("source",
                      "give source.type (" + list_of(types, " or ") + ") and its section");
  }
  MapReader r = root.map("source");
  std::vector<std::string> allowed = {"type"};
  allowed.insert(allowed.end(), types.begin(), types.end());
  r.allow(allowed);
  const std::optional<std::size_t> type = r.choice("type", types);
  if (!type) r.fail_missing("type", "the frame source to use: " + list_of(types, " or "));
  SourceSettings s;
  s.type = types[*type];
  s.key_path = r.path_of(s.type);
  const YAML::Node section = r.node(s.type);
  if (!section.IsDefined()) {
    r.fail_missing(s.type, "the section of the chosen source type is required (it may be {})");
  }
  if (section.IsNull()) {
    s.section = YAML::Node(YAML::NodeType::Map);
  } else if (!section.IsMap()) {
    r.fail(s.type, "must be a map of the " + s.type + " source's settings");
  } else {
    s.section = section;
  }
  return s;
}

// pixel_correction: the dark and flat files (existing; their contents are checked when the
// daemon reads them, adapters/fits/calibration_frame_io.hpp) and the fixed-pattern map.
// `map_name`: the fixed-pattern map's default file in the state directory (one per head).
PixelCorrectionSettings read_pixel_correction(MapReader& r, const std::filesystem::path& state_dir,
                                              const std::string& map_name = "fixed_pattern.stfpm") {
  r.allow({"dark_frame", "flat_frame", "fixed_pattern"});
  PixelCorrectionSettings s;
  s.dark_frame = r.existing_file("dark_frame");
  s.flat_frame = r.existing_file("flat_frame");
  MapReader f = r.map("fixed_pattern");
  f.allow({"learn", "file", "learn_every_frames", "min_motion_px", "time_constant_frames",
           "threshold_sigma", "min_excess_adu", "save_period_s"});
  FixedPatternSettings& p = s.fixed_pattern;
  p.learn = f.boolean("learn").value_or(p.learn);
  p.file = f.path("file").value_or(state_dir / map_name);
  p.learn_every_frames =
      static_cast<int>(f.integer("learn_every_frames", 1, 100000).value_or(p.learn_every_frames));
  p.min_motion_px =
      f.real("min_motion_px", Bounds::closed(0.0, 1000.0), "px").value_or(p.min_motion_px);
  p.time_constant_frames = static_cast<int>(
      f.integer("time_constant_frames", 2, 100000, "fed frames").value_or(p.time_constant_frames));
  p.threshold_sigma =
      f.real("threshold_sigma", Bounds::above(0.0, 100.0), "sigma").value_or(p.threshold_sigma);
  p.min_excess_adu =
      f.real("min_excess_adu", Bounds::closed(0.0, 1e6), "ADU").value_or(p.min_excess_adu);
  p.save_period_s =
      f.real("save_period_s", Bounds::closed(1.0, 86400.0), "s").value_or(p.save_period_s);
  return s;
}

// ---- heads --------------------------------------------------------------------------------

bool valid_head_id(const std::string& id) {
  return id.size() <= 16 && valid_sensor_id(id);
}

// The camera an aravis head names ("address 10.0.0.5", "serial ABC"), "" for other sources.
std::string camera_of(const SourceSettings& source) {
  if (source.type != "aravis" || !source.section.IsMap()) return "";
  for (const char* key : {"address", "device_id", "serial"}) {
    const YAML::Node v = source.section[key];
    if (v && v.IsScalar()) return std::string(key) + " " + v.as<std::string>();
  }
  return "";
}

// heads: a list of {id, source, sensor_model, mounting, pixel_correction}; ids unique, no camera
// twice.
std::vector<HeadSettings> read_heads(MapReader& root, const std::filesystem::path& state_dir) {
  const YAML::Node list = root.node("heads");
  if (!list.IsSequence() || list.size() == 0) {
    root.fail("heads",
              "must be a list of one or more heads ({id, source, sensor_model, mounting})");
  }
  for (const char* key : {"source", "sensor_model", "mounting", "pixel_correction"}) {
    if (root.has(key)) {
      root.fail(key, "cannot be combined with heads: give each head its own " + std::string(key));
    }
  }
  std::vector<HeadSettings> heads;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = "heads[" + std::to_string(i) + "]";
    if (!list[i].IsMap()) {
      throw InputError(path + " (from " + root.where("heads") +
                       ") must be a map {id, source, sensor_model, mounting}");
    }
    MapReader h(list[i], path, root.origin());
    h.allow({"id", "source", "sensor_model", "mounting", "pixel_correction"});
    HeadSettings head;
    head.key_path = path;
    const std::optional<std::string> id = h.text("id");
    if (!id) h.fail_missing("id", "every head needs an id (e.g. zenith, port)");
    if (!valid_head_id(*id))
      h.fail("id", "must be 1 to 16 characters of A-Z, a-z, 0-9, '_' and '-'");
    for (const HeadSettings& other : heads) {
      if (other.id == *id)
        h.fail("id", "is also the id of " + other.key_path + ": ids must differ");
    }
    head.id = *id;
    head.sensor_model = read_sensor_model_section(h);
    head.source = read_source(h);
    if (h.has("mounting") && !h.node("mounting").IsNull()) {
      MapReader m = h.map("mounting");
      head.base_from_head = config::read_mounting(m);
    }
    {
      // The camera's own dark, flat and fixed-pattern map (its file named by the head).
      MapReader pixel_correction = h.map("pixel_correction");
      head.pixel_correction =
          read_pixel_correction(pixel_correction, state_dir, "fixed_pattern_" + head.id + ".stfpm");
      for (const HeadSettings& other : heads) {
        if (head.pixel_correction.fixed_pattern.learn &&
            other.pixel_correction.fixed_pattern.learn &&
            head.pixel_correction.fixed_pattern.file == other.pixel_correction.fixed_pattern.file)
          h.fail("pixel_correction", "learns its fixed-pattern map into the file (" +
                                         head.pixel_correction.fixed_pattern.file.string() +
                                         ") of " + other.key_path + ": each camera needs its own");
      }
    }
    const std::string camera = camera_of(head.source);
    for (const HeadSettings& other : heads) {
      if (!camera.empty() && camera == camera_of(other.source)) {
        h.fail("source", "names the camera (" + camera + ") of " + other.key_path + " (head '" +
                             other.id + "'): each head needs its own camera");
      }
    }
    heads.push_back(std::move(head));
  }
  return heads;
}

FusionSettings read_fusion(MapReader& r) {
  r.allow({"max_age_s", "min_stars", "base_rate_sigma_arcsec_s"});
  FusionSettings f;
  f.max_age_s = r.real("max_age_s", Bounds::above(0.0, 10.0), "s").value_or(f.max_age_s);
  f.min_stars = static_cast<int>(r.integer("min_stars", 2, 1000, "stars").value_or(f.min_stars));
  if (const auto sigma = r.real("base_rate_sigma_arcsec_s", Bounds::above(0.0, 3600.0), "arcsec/s"))
    f.base_rate_sigma_rad_s = arcsec_to_rad(*sigma);
  return f;
}

}  // namespace

Settings parse_settings(const YAML::Node& root, const std::string& source_name,
                        const std::filesystem::path& config_dir,
                        const std::optional<std::filesystem::path>& state_dir_override) {
  if (!root.IsDefined() || root.IsNull()) {
    throw InputError(source_name +
                     ": the configuration is empty (source and sensor_model are "
                     "required)");
  }
  MapReader r(root, "", config::Origin{source_name, config_dir});
  // clang-format off
  r.allow({"sensor_id", "log_level", "log_target", "state_dir", "catalog", "database", "dds",
           "sensor_model", "site", "position", "time", "weather", "pipeline", "solver",
           "calibration", "health", "systemd", "ros2", "source",
           "base_attitude", "pixel_correction", "mounting", "heads", "fusion"});
  // clang-format on
  Settings s;
  s.source_name = source_name;
  s.config_dir = config_dir;
  if (const auto id = r.text("sensor_id")) {
    if (!valid_sensor_id(*id)) {
      r.fail("sensor_id", "must be 1 to 32 characters of A-Z, a-z, 0-9, '_' and '-'");
    }
    s.sensor_id = *id;
  }
  s.log_level = r.enumeration<LogLevel>("log_level", {{"trace", LogLevel::kTrace},
                                                      {"debug", LogLevel::kDebug},
                                                      {"info", LogLevel::kInfo},
                                                      {"warn", LogLevel::kWarn},
                                                      {"error", LogLevel::kError}})
                    .value_or(s.log_level);
  s.log_target = r.enumeration<LogTarget>("log_target", {{"auto", LogTarget::kAuto},
                                                         {"journal", LogTarget::kJournal},
                                                         {"stderr", LogTarget::kStderr}})
                     .value_or(s.log_target);
  s.state_dir = r.path("state_dir").value_or(install_paths::kStateDir);
  if (state_dir_override) {
    if (state_dir_override->empty()) throw InputError("the state directory override is empty");
    s.state_dir = std::filesystem::absolute(*state_dir_override).lexically_normal();
  }
  s.catalog = r.path("catalog").value_or(s.state_dir / install_paths::kCatalogFileName);
  s.database = r.path("database").value_or(s.state_dir / install_paths::kDatabaseFileName);
  {
    MapReader dds = r.map("dds");
    dds.allow({"domain_id", "security", "security_file"});
    s.dds.domain_id = static_cast<int>(dds.integer("domain_id", 0, 230).value_or(s.dds.domain_id));
    s.dds.security = read_dds_security(dds);
  }
  if (r.has("heads")) {
    s.heads = read_heads(r, s.state_dir);
    s.sensor_model = s.heads.front().sensor_model;
    s.source = s.heads.front().source;
    s.base_from_head = s.heads.front().base_from_head;
    s.pixel_correction = s.heads.front().pixel_correction;
  } else {
    s.sensor_model = read_sensor_model_section(r);
  }
  if (s.heads.empty() && r.has("mounting") && !r.node("mounting").IsNull()) {
    MapReader mounting = r.map("mounting");
    s.base_from_head = config::read_mounting(mounting);
  }
  {
    MapReader fusion = r.map("fusion");
    s.fusion = read_fusion(fusion);
  }
  if (r.has("site") && !r.node("site").IsNull()) {
    MapReader site = r.map("site");
    s.site = read_site(site);
  }
  {
    MapReader position = r.map("position");
    position.allow({"from_dds", "max_age_s", "max_future_s"});
    s.position.from_dds = position.boolean("from_dds").value_or(s.position.from_dds);
    s.position.max_age_s = position.real("max_age_s", Bounds::closed(0.1, 86400.0), "s")
                               .value_or(s.position.max_age_s);
    s.position.max_future_s = position.real("max_future_s", Bounds::closed(0.0, 3600.0), "s")
                                  .value_or(s.position.max_future_s);
  }
  {
    MapReader base = r.map("base_attitude");
    base.allow({"from_dds", "base_id", "source", "max_age_s", "max_gap_s", "max_hold_s",
                "max_future_s", "max_span_s", "max_samples", "wait_s",
                "calibration_half_window_s"});
    BaseAttitudeSettings& b = s.base_attitude;
    b.from_dds = base.boolean("from_dds").value_or(b.from_dds);
    if (const auto id = base.text("base_id")) {
      if (!valid_sensor_id(*id))
        base.fail("base_id", "must be 1 to 32 characters of A-Z, a-z, 0-9, '_' and '-'");
      b.base_id = *id;
    }
    if (const auto source = base.text("source")) {
      if (source->size() > 31) base.fail("source", "must be at most 31 characters");
      b.source = *source;
    }
    b.max_age_s = base.real("max_age_s", Bounds::closed(0.001, 3600.0), "s").value_or(b.max_age_s);
    b.max_gap_s = base.real("max_gap_s", Bounds::closed(0.001, 60.0), "s").value_or(b.max_gap_s);
    b.max_hold_s = base.real("max_hold_s", Bounds::closed(0.001, 60.0), "s").value_or(b.max_hold_s);
    b.max_future_s =
        base.real("max_future_s", Bounds::closed(0.001, 3600.0), "s").value_or(b.max_future_s);
    b.max_span_s = base.real("max_span_s", Bounds::closed(1.0, 3600.0), "s").value_or(b.max_span_s);
    b.max_samples =
        static_cast<int>(base.integer("max_samples", 16, 1'000'000).value_or(b.max_samples));
    b.wait_s = base.real("wait_s", Bounds::closed(0.0, 2.0), "s").value_or(b.wait_s);
    b.calibration_half_window_s =
        base.real("calibration_half_window_s", Bounds::closed(0.0, 5.0), "s")
            .value_or(b.calibration_half_window_s);
  }
  if (r.has("time")) {
    MapReader time = r.map("time");
    s.time = read_time(time);
  }
  if (r.has("weather")) {
    MapReader weather = r.map("weather");
    s.weather = read_weather(weather);
  }
  {
    MapReader pipeline = r.map("pipeline");
    s.pipeline = read_pipeline(pipeline);
  }
  {
    MapReader solver = r.map("solver");
    s.solver = read_solver(solver);
  }
  {
    MapReader calibration = r.map("calibration");
    s.calibration = read_calibration(calibration, s.state_dir);
  }
  {
    MapReader health = r.map("health");
    health.allow({"period_s"});
    s.health.period_s =
        health.real("period_s", Bounds::closed(0.1, 60.0), "s").value_or(s.health.period_s);
  }
  {
    MapReader systemd = r.map("systemd");
    systemd.allow({"watchdog"});
    s.systemd.watchdog = systemd.boolean("watchdog").value_or(s.systemd.watchdog);
  }
  {
    MapReader ros2 = r.map("ros2");
    s.ros2 = read_ros2(ros2);
  }
  if (s.heads.empty()) {
    {
      MapReader pixel_correction = r.map("pixel_correction");
      s.pixel_correction = read_pixel_correction(pixel_correction, s.state_dir);
    }
    s.source = read_source(r);
    // Built from copies (no default-constructed sensor model: gcc 12 warns on its inlined
    // initializer list here, -Wdangling-pointer, a false positive).
    s.heads.push_back(
        HeadSettings{"", "", s.source, s.sensor_model, s.base_from_head, s.pixel_correction});
  }
  return s;
}

Settings load_settings(const std::filesystem::path& file,
                       const std::optional<std::filesystem::path>& state_dir_override) {
  const YAML::Node root = config::load_yaml_file(file);
  const std::filesystem::path absolute = std::filesystem::absolute(file).lexically_normal();
  return parse_settings(root, file.string(), absolute.parent_path(), state_dir_override);
}

}  // namespace startrack::daemon
