#include "adapters/sim_output/truth_json.hpp"

#include <fstream>
#include <sstream>

#include "core/astro/time_scales.hpp"
#include "core/attitude/boresight.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/sim/sky_scene.hpp"

namespace startrack::sim_output {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "startrack-sim-truth";
constexpr int kVersion = 1;

json vector_json(const Eigen::Vector3d& v) {
  return json::array({v.x(), v.y(), v.z()});
}

sim::PlaceKind place_from_string(const std::string& text, const std::string& source) {
  for (const auto kind :
       {sim::PlaceKind::kCatalog, sim::PlaceKind::kApparent, sim::PlaceKind::kObserved}) {
    if (text == sim::to_string(kind)) return kind;
  }
  throw InputError(source + ": key 'place' is '" + text +
                   "', expected catalog, apparent or observed");
}

// Reads document[key] as T, naming the key in the error.
template <typename T>
T get(const json& object, const char* key, const std::string& source) {
  if (!object.is_object() || !object.contains(key)) {
    throw InputError(source + ": key '" + key + "' is missing");
  }
  try {
    return object.at(key).get<T>();
  } catch (const json::exception& e) {
    throw InputError(source + ": key '" + key + "' has the wrong type: " + e.what());
  }
}

}  // namespace

json truth_to_json(const sim::SceneTruth& truth, const sim::SensorDescription& sensor,
                   const std::string& image_file_name) {
  json doc;
  doc["format"] = kFormat;
  doc["version"] = kVersion;
  doc["image"] = image_file_name;
  doc["seed"] = truth.seed;
  doc["place"] = sim::to_string(truth.place);
  if (truth.utc) {
    doc["utc"] = astro::format_utc_iso8601(*truth.utc, 6);
    doc["utc_jd"] = json::array({truth.utc->jd1, truth.utc->jd2});
  }
  doc["dut1_s"] = truth.dut1_s;
  doc["exposure_s"] = truth.exposure_s;
  doc["sky_e_per_px"] = truth.sky_e_per_px;
  doc["cosmic_rays"] = truth.cosmic_ray_count;

  const auto& d = sensor.detector;
  doc["sensor"] = {{"name", sensor.name},
                   {"width_px", d.width_px},
                   {"height_px", d.height_px},
                   {"pixel_pitch_um", d.pixel_pitch_um},
                   {"focal_length_mm", sensor.optics.focal_length_mm},
                   {"focal_length_px", sensor.focal_length_px()},
                   {"plate_scale_arcsec_per_px", sensor.plate_scale_arcsec_per_px()},
                   {"bit_depth", d.bit_depth},
                   {"gain_e_per_adu", d.gain_e_per_adu},
                   {"read_noise_e", d.read_noise_e},
                   {"full_well_e", d.full_well_e},
                   {"bias_adu", d.bias_adu},
                   {"psf_sigma_px", d.psf_sigma_px},
                   {"zero_point_e_per_s", sensor.optics.zero_point_e_per_s},
                   {"magnitude_limit", sensor.optics.magnitude_limit}};

  json params = json::object();
  const auto names = calib::param_names(truth.model_type);
  for (std::size_t i = 0; i < names.size(); ++i) params[names[i]] = truth.model_params[i];
  doc["sensor_model"] = {{"type", calib::to_string(truth.model_type)},
                         {"width_px", truth.model_geometry.width_px},
                         {"height_px", truth.model_geometry.height_px},
                         {"focal_length_px", truth.model_geometry.focal_length_px},
                         {"params", params},
                         {"param_vector", truth.model_params}};

  json pointing;
  pointing["ra_deg"] = rad_to_deg(truth.pointing.ra_rad);
  pointing["dec_deg"] = rad_to_deg(truth.pointing.dec_rad);
  pointing["roll_deg"] = rad_to_deg(truth.pointing.roll_rad);
  const auto q = frames::scalar_first(frames::attitude_quaternion(truth.base_from_icrs));
  pointing["quaternion_wxyz"] = q;
  json rows = json::array();
  for (int i = 0; i < 3; ++i) rows.push_back(vector_json(truth.base_from_icrs.row(i).transpose()));
  pointing["base_from_icrs"] = rows;
  json mounting = json::array();
  for (int i = 0; i < 3; ++i)
    mounting.push_back(vector_json(truth.base_from_head.row(i).transpose()));
  pointing["base_from_head"] = mounting;  // the head's mounting on the base (identity: nominal)
  {
    // The camera frame (detector axes + installation rotation, sky_scene.hpp camera_from_icrs):
    // what a pinhole attitude solver without the true model recovers.
    const Eigen::Matrix3d camera = sim::camera_from_icrs(truth);
    const attitude::Boresight b = attitude::boresight_of(camera);
    const Eigen::Quaterniond qc(camera);
    const double sign = qc.w() < 0.0 ? -1.0 : 1.0;
    pointing["camera"] = {{"ra_deg", rad_to_deg(b.ra_rad)},
                          {"dec_deg", rad_to_deg(b.dec_rad)},
                          {"roll_deg", rad_to_deg(b.roll_rad)},
                          {"quaternion_wxyz", json::array({sign * qc.w(), sign * qc.x(),
                                                           sign * qc.y(), sign * qc.z()})}};
  }
  if (truth.site) {
    pointing["site"] = {{"lon_deg", rad_to_deg(truth.site->longitude_rad)},
                        {"lat_deg", rad_to_deg(truth.site->latitude_rad)},
                        {"height_m", truth.site->height_m}};
  }
  if (truth.weather) {
    pointing["weather"] = {{"pressure_hpa", truth.weather->pressure_hpa},
                           {"temperature_c", truth.weather->temperature_c},
                           {"relative_humidity", truth.weather->relative_humidity},
                           {"wavelength_um", truth.weather->wavelength_um}};
  }
  if (truth.base_angles) {
    pointing["yaw_deg"] = rad_to_deg(truth.base_angles->yaw_rad);
    pointing["pitch_deg"] = rad_to_deg(truth.base_angles->pitch_rad);
    pointing["roll_base_deg"] = rad_to_deg(truth.base_angles->roll_rad);
  }
  doc["pointing"] = pointing;
  const auto& w = truth.wcs;
  doc["wcs"] = {{"crpix1", w.crpix1},         {"crpix2", w.crpix2}, {"crval1_deg", w.crval1_deg},
                {"crval2_deg", w.crval2_deg}, {"cd1_1", w.cd1_1},   {"cd1_2", w.cd1_2},
                {"cd2_1", w.cd2_1},           {"cd2_2", w.cd2_2}};

  json stars = json::array();
  for (const sim::TruthStar& t : truth.stars) {
    json s = {{"id", t.id},
              {"vmag", t.vmag},
              {"x_px", t.x_px},
              {"y_px", t.y_px},
              {"flux_e", t.flux_e},
              {"on_detector", t.on_detector},
              {"rendered", t.rendered},
              {"catalog_ra_deg", rad_to_deg(t.catalog_ra_rad)},
              {"catalog_dec_deg", rad_to_deg(t.catalog_dec_rad)},
              {"base_direction", vector_json(t.base_direction)}};
    if (truth.place == sim::PlaceKind::kObserved) {
      s["azimuth_deg"] = rad_to_deg(t.azimuth_rad);
      s["zenith_distance_deg"] = rad_to_deg(t.zenith_distance_rad);
    } else {
      s["ra_deg"] = rad_to_deg(t.ra_rad);
      s["dec_deg"] = rad_to_deg(t.dec_rad);
    }
    stars.push_back(s);
  }
  doc["stars"] = stars;
  json false_objects = json::array();
  for (const sim::FalseObject& f : truth.false_objects) {
    false_objects.push_back({{"kind", f.kind},
                             {"x_px", f.x_px},
                             {"y_px", f.y_px},
                             {"x1_px", f.x1_px},
                             {"y1_px", f.y1_px},
                             {"flux_e", f.flux_e}});
  }
  doc["false_objects"] = false_objects;
  return doc;
}

sim::SceneTruth truth_from_json(const json& doc, const std::string& source) {
  if (get<std::string>(doc, "format", source) != kFormat) {
    throw InputError(source + ": key 'format' is not " + std::string(kFormat));
  }
  if (get<int>(doc, "version", source) != kVersion) {
    throw InputError(source + ": unsupported truth version (this build reads " +
                     std::to_string(kVersion) + ")");
  }
  sim::SceneTruth t;
  t.seed = get<std::uint64_t>(doc, "seed", source);
  t.place = place_from_string(get<std::string>(doc, "place", source), source);
  if (doc.contains("utc_jd")) {
    const auto jd = get<std::vector<double>>(doc, "utc_jd", source);
    if (jd.size() != 2) throw InputError(source + ": key 'utc_jd' must hold two numbers");
    t.utc = astro::TwoPartJd{jd[0], jd[1]};
  }
  t.dut1_s = get<double>(doc, "dut1_s", source);
  t.exposure_s = get<double>(doc, "exposure_s", source);
  t.sky_e_per_px = get<double>(doc, "sky_e_per_px", source);
  t.cosmic_ray_count = get<int>(doc, "cosmic_rays", source);

  const json& model = doc.at("sensor_model");
  t.model_type = calib::sensor_model_type_from_string(get<std::string>(model, "type", source),
                                                      source + " key sensor_model.type");
  t.model_geometry.width_px = get<int>(model, "width_px", source);
  t.model_geometry.height_px = get<int>(model, "height_px", source);
  t.model_geometry.focal_length_px = get<double>(model, "focal_length_px", source);
  t.model_params = get<std::vector<double>>(model, "param_vector", source);
  (void)t.model();  // validates the count and values

  const json& p = get<json>(doc, "pointing", source);
  const auto read_matrix = [&](const char* key, Eigen::Matrix3d& m) {
    const auto rows = get<std::vector<std::vector<double>>>(p, key, source);
    const auto bad = [&] { throw InputError(source + ": key 'pointing." + key + "' must be 3x3"); };
    if (rows.size() != 3) bad();
    for (int i = 0; i < 3; ++i) {
      if (rows[static_cast<std::size_t>(i)].size() != 3) bad();
      for (int j = 0; j < 3; ++j) {
        m(i, j) = rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      }
    }
  };
  read_matrix("base_from_icrs", t.base_from_icrs);
  // Truth written before mountings existed has none: the nominal mounting.
  if (p.contains("base_from_head")) read_matrix("base_from_head", t.base_from_head);
  t.pointing = frames::sky_pointing_of(t.base_from_icrs);
  if (p.contains("site")) {
    const json& s = p.at("site");
    t.site = astro::Site{deg_to_rad(get<double>(s, "lon_deg", source)),
                         deg_to_rad(get<double>(s, "lat_deg", source)),
                         get<double>(s, "height_m", source)};
  }
  if (p.contains("weather")) {
    const json& w = p.at("weather");
    t.weather = astro::Weather{
        get<double>(w, "pressure_hpa", source), get<double>(w, "temperature_c", source),
        get<double>(w, "relative_humidity", source), get<double>(w, "wavelength_um", source)};
  }
  if (p.contains("yaw_deg")) {
    t.base_angles = frames::BaseAngles{deg_to_rad(get<double>(p, "yaw_deg", source)),
                                       deg_to_rad(get<double>(p, "pitch_deg", source)),
                                       deg_to_rad(get<double>(p, "roll_base_deg", source))};
  }
  const json& w = get<json>(doc, "wcs", source);
  t.wcs = {get<double>(w, "crpix1", source),     get<double>(w, "crpix2", source),
           get<double>(w, "crval1_deg", source), get<double>(w, "crval2_deg", source),
           get<double>(w, "cd1_1", source),      get<double>(w, "cd1_2", source),
           get<double>(w, "cd2_1", source),      get<double>(w, "cd2_2", source)};

  for (const json& s : get<json>(doc, "stars", source)) {
    sim::TruthStar star;
    star.id = get<std::uint32_t>(s, "id", source);
    star.vmag = get<double>(s, "vmag", source);
    star.x_px = get<double>(s, "x_px", source);
    star.y_px = get<double>(s, "y_px", source);
    star.flux_e = get<double>(s, "flux_e", source);
    star.on_detector = get<bool>(s, "on_detector", source);
    star.rendered = get<bool>(s, "rendered", source);
    star.catalog_ra_rad = deg_to_rad(get<double>(s, "catalog_ra_deg", source));
    star.catalog_dec_rad = deg_to_rad(get<double>(s, "catalog_dec_deg", source));
    const auto d = get<std::vector<double>>(s, "base_direction", source);
    if (d.size() != 3) throw InputError(source + ": key 'base_direction' must hold 3 numbers");
    star.base_direction = Eigen::Vector3d(d[0], d[1], d[2]);
    if (t.place == sim::PlaceKind::kObserved) {
      star.azimuth_rad = deg_to_rad(get<double>(s, "azimuth_deg", source));
      star.zenith_distance_rad = deg_to_rad(get<double>(s, "zenith_distance_deg", source));
    } else {
      star.ra_rad = deg_to_rad(get<double>(s, "ra_deg", source));
      star.dec_rad = deg_to_rad(get<double>(s, "dec_deg", source));
    }
    t.stars.push_back(star);
  }
  for (const json& f : get<json>(doc, "false_objects", source)) {
    t.false_objects.push_back({get<std::string>(f, "kind", source), get<double>(f, "x_px", source),
                               get<double>(f, "y_px", source), get<double>(f, "x1_px", source),
                               get<double>(f, "y1_px", source), get<double>(f, "flux_e", source)});
  }
  return t;
}

void write_truth_json(const std::filesystem::path& path, const json& document) {
  const std::filesystem::path temporary = path.string() + ".tmp";
  {
    std::ofstream out(temporary);
    if (!out) throw InputError("truth file " + temporary.string() + " cannot be written");
    out << document.dump(1) << '\n';
    if (!out) throw InputError("truth file " + temporary.string() + " cannot be written");
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) throw InputError("truth file " + path.string() + ": " + error.message());
}

sim::SceneTruth read_truth_json(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError("truth file " + path.string() + " cannot be read");
  json doc;
  try {
    in >> doc;
  } catch (const json::exception& e) {
    throw InputError("truth file " + path.string() + " is not valid JSON: " + e.what());
  }
  try {
    return truth_from_json(doc, path.string());
  } catch (const json::exception& e) {
    throw InputError("truth file " + path.string() + ": " + e.what());
  }
}

}  // namespace startrack::sim_output
