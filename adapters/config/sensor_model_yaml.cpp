#include "adapters/config/sensor_model_yaml.hpp"

#include <algorithm>
#include <cmath>

#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::config {
namespace {

constexpr std::string_view kRad = "_rad";
constexpr std::string_view kArcsec = "_arcsec";

std::string list_of(const std::vector<std::string>& names) {
  std::string list;
  for (const auto& name : names) list += (list.empty() ? "" : ", ") + name;
  return list;
}

}  // namespace

std::optional<std::string> arcsec_alias(std::string_view name) {
  if (name.size() <= kRad.size() || !name.ends_with(kRad)) return std::nullopt;
  return std::string(name.substr(0, name.size() - kRad.size())) + std::string(kArcsec);
}

std::optional<calib::SensorModelType> read_model_type(MapReader& r, std::string_view key) {
  const std::vector<calib::SensorModelType> types = {calib::SensorModelType::kPhysical,
                                                     calib::SensorModelType::kPoly14,
                                                     calib::SensorModelType::kAffine6};
  std::vector<std::string> names;
  for (const auto type : types) names.emplace_back(calib::to_string(type));
  const std::optional<std::size_t> index = r.choice(key, names);
  if (!index) return std::nullopt;
  return types[*index];
}

std::vector<bool> read_model_params(MapReader& r, calib::SensorModelType type,
                                    std::vector<double>& params,
                                    const std::vector<std::string>& other_keys) {
  const std::vector<std::string> names = calib::param_names(type);
  std::vector<std::string> allowed = names;
  for (const auto& name : names) {
    if (const auto alias = arcsec_alias(name)) allowed.push_back(*alias);
  }
  for (const std::string& key : r.keys()) {
    if (std::find(other_keys.begin(), other_keys.end(), key) != other_keys.end()) continue;
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      throw_bad_value(r.key_path() + " key", "'" + key + "'", r.where(key),
                      std::string("is not a parameter of the ") + calib::to_string(type) +
                          " model (its parameters: " + list_of(allowed) + ")");
    }
  }
  std::vector<bool> given(names.size(), false);
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::optional<std::string> alias = arcsec_alias(names[i]);
    const bool in_rad = r.has(names[i]);
    const bool in_arcsec = alias && r.has(*alias);
    if (in_rad && in_arcsec) {
      r.fail(*alias, "is given twice (" + names[i] + " and " + *alias +
                         " are the same parameter, in radians and in arcseconds)");
    }
    if (in_rad) params[i] = *r.real(names[i]);
    if (in_arcsec) params[i] = arcsec_to_rad(*r.real(*alias));
    given[i] = in_rad || in_arcsec;
  }
  return given;
}

void place_principal_point(MapReader& r, std::string_view key, calib::SensorModelType type,
                           const calib::NominalGeometry& geometry, double cx_px, double cy_px,
                           const std::vector<bool>& given, std::vector<double>& params) {
  const std::vector<int> pp = calib::param_indices(type, calib::ParamGroup::kPrincipalPoint);
  const auto ix = static_cast<std::size_t>(pp.at(0));
  const auto iy = static_cast<std::size_t>(pp.at(1));
  if (given[ix] || given[iy]) {
    const std::vector<std::string> names = calib::param_names(type);
    r.fail(key, "conflicts with " + r.key_path() + ".params." + names[given[ix] ? ix : iy] +
                    ": give the principal point one way");
  }
  if (calib::principal_point_in_pixels(type)) {
    params[ix] = cx_px;
    params[iy] = cy_px;
    return;
  }
  params[ix] = 0.0;
  params[iy] = 0.0;
  const calib::SensorModel without_offset(type, geometry, params, r.where());
  const auto tangent = without_offset.pixel_to_tangent({cx_px, cy_px});
  if (!tangent) r.fail(key, "has no image in this model");
  params[ix] = -tangent->mu;
  params[iy] = -tangent->nu;
}

calib::SensorModel read_sensor_model(MapReader& r) {
  r.allow({"type", "width_px", "height_px", "focal_px", "fov_deg", "cx_px", "cy_px", "params"});
  const std::optional<calib::SensorModelType> type = read_model_type(r);
  if (!type) {
    r.fail_missing("type", "give either " + r.key_path() + ".calibration_file or " + r.key_path() +
                               ".type (physical, poly14 or affine6) with its geometry");
  }
  calib::NominalGeometry geometry;
  for (const char* key : {"width_px", "height_px"}) {
    const std::optional<long long> size = r.integer(key, 1, 100000);
    if (!size) r.fail_missing(key, "detector size in pixels, required");
    (std::string_view(key) == "width_px" ? geometry.width_px : geometry.height_px) =
        static_cast<int>(*size);
  }
  if (r.has("focal_px") && r.has("fov_deg")) {
    r.fail("fov_deg", "and " + r.path_of("focal_px") + " are both given: give one");
  }
  if (const auto focal = r.real("focal_px", Bounds::above(0.0, 1e7), "px")) {
    geometry.focal_length_px = *focal;
  } else if (const auto fov_deg =
                 r.real("fov_deg", Bounds::open(0.0, 120.0), "deg", "across the width")) {
    geometry.focal_length_px = 0.5 * geometry.width_px / std::tan(0.5 * deg_to_rad(*fov_deg));
  } else {
    r.fail_missing("focal_px", "give the nominal focal length in pixels, or " +
                                   r.path_of("fov_deg") + " across the detector width");
  }

  const calib::SensorModel nominal = calib::SensorModel::nominal(*type, geometry);
  std::vector<double> params(nominal.params().begin(), nominal.params().end());
  MapReader given_params = r.map("params");
  const std::vector<bool> given = read_model_params(given_params, *type, params);

  if (r.has("cx_px") || r.has("cy_px")) {
    const double cx_px = r.real("cx_px", Bounds::below(-0.5, geometry.width_px - 0.5), "px")
                             .value_or(geometry.centre_x_px());
    const double cy_px = r.real("cy_px", Bounds::below(-0.5, geometry.height_px - 0.5), "px")
                             .value_or(geometry.centre_y_px());
    place_principal_point(r, r.has("cx_px") ? "cx_px" : "cy_px", *type, geometry, cx_px, cy_px,
                          given, params);
  }
  try {
    return calib::SensorModel(*type, geometry, params, r.where() + " " + r.key_path());
  } catch (const InputError& e) {
    throw InputError(r.key_path() + " (from " + r.where() + ") is not usable: " + e.what());
  }
}

}  // namespace startrack::config
