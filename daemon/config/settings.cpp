#include "daemon/config/settings.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <iomanip>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include "core/astro/time_scales.hpp"
#include "core/calib/calibration_file.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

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

std::string format_number(double value) {
  std::ostringstream out;
  out << std::setprecision(12) << value;
  return out.str();
}

std::string join_key(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string list_of(const std::vector<std::string>& names) {
  std::string list;
  for (const auto& name : names) list += (list.empty() ? "" : ", ") + name;
  return list;
}

// Reads typed values out of the document; every failure names the key path, the value as
// written, the file and its line, and what is allowed.
class Reader {
 public:
  Reader(std::string source, std::filesystem::path config_dir)
      : source_(std::move(source)), config_dir_(std::move(config_dir)) {}

  // "<file> line N" for a node that came from the text.
  std::string where(const YAML::Node& node) const {
    const YAML::Mark mark = node.Mark();
    if (mark.is_null() || mark.line < 0) return source_;
    return source_ + " line " + std::to_string(mark.line + 1);
  }

  static std::string shown(const YAML::Node& node) {
    if (!node || node.IsNull()) return "(empty)";
    if (node.IsMap()) return "(a map)";
    if (node.IsSequence()) return "(a list)";
    return "'" + node.Scalar() + "'";
  }

  [[noreturn]] void fail(const std::string& path, const YAML::Node& node,
                         const std::string& problem) const {
    throw_bad_value(path, shown(node), where(node), problem);
  }

  [[noreturn]] void fail_missing(const std::string& path, const YAML::Node& parent,
                                 const std::string& problem) const {
    throw InputError(path + " (in " + where(parent) + ") is missing: " + problem);
  }

  // `node` at `path` must be a map whose keys are all in `allowed`, each once.
  void only_keys(const YAML::Node& node, const std::string& path,
                 const std::vector<std::string>& allowed) const {
    const std::string shown_path = path.empty() ? "the top level" : path;
    if (!node.IsMap()) fail(shown_path, node, "must be a map of keys (" + list_of(allowed) + ")");
    std::set<std::string> seen;
    for (const auto& item : node) {
      if (!item.first.IsScalar()) fail(shown_path, item.first, "has a key that is not a name");
      const std::string key = item.first.Scalar();
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        throw_bad_value("key", "'" + join_key(path, key) + "'", where(item.first),
                        "is not known (allowed in " + shown_path + ": " + list_of(allowed) + ")");
      }
      if (!seen.insert(key).second) {
        throw_bad_value("key", "'" + join_key(path, key) + "'", where(item.first), "appears twice");
      }
    }
  }

  double real(const YAML::Node& node, const std::string& path) const {
    double value = 0.0;
    if (!node.IsScalar() || !YAML::convert<double>::decode(node, value) || !std::isfinite(value)) {
      fail(path, node, "must be a finite number");
    }
    return value;
  }

  // A number in [lo, hi] (open at an end where the flag says so).
  double real_in(const YAML::Node& node, const std::string& path, double lo, double hi,
                 const std::string& unit, bool lo_open = false, bool hi_open = false,
                 const std::string& note = "") const {
    const double value = real(node, path);
    if ((lo_open ? !(value > lo) : !(value >= lo)) || (hi_open ? !(value < hi) : !(value <= hi))) {
      std::string problem = std::string("is outside ") + (lo_open ? "(" : "[") + format_number(lo) +
                            ", " + format_number(hi) + (hi_open ? ")" : "]");
      if (!unit.empty()) problem += " " + unit;
      if (!note.empty()) problem += " (" + note + ")";
      fail(path, node, problem);
    }
    return value;
  }

  long long integer_in(const YAML::Node& node, const std::string& path, long long lo, long long hi,
                       const std::string& note = "") const {
    long long value = 0;
    if (!node.IsScalar() || !YAML::convert<long long>::decode(node, value)) {
      fail(path, node, "must be an integer");
    }
    if (value < lo || value > hi) {
      fail(path, node,
           "is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]" +
               (note.empty() ? "" : " (" + note + ")"));
    }
    return value;
  }

  int int_in(const YAML::Node& node, const std::string& path, int lo, int hi,
             const std::string& note = "") const {
    return static_cast<int>(integer_in(node, path, lo, hi, note));
  }

  bool boolean(const YAML::Node& node, const std::string& path) const {
    bool value = false;
    if (!node.IsScalar() || !YAML::convert<bool>::decode(node, value)) {
      fail(path, node, "must be true or false");
    }
    return value;
  }

  std::string text(const YAML::Node& node, const std::string& path) const {
    if (!node.IsScalar()) fail(path, node, "must be a text value");
    return node.Scalar();
  }

  std::string one_of(const YAML::Node& node, const std::string& path,
                     const std::vector<std::string>& allowed) const {
    const std::string value = text(node, path);
    if (std::find(allowed.begin(), allowed.end(), value) == allowed.end()) {
      fail(path, node, "is not one of " + list_of(allowed));
    }
    return value;
  }

  // A path; relative ones resolve against the configuration file's folder.
  std::filesystem::path path(const YAML::Node& node, const std::string& key_path) const {
    const std::string value = text(node, key_path);
    if (value.empty()) fail(key_path, node, "must not be empty (a file or folder path)");
    return resolve(value);
  }

  std::filesystem::path resolve(const std::filesystem::path& value) const {
    if (value.is_absolute()) return value.lexically_normal();
    return (config_dir_ / value).lexically_normal();
  }

  // An existing regular file.
  std::filesystem::path existing_file(const YAML::Node& node, const std::string& key_path) const {
    const std::filesystem::path file = path(node, key_path);
    std::error_code error;
    if (!std::filesystem::is_regular_file(file, error)) {
      fail(key_path, node, "is not a readable file (looked for " + file.string() + ")");
    }
    return file;
  }

  const std::string& source() const { return source_; }

 private:
  std::string source_;
  std::filesystem::path config_dir_;
};

// Applies `read(node)` when `key` is present in `map`.
template <typename Read>
void optional_key(const YAML::Node& map, const std::string& key, Read&& read) {
  const YAML::Node node = map[key];
  if (node.IsDefined()) read(node);
}

bool valid_sensor_id(const std::string& id) {
  if (id.empty() || id.size() > 32) return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-';
  });
}

// ---- sensor_model ------------------------------------------------------------------------

SensorModelSettings read_calibration_model(const Reader& r, const YAML::Node& node) {
  const std::string key = "sensor_model.calibration_file";
  const std::filesystem::path file = r.existing_file(node, key);
  try {
    const calib::CalibrationRecord record = calib::read_calibration_file(file);
    SensorModelSettings out;
    out.model = record.model;
    out.calibration_file = file;
    out.calibration_id = record.id;
    return out;
  } catch (const InputError& e) {
    throw InputError(key + " (from " + r.where(node) + ") cannot be used: " + e.what());
  }
}

// The index of a parameter named `name` in `names`, or -1.
int index_of(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

SensorModelSettings read_typed_model(const Reader& r, const YAML::Node& sm) {
  const std::string p = "sensor_model";
  const YAML::Node type_node = sm["type"];
  if (!type_node.IsDefined()) {
    r.fail_missing(p + ".type", sm,
                   "give either sensor_model.calibration_file or sensor_model.type "
                   "(physical, poly14 or affine6) with its geometry");
  }
  const std::string type_name = r.one_of(type_node, p + ".type", {"physical", "poly14", "affine6"});
  const calib::SensorModelType type =
      calib::sensor_model_type_from_string(type_name, r.where(type_node));

  calib::NominalGeometry geometry;
  for (const char* key : {"width_px", "height_px"}) {
    const YAML::Node node = sm[key];
    if (!node.IsDefined()) r.fail_missing(p + "." + key, sm, "detector size in pixels, required");
    (std::string(key) == "width_px" ? geometry.width_px : geometry.height_px) =
        r.int_in(node, p + "." + key, 1, 100000);
  }
  const YAML::Node focal = sm["focal_px"];
  const YAML::Node fov = sm["fov_deg"];
  if (focal.IsDefined() && fov.IsDefined()) {
    r.fail(p + ".fov_deg", fov, "and sensor_model.focal_px are both given: give one");
  }
  if (focal.IsDefined()) {
    geometry.focal_length_px = r.real_in(focal, p + ".focal_px", 0.0, 1e7, "px", /*lo_open=*/true);
  } else if (fov.IsDefined()) {
    const double fov_deg =
        r.real_in(fov, p + ".fov_deg", 0.0, 120.0, "deg", true, true, "across the width");
    geometry.focal_length_px = 0.5 * geometry.width_px / std::tan(0.5 * deg_to_rad(fov_deg));
  } else {
    r.fail_missing(p + ".focal_px", sm,
                   "give the nominal focal length in pixels, or sensor_model.fov_deg across "
                   "the detector width");
  }

  const std::vector<std::string> names = calib::param_names(type);
  const calib::SensorModel nominal = calib::SensorModel::nominal(type, geometry);
  std::vector<double> params(nominal.params().begin(), nominal.params().end());
  std::vector<bool> given(names.size(), false);

  // params: by the model's names; an angle *_rad may be given in arcsec as *_arcsec.
  std::vector<std::string> allowed = names;
  for (const auto& name : names) {
    if (name.ends_with("_rad")) allowed.push_back(name.substr(0, name.size() - 4) + "_arcsec");
  }
  optional_key(sm, "params", [&](const YAML::Node& node) {
    if (node.IsNull()) return;
    if (!node.IsMap()) {
      r.fail(p + ".params", node, "must be a map of parameter names to values");
    }
    std::set<std::string> seen;
    for (const auto& item : node) {
      const std::string name = item.first.IsScalar() ? item.first.Scalar() : "";
      const std::string key = p + ".params." + name;
      int index = index_of(names, name);
      bool arcsec = false;
      if (index < 0 && name.ends_with("_arcsec")) {
        index = index_of(names, name.substr(0, name.size() - 7) + "_rad");
        arcsec = index >= 0;
      }
      if (index < 0) {
        throw_bad_value(p + ".params key", "'" + name + "'", r.where(item.first),
                        "is not a parameter of the " + type_name +
                            " model (its parameters: " + list_of(allowed) + ")");
      }
      const std::string canonical = names[static_cast<std::size_t>(index)];
      if (!seen.insert(canonical).second) {
        throw_bad_value(p + ".params key", "'" + name + "'", r.where(item.first),
                        "is given twice (" + canonical + " and its _arcsec form are the same)");
      }
      const double value = r.real(item.second, key);
      params[static_cast<std::size_t>(index)] = arcsec ? arcsec_to_rad(value) : value;
      given[static_cast<std::size_t>(index)] = true;
    }
  });

  // The boresight pixel (principal point): the physical model's cx_px, cy_px; for the
  // normalised models the tangent-plane offsets (affine6 c, f; poly14 a2, b2) that map it to
  // the boresight, given the other parameters.
  const YAML::Node cx = sm["cx_px"];
  const YAML::Node cy = sm["cy_px"];
  if (cx.IsDefined() || cy.IsDefined()) {
    const double cx_px = cx.IsDefined() ? r.real_in(cx, p + ".cx_px", -0.5, geometry.width_px - 0.5,
                                                    "px", false, true)
                                        : geometry.centre_x_px();
    const double cy_px = cy.IsDefined() ? r.real_in(cy, p + ".cy_px", -0.5,
                                                    geometry.height_px - 0.5, "px", false, true)
                                        : geometry.centre_y_px();
    const char* offset_x = type == calib::SensorModelType::kPhysical  ? "cx_px"
                           : type == calib::SensorModelType::kAffine6 ? "c"
                                                                      : "a2";
    const char* offset_y = type == calib::SensorModelType::kPhysical  ? "cy_px"
                           : type == calib::SensorModelType::kAffine6 ? "f"
                                                                      : "b2";
    const auto ix = static_cast<std::size_t>(index_of(names, offset_x));
    const auto iy = static_cast<std::size_t>(index_of(names, offset_y));
    if (given[ix] || given[iy]) {
      const YAML::Node& shown_node = cx.IsDefined() ? cx : cy;
      r.fail(p + (cx.IsDefined() ? ".cx_px" : ".cy_px"), shown_node,
             std::string("conflicts with sensor_model.params.") +
                 (given[ix] ? offset_x : offset_y) + ": give the principal point one way");
    }
    if (type == calib::SensorModelType::kPhysical) {
      params[ix] = cx_px;
      params[iy] = cy_px;
    } else {
      params[ix] = 0.0;
      params[iy] = 0.0;
      const calib::SensorModel without_offset(type, geometry, params, r.where(sm));
      const auto tangent = without_offset.pixel_to_tangent({cx_px, cy_px});
      if (!tangent) r.fail(p + ".cx_px", cx.IsDefined() ? cx : cy, "has no image in this model");
      params[ix] = -tangent->mu;
      params[iy] = -tangent->nu;
    }
  }

  SensorModelSettings out;
  try {
    out.model = calib::SensorModel(type, geometry, params, r.where(sm) + " sensor_model");
  } catch (const InputError& e) {
    throw InputError(std::string("sensor_model (from ") + r.where(sm) +
                     ") is not usable: " + e.what());
  }
  return out;
}

SensorModelSettings read_sensor_model(const Reader& r, const YAML::Node& root) {
  const std::string p = "sensor_model";
  const YAML::Node sm = root[p];
  if (!sm.IsDefined()) {
    r.fail_missing(p, root,
                   "give sensor_model.calibration_file, or sensor_model.type with width_px, "
                   "height_px and focal_px or fov_deg");
  }
  r.only_keys(sm, p,
              {"calibration_file", "type", "width_px", "height_px", "focal_px", "fov_deg", "cx_px",
               "cy_px", "params"});
  if (const YAML::Node file = sm["calibration_file"]; file.IsDefined()) {
    for (const auto& item : sm) {
      if (item.first.Scalar() != "calibration_file") {
        throw_bad_value("key", "'" + p + "." + item.first.Scalar() + "'", r.where(item.first),
                        "cannot be combined with sensor_model.calibration_file (the calibration "
                        "holds the whole model)");
      }
    }
    return read_calibration_model(r, file);
  }
  return read_typed_model(r, sm);
}

// ---- the other sections ----------------------------------------------------------------

astro::Site read_site(const Reader& r, const YAML::Node& node) {
  const std::string p = "site";
  r.only_keys(node, p, {"lon_deg", "lat_deg", "height_m"});
  double value[3] = {0.0, 0.0, 0.0};
  const char* keys[3] = {"lon_deg", "lat_deg", "height_m"};
  for (int i = 0; i < 3; ++i) {
    const YAML::Node v = node[keys[i]];
    if (!v.IsDefined()) {
      if (i == 2) continue;  // height_m defaults to 0
      r.fail_missing(p + "." + keys[i], node, "a static site needs lon_deg and lat_deg");
    }
    value[i] = r.real(v, p + "." + keys[i]);
    // Validated one at a time so that the message names the key.
    double probe[3] = {0.0, 0.0, 0.0};
    probe[i] = value[i];
    astro::make_site_deg(probe[0], probe[1], probe[2], p + "." + keys[i] + " in " + r.where(v));
  }
  return astro::make_site_deg(value[0], value[1], value[2], r.where(node) + " site");
}

TimeSettings read_time(const Reader& r, const YAML::Node& node) {
  r.only_keys(node, "time", {"dut1_s", "iers_file"});
  TimeSettings t;
  optional_key(node, "dut1_s", [&](const YAML::Node& v) {
    t.dut1_s = r.real_in(v, "time.dut1_s", -astro::kMaxAbsDut1_s, astro::kMaxAbsDut1_s, "s", true,
                         true, "UT1 - UTC");
  });
  optional_key(node, "iers_file",
               [&](const YAML::Node& v) { t.iers_file = r.existing_file(v, "time.iers_file"); });
  return t;
}

astro::Weather read_weather(const Reader& r, const YAML::Node& node) {
  r.only_keys(node, "weather",
              {"pressure_hpa", "temperature_c", "relative_humidity", "wavelength_um"});
  astro::Weather w;
  const auto field = [&](const char* key, double astro::Weather::*member) {
    optional_key(node, key, [&](const YAML::Node& v) {
      const std::string path = std::string("weather.") + key;
      astro::Weather probe;  // the defaults are valid: one value at a time names the key
      probe.*member = r.real(v, path);
      astro::validate_weather(probe, path + " in " + r.where(v));
      w.*member = probe.*member;
    });
  };
  field("pressure_hpa", &astro::Weather::pressure_hpa);
  field("temperature_c", &astro::Weather::temperature_c);
  field("relative_humidity", &astro::Weather::relative_humidity);
  field("wavelength_um", &astro::Weather::wavelength_um);
  astro::validate_weather(w, r.where(node) + " weather");
  return w;
}

PipelineSettings read_pipeline(const Reader& r, const YAML::Node& node) {
  const std::string p = "pipeline.";
  r.only_keys(node, "pipeline", {"workers", "queue_capacity", "max_frame_age_s", "tracking"});
  PipelineSettings s;
  optional_key(node, "workers", [&](const YAML::Node& v) {
    s.workers = r.int_in(v, p + "workers", 0, 64, "0 = one worker per core");
  });
  optional_key(node, "queue_capacity", [&](const YAML::Node& v) {
    s.queue_capacity = r.int_in(v, p + "queue_capacity", 1, 1024, "frames");
  });
  optional_key(node, "max_frame_age_s", [&](const YAML::Node& v) {
    s.max_frame_age_s = r.real_in(v, p + "max_frame_age_s", 0.0, 3600.0, "s", true);
  });
  optional_key(node, "tracking",
               [&](const YAML::Node& v) { s.tracking = r.boolean(v, p + "tracking"); });
  return s;
}

// solver.*: every key, range and default from core/solve/solver_settings.hpp's table (the
// one `startrack solve` registers its flags from); errors name the key path, file and line.
SolverSettings read_solver(const Reader& r, const YAML::Node& node) {
  std::vector<std::string> keys;
  for (const solve::SolverSettingSpec& spec : solve::solver_setting_specs())
    keys.push_back(spec.key);
  r.only_keys(node, "solver", keys);
  SolverSettings s;
  for (const auto& item : node) {
    const solve::SolverSettingSpec& spec = *solve::find_solver_setting(item.first.Scalar());
    const std::string path = std::string("solver.") + spec.key;
    const double value = r.real(item.second, path);
    solve::check(spec, value, path + " in " + r.where(item.second));
    spec.set(s, value);
  }
  return s;
}

CalibrationSettings read_calibration(const Reader& r, const YAML::Node& node,
                                     const std::filesystem::path& state_dir) {
  const std::string p = "calibration.";
  CalibrationSettings s;
  s.dir = state_dir / "calibrations";
  if (!node.IsDefined()) return s;
  r.only_keys(node, "calibration",
              {"dir", "max_frames", "max_duration_s", "min_frames", "holdout_every",
               "accept_max_rms_out_of_sample_arcsec", "accept_max_rms_ratio",
               "accept_max_installation_change_arcsec", "max_requests_per_minute"});
  optional_key(node, "dir", [&](const YAML::Node& v) { s.dir = r.path(v, p + "dir"); });
  optional_key(node, "max_frames", [&](const YAML::Node& v) {
    s.max_frames = r.int_in(v, p + "max_frames", 1, 100000);
  });
  optional_key(node, "max_duration_s", [&](const YAML::Node& v) {
    s.max_duration_s = r.real_in(v, p + "max_duration_s", 0.0, 86400.0, "s", true);
  });
  optional_key(node, "min_frames", [&](const YAML::Node& v) {
    s.min_frames = r.int_in(v, p + "min_frames", 1, 100000);
  });
  optional_key(node, "holdout_every", [&](const YAML::Node& v) {
    s.holdout_every = r.int_in(v, p + "holdout_every", 2, 1000, "every k-th frame held out");
  });
  optional_key(node, "accept_max_rms_out_of_sample_arcsec", [&](const YAML::Node& v) {
    s.accept_max_rms_out_of_sample_arcsec =
        r.real_in(v, p + "accept_max_rms_out_of_sample_arcsec", 0.0, 3600.0, "arcsec", true);
  });
  optional_key(node, "accept_max_rms_ratio", [&](const YAML::Node& v) {
    s.accept_max_rms_ratio = r.real_in(v, p + "accept_max_rms_ratio", 0.0, 100.0, "", true);
  });
  optional_key(node, "accept_max_installation_change_arcsec", [&](const YAML::Node& v) {
    s.accept_max_installation_change_arcsec =
        r.real_in(v, p + "accept_max_installation_change_arcsec", 0.0, 648000.0, "arcsec", true);
  });
  optional_key(node, "max_requests_per_minute", [&](const YAML::Node& v) {
    s.max_requests_per_minute = r.int_in(v, p + "max_requests_per_minute", 1, 600);
  });
  if (s.min_frames < s.holdout_every) {
    const bool given = node["min_frames"].IsDefined();
    const YAML::Node v = given ? node["min_frames"] : node["holdout_every"];
    r.fail(given ? p + "min_frames" : p + "holdout_every", v,
           "must satisfy calibration.min_frames (" + std::to_string(s.min_frames) +
               ") >= calibration.holdout_every (" + std::to_string(s.holdout_every) +
               "): at least one collected frame is held out for validation");
  }
  if (s.min_frames > s.max_frames) {
    const YAML::Node v = node["min_frames"].IsDefined() ? node["min_frames"] : node["max_frames"];
    r.fail(node["min_frames"].IsDefined() ? p + "min_frames" : p + "max_frames", v,
           "must satisfy calibration.min_frames (" + std::to_string(s.min_frames) +
               ") <= calibration.max_frames (" + std::to_string(s.max_frames) + ")");
  }
  return s;
}

SourceSettings read_source(const Reader& r, const YAML::Node& root) {
  const YAML::Node node = root["source"];
  if (!node.IsDefined()) {
    r.fail_missing("source", root, "give source.type (sim, replay or aravis) and its section");
  }
  const std::vector<std::string> types = {"sim", "replay", "aravis"};
  r.only_keys(node, "source", {"type", "sim", "replay", "aravis"});
  const YAML::Node type = node["type"];
  if (!type.IsDefined()) {
    r.fail_missing("source.type", node, "the frame source to use: sim, replay or aravis");
  }
  SourceSettings s;
  s.type = r.one_of(type, "source.type", types);
  s.key_path = "source." + s.type;
  const YAML::Node section = node[s.type];
  if (!section.IsDefined()) {
    r.fail_missing(s.key_path, node,
                   "the section of the chosen source type is required (it may be {})");
  }
  if (section.IsNull()) {
    s.section = YAML::Node(YAML::NodeType::Map);
  } else if (!section.IsMap()) {
    r.fail(s.key_path, section, "must be a map of the " + s.type + " source's settings");
  } else {
    s.section = section;
  }
  return s;
}

}  // namespace

Settings parse_settings(const YAML::Node& root, const std::string& source_name,
                        const std::filesystem::path& config_dir,
                        const std::optional<std::filesystem::path>& state_dir_override) {
  const Reader r(source_name, config_dir);
  if (!root.IsDefined() || root.IsNull()) {
    throw InputError(source_name +
                     ": the configuration is empty (source and sensor_model are "
                     "required)");
  }
  r.only_keys(root, "",
              {"sensor_id", "log_level", "state_dir", "catalog", "database", "dds", "sensor_model",
               "site", "position", "time", "weather", "pipeline", "solver", "calibration", "health",
               "systemd", "source"});
  Settings s;
  s.source_name = source_name;
  s.config_dir = config_dir;
  optional_key(root, "sensor_id", [&](const YAML::Node& v) {
    s.sensor_id = r.text(v, "sensor_id");
    if (!valid_sensor_id(s.sensor_id)) {
      r.fail("sensor_id", v, "must be 1 to 32 characters of A-Z, a-z, 0-9, '_' and '-'");
    }
  });
  optional_key(root, "log_level", [&](const YAML::Node& v) {
    const std::string level = r.one_of(v, "log_level", {"trace", "debug", "info", "warn", "error"});
    for (LogLevel l :
         {LogLevel::kTrace, LogLevel::kDebug, LogLevel::kInfo, LogLevel::kWarn, LogLevel::kError}) {
      if (level == to_string(l)) s.log_level = l;
    }
  });
  s.state_dir = "/var/lib/startrack";
  optional_key(root, "state_dir",
               [&](const YAML::Node& v) { s.state_dir = r.path(v, "state_dir"); });
  if (state_dir_override) {
    if (state_dir_override->empty()) throw InputError("the state directory override is empty");
    s.state_dir = std::filesystem::absolute(*state_dir_override).lexically_normal();
  }
  s.catalog = s.state_dir / "catalog.stcat";
  optional_key(root, "catalog", [&](const YAML::Node& v) { s.catalog = r.path(v, "catalog"); });
  s.database = s.state_dir / "patterns.stpdb";
  optional_key(root, "database", [&](const YAML::Node& v) { s.database = r.path(v, "database"); });
  optional_key(root, "dds", [&](const YAML::Node& v) {
    r.only_keys(v, "dds", {"domain_id"});
    optional_key(v, "domain_id", [&](const YAML::Node& d) {
      s.dds.domain_id = r.int_in(d, "dds.domain_id", 0, 230);
    });
  });
  s.sensor_model = read_sensor_model(r, root);
  optional_key(root, "site", [&](const YAML::Node& v) {
    if (!v.IsNull()) s.site = read_site(r, v);
  });
  optional_key(root, "position", [&](const YAML::Node& v) {
    r.only_keys(v, "position", {"from_dds", "max_age_s"});
    optional_key(v, "from_dds", [&](const YAML::Node& d) {
      s.position.from_dds = r.boolean(d, "position.from_dds");
    });
    optional_key(v, "max_age_s", [&](const YAML::Node& d) {
      s.position.max_age_s = r.real_in(d, "position.max_age_s", 0.1, 86400.0, "s");
    });
  });
  optional_key(root, "time", [&](const YAML::Node& v) { s.time = read_time(r, v); });
  optional_key(root, "weather", [&](const YAML::Node& v) { s.weather = read_weather(r, v); });
  optional_key(root, "pipeline", [&](const YAML::Node& v) { s.pipeline = read_pipeline(r, v); });
  optional_key(root, "solver", [&](const YAML::Node& v) { s.solver = read_solver(r, v); });
  s.calibration = read_calibration(r, root["calibration"], s.state_dir);
  optional_key(root, "health", [&](const YAML::Node& v) {
    r.only_keys(v, "health", {"period_s"});
    optional_key(v, "period_s", [&](const YAML::Node& d) {
      s.health.period_s = r.real_in(d, "health.period_s", 0.1, 60.0, "s");
    });
  });
  optional_key(root, "systemd", [&](const YAML::Node& v) {
    r.only_keys(v, "systemd", {"watchdog"});
    optional_key(v, "watchdog", [&](const YAML::Node& d) {
      s.systemd.watchdog = r.boolean(d, "systemd.watchdog");
    });
  });
  s.source = read_source(r, root);
  return s;
}

Settings load_settings(const std::filesystem::path& file,
                       const std::optional<std::filesystem::path>& state_dir_override) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw InputError("configuration file " + file.string() +
                     " cannot be read (missing or not "
                     "readable)");
  }
  std::ostringstream text;
  text << in.rdbuf();
  YAML::Node root;
  try {
    const std::vector<YAML::Node> documents = YAML::LoadAll(text.str());
    if (documents.size() > 1) {
      throw InputError(file.string() + " holds " + std::to_string(documents.size()) +
                       " YAML documents (separated by ---): one configuration is expected");
    }
    if (!documents.empty()) root = documents.front();
  } catch (const YAML::Exception& e) {
    std::string where = file.string();
    if (!e.mark.is_null()) {
      where += " line " + std::to_string(e.mark.line + 1) + " column " +
               std::to_string(e.mark.column + 1);
    }
    throw InputError(where + ": not valid YAML: " + e.msg);
  }
  const std::filesystem::path absolute = std::filesystem::absolute(file).lexically_normal();
  return parse_settings(root, file.string(), absolute.parent_path(), state_dir_override);
}

}  // namespace startrack::daemon
