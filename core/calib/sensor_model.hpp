#pragma once
// The runtime sensor model: one of the model types of sensor_models.hpp with its parameter
// vector and nominal geometry. It serves the attitude solution, the simulator and the
// calibration (which fits the parameter vector with the templated functions directly).
//
// Frames and pixel convention: docs/conventions.md (summarised in sensor_models.hpp).

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/calib/sensor_models.hpp"

namespace startrack::calib {

enum class SensorModelType { kAffine6, kPoly14, kPhysical };

// "affine6", "poly14", "physical".
const char* to_string(SensorModelType type);

// Parses a model name; throws InputError naming `text` and `source` when unknown.
SensorModelType sensor_model_type_from_string(std::string_view text, std::string_view source);

// Calls f.template operator()<Model>() with the model struct of `type`, e.g.
//   visit_model(type, [&]<typename Model>() { return Model::kNumParams; });
template <typename F>
decltype(auto) visit_model(SensorModelType type, F&& f) {
  switch (type) {
    case SensorModelType::kAffine6:
      return f.template operator()<Affine6>();
    case SensorModelType::kPoly14:
      return f.template operator()<Poly14>();
    case SensorModelType::kPhysical:
      break;
  }
  return f.template operator()<Physical>();
}

int num_params(SensorModelType type);
std::vector<std::string> param_names(SensorModelType type);
// The model's declaration of what each parameter is (sensor_models.hpp kParamGroups).
std::vector<ParamGroup> param_groups(SensorModelType type);
// The indices of the parameters of `group`, in parameter order.
std::vector<int> param_indices(SensorModelType type, ParamGroup group);
// True when the principal-point pair is a pixel position, false for a tangent-plane offset.
bool principal_point_in_pixels(SensorModelType type);

struct PixelPoint {
  double x_px = 0.0;  // column, (0,0) = centre of the first stored pixel
  double y_px = 0.0;  // row
};

struct TangentPoint {
  double mu = 0.0;  // base tangent plane about -z: d_y / (-d_z)
  double nu = 0.0;  // d_x / (-d_z)
};

class SensorModel {
 public:
  // Throws InputError when the geometry is not positive or the parameter count is wrong or a
  // parameter is not finite; `source` names where they came from.
  SensorModel(SensorModelType type, const NominalGeometry& geometry, std::vector<double> params,
              std::string_view source = "sensor model");

  // The perfect sensor of this type: the identity gnomonic mapping.
  static SensorModel nominal(SensorModelType type, const NominalGeometry& geometry);

  SensorModelType type() const { return type_; }
  const char* name() const { return to_string(type_); }
  const NominalGeometry& geometry() const { return geometry_; }
  std::span<const double> params() const { return params_; }

  // Pixel -> base tangent plane and back. nullopt when the point has no image.
  std::optional<TangentPoint> pixel_to_tangent(const PixelPoint& pixel) const;
  std::optional<PixelPoint> tangent_to_pixel(const TangentPoint& tangent) const;

  // Pixel -> unit direction in the base frame, and back (nullopt behind the sensor).
  std::optional<Eigen::Vector3d> pixel_to_base_direction(const PixelPoint& pixel) const;
  std::optional<PixelPoint> base_direction_to_pixel(const Eigen::Vector3d& direction) const;

  // True when the pixel lies on the detector: -0.5 <= x < width - 0.5, same for y.
  bool on_detector(const PixelPoint& pixel) const;

 private:
  SensorModelType type_;
  NominalGeometry geometry_;
  std::vector<double> params_;
};

}  // namespace startrack::calib
