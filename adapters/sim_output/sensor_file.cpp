#include "adapters/sim_output/sensor_file.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "adapters/config/mounting_yaml.hpp"
#include "adapters/config/sensor_model_yaml.hpp"
#include "adapters/config/yaml_reader.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::sim_output {
namespace {

using config::Bounds;
using config::MapReader;

double required(MapReader& r, const char* key) {
  const std::optional<double> value = r.real(key);
  if (!value) r.fail_missing(key, "required");
  return *value;
}

int required_int(MapReader& r, const char* key, int lo, int hi) {
  const std::optional<long long> value = r.integer(key, lo, hi);
  if (!value) r.fail_missing(key, "required");
  return static_cast<int>(*value);
}

sim::DetectorSpec read_detector(MapReader& root) {
  if (!root.has("detector")) root.fail_missing("detector", "required");
  MapReader r = root.map("detector");
  r.allow({"width_px", "height_px", "pixel_pitch_um", "bit_depth", "gain_e_per_adu", "read_noise_e",
           "dark_current_e_per_s", "full_well_e", "bias_adu", "psf_sigma_px", "psf_halo_sigma_px",
           "psf_halo_fraction", "hot_pixel_fraction", "hot_pixel_current_e_per_s", "hot_pixel_seed",
           "hot_pixel_current_max_e_per_s", "spike_pixel_fraction", "spike_min_e", "spike_max_e"});
  sim::DetectorSpec d;
  d.width_px = required_int(r, "width_px", 1, 100000);
  d.height_px = required_int(r, "height_px", 1, 100000);
  d.pixel_pitch_um = required(r, "pixel_pitch_um");
  d.bit_depth = required_int(r, "bit_depth", 1, 32);
  d.gain_e_per_adu = required(r, "gain_e_per_adu");
  d.read_noise_e = required(r, "read_noise_e");
  d.full_well_e = required(r, "full_well_e");
  d.psf_sigma_px = required(r, "psf_sigma_px");
  d.dark_current_e_per_s = r.real("dark_current_e_per_s").value_or(d.dark_current_e_per_s);
  d.bias_adu = r.real("bias_adu").value_or(d.bias_adu);
  d.psf_halo_sigma_px = r.real("psf_halo_sigma_px").value_or(d.psf_halo_sigma_px);
  d.psf_halo_fraction = r.real("psf_halo_fraction").value_or(d.psf_halo_fraction);
  d.hot_pixel_fraction = r.real("hot_pixel_fraction").value_or(d.hot_pixel_fraction);
  d.hot_pixel_current_e_per_s =
      r.real("hot_pixel_current_e_per_s").value_or(d.hot_pixel_current_e_per_s);
  if (const auto seed = r.integer("hot_pixel_seed", 0, std::numeric_limits<long long>::max())) {
    d.hot_pixel_seed = static_cast<std::uint64_t>(*seed);
  }
  d.hot_pixel_current_max_e_per_s =
      r.real("hot_pixel_current_max_e_per_s").value_or(d.hot_pixel_current_max_e_per_s);
  d.spike_pixel_fraction = r.real("spike_pixel_fraction").value_or(d.spike_pixel_fraction);
  d.spike_min_e = r.real("spike_min_e").value_or(d.spike_min_e);
  d.spike_max_e = r.real("spike_max_e").value_or(d.spike_max_e);
  return d;
}

void read_optics(MapReader& root, sim::SensorDescription& s) {
  if (!root.has("optics")) root.fail_missing("optics", "required");
  MapReader r = root.map("optics");
  r.allow({"focal_length_mm", "fov_deg", "zero_point_e_per_s", "magnitude_limit"});
  if (r.has("focal_length_mm") && r.has("fov_deg")) {
    r.fail("fov_deg", "and optics.focal_length_mm are both given: give one");
  }
  if (const auto fov_deg = r.real("fov_deg", Bounds::open(0.0, 120.0), "deg")) {
    if (!(s.detector.pixel_pitch_um > 0.0)) {
      throw_bad_value("detector.pixel_pitch_um", s.detector.pixel_pitch_um, r.origin().name,
                      "must be positive");
    }
    const double f_px = 0.5 * s.detector.width_px / std::tan(0.5 * deg_to_rad(*fov_deg));
    s.optics.focal_length_mm = f_px * s.detector.pixel_pitch_um * 1e-3;
  } else if (const auto focal_mm = r.real("focal_length_mm", Bounds::positive(), "mm")) {
    s.optics.focal_length_mm = *focal_mm;
  } else {
    r.fail_missing("focal_length_mm", "give it or optics.fov_deg");
  }
  s.optics.zero_point_e_per_s = required(r, "zero_point_e_per_s");
  s.optics.magnitude_limit = required(r, "magnitude_limit");
}

// true_model: {type, <parameters>}, read by the one sensor-model reader (its alias rule).
void read_true_model(MapReader& root, sim::SensorDescription& s) {
  if (!root.has("true_model")) return;
  MapReader r = root.map("true_model");
  const std::optional<calib::SensorModelType> type = config::read_model_type(r);
  if (!type) r.fail_missing("type", "affine6, poly14 or physical");
  s.true_model_type = *type;
  // Nominal parameters first (they need the focal length, so the optics are read first).
  const calib::SensorModel nominal =
      calib::SensorModel::nominal(s.true_model_type, s.nominal_geometry());
  s.true_model_params.assign(nominal.params().begin(), nominal.params().end());
  config::read_model_params(r, s.true_model_type, s.true_model_params, {"type"});
}

sim::SensorDescription read_description(const YAML::Node& root, const std::string& source) {
  if (!root.IsDefined() || root.IsNull()) {
    throw InputError(source +
                     ": the sensor description is empty (keys detector and optics "
                     "are required)");
  }
  MapReader r(root, "", config::Origin{source, {}});
  r.allow({"name", "detector", "optics", "sky", "exposure_s", "true_model", "mounting"});
  sim::SensorDescription s;
  s.name = r.text("name").value_or(s.name);
  s.detector = read_detector(r);
  read_optics(r, s);
  if (r.has("sky")) {
    MapReader sky = r.map("sky");
    sky.allow({"mag_per_arcsec2"});
    s.sky_mag_per_arcsec2 = sky.real("mag_per_arcsec2").value_or(s.sky_mag_per_arcsec2);
  }
  s.exposure_s = r.real("exposure_s").value_or(s.exposure_s);
  // Validate what the model needs (the focal length) before building its nominal parameters.
  s.detector.validate(source);
  read_true_model(r, s);
  if (r.has("mounting")) {
    MapReader mounting = r.map("mounting");
    s.base_from_head = config::read_mounting(mounting);
  }
  s.validate(source);
  return s;
}

}  // namespace

sim::SensorDescription parse_sensor_description(const std::string& yaml_text,
                                                const std::string& source) {
  return read_description(config::parse_yaml_text(yaml_text, source), source);
}

sim::SensorDescription load_sensor_description(const std::filesystem::path& path) {
  return read_description(config::load_yaml_file(path), path.string());
}

}  // namespace startrack::sim_output
