#include "core/calib/sensor_model.hpp"

#include <cmath>
#include <string>

#include "core/common/input_error.hpp"

namespace startrack::calib {

const char* to_string(SensorModelType type) {
  return visit_model(type, []<typename Model>() { return Model::kName; });
}

SensorModelType sensor_model_type_from_string(std::string_view text, std::string_view source) {
  for (const auto type :
       {SensorModelType::kAffine6, SensorModelType::kPoly14, SensorModelType::kPhysical}) {
    if (text == to_string(type)) return type;
  }
  throw_bad_value("sensor model", std::string(text), source,
                  "is not a known model (affine6, poly14, physical)");
}

int num_params(SensorModelType type) {
  return visit_model(type, []<typename Model>() { return Model::kNumParams; });
}

std::vector<std::string> param_names(SensorModelType type) {
  return visit_model(type, []<typename Model>() {
    return std::vector<std::string>(Model::kParamNames.begin(), Model::kParamNames.end());
  });
}

std::vector<ParamGroup> param_groups(SensorModelType type) {
  return visit_model(type, []<typename Model>() {
    return std::vector<ParamGroup>(Model::kParamGroups.begin(), Model::kParamGroups.end());
  });
}

std::vector<int> param_indices(SensorModelType type, ParamGroup group) {
  const std::vector<ParamGroup> groups = param_groups(type);
  std::vector<int> out;
  for (std::size_t i = 0; i < groups.size(); ++i) {
    if (groups[i] == group) out.push_back(static_cast<int>(i));
  }
  return out;
}

bool principal_point_in_pixels(SensorModelType type) {
  return visit_model(type, []<typename Model>() { return Model::kPrincipalPointInPixels; });
}

SensorModel::SensorModel(SensorModelType type, const NominalGeometry& geometry,
                         std::vector<double> params, std::string_view source)
    : type_(type), geometry_(geometry), params_(std::move(params)) {
  if (geometry.width_px <= 0 || geometry.height_px <= 0) {
    throw_bad_value(
        "detector size",
        std::to_string(geometry.width_px) + "x" + std::to_string(geometry.height_px) + " px",
        source, "must be positive");
  }
  if (!(geometry.focal_length_px > 0.0) || !std::isfinite(geometry.focal_length_px)) {
    throw_bad_value("nominal focal length", std::to_string(geometry.focal_length_px) + " px",
                    source, "must be positive and finite");
  }
  const int expected = num_params(type);
  if (static_cast<int>(params_.size()) != expected) {
    throw_bad_value("parameter count", params_.size(), source,
                    "does not match model " + std::string(to_string(type)) + " (needs " +
                        std::to_string(expected) + ")");
  }
  const auto names = param_names(type);
  for (std::size_t i = 0; i < params_.size(); ++i) {
    if (!std::isfinite(params_[i])) {
      throw_bad_value("parameter " + names[i], params_[i], source, "is not finite");
    }
  }
  if (type == SensorModelType::kPhysical && (!(params_[0] > 0.0) || !(params_[1] > 0.0))) {
    throw_bad_value("focal length fx_px/fy_px",
                    std::to_string(params_[0]) + "/" + std::to_string(params_[1]), source,
                    "must be positive");
  }
}

SensorModel SensorModel::nominal(SensorModelType type, const NominalGeometry& geometry) {
  const auto params = visit_model(type, [&]<typename Model>() {
    const auto p = Model::nominal_params(geometry);
    return std::vector<double>(p.begin(), p.end());
  });
  return SensorModel(type, geometry, params, "nominal sensor model");
}

std::optional<TangentPoint> SensorModel::pixel_to_tangent(const PixelPoint& pixel) const {
  TangentPoint out;
  const bool ok = visit_model(type_, [&]<typename Model>() {
    return Model::pixel_to_tangent(params_.data(), geometry_, pixel.x_px, pixel.y_px, &out.mu,
                                   &out.nu);
  });
  if (!ok || !std::isfinite(out.mu) || !std::isfinite(out.nu)) return std::nullopt;
  return out;
}

std::optional<PixelPoint> SensorModel::tangent_to_pixel(const TangentPoint& tangent) const {
  PixelPoint out;
  const bool ok = visit_model(type_, [&]<typename Model>() {
    return Model::tangent_to_pixel(params_.data(), geometry_, tangent.mu, tangent.nu, &out.x_px,
                                   &out.y_px);
  });
  if (!ok || !std::isfinite(out.x_px) || !std::isfinite(out.y_px)) return std::nullopt;
  return out;
}

std::optional<Eigen::Vector3d> SensorModel::pixel_to_base_direction(const PixelPoint& pixel) const {
  const auto tangent = pixel_to_tangent(pixel);
  if (!tangent) return std::nullopt;
  Eigen::Vector3d d;
  tangent_to_base_direction(tangent->mu, tangent->nu, d.data());
  return d;
}

std::optional<PixelPoint> SensorModel::base_direction_to_pixel(
    const Eigen::Vector3d& direction) const {
  TangentPoint tangent;
  if (!base_direction_to_tangent(direction.data(), &tangent.mu, &tangent.nu)) return std::nullopt;
  return tangent_to_pixel(tangent);
}

bool SensorModel::on_detector(const PixelPoint& pixel) const {
  return pixel.x_px >= -0.5 && pixel.x_px < geometry_.width_px - 0.5 && pixel.y_px >= -0.5 &&
         pixel.y_px < geometry_.height_px - 0.5;
}

}  // namespace startrack::calib
