#pragma once
// The one place a sensor model is read from YAML: startrackd's `sensor_model` section
// (daemon/config) and a sensor file's `true_model` (adapters/sim_output) both come here.
//
// Parameters are given by the names of core/calib/sensor_models.hpp, with ONE alias rule: a
// parameter whose name ends in _rad (an angle) is given either by that name, in radians, or
// as <base>_arcsec, in arcseconds (rz_rad: 0.001 or rz_arcsec: 206.3), never both. A
// parameter not given keeps the value it starts with (the nominal model's).
//
// The boresight pixel (cx_px, cy_px) is placed through the model's parameter groups
// (calib::ParamGroup::kPrincipalPoint): set directly when the model's principal point is a
// pixel, else solved for as the tangent-plane offset that maps that pixel to the boresight.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "adapters/config/yaml_reader.hpp"
#include "core/calib/sensor_model.hpp"

namespace startrack::config {

// The YAML key of parameter `name` in the other unit: "<base>_arcsec" for "<base>_rad", else
// nullopt (no alias).
std::optional<std::string> arcsec_alias(std::string_view name);

// The model type at `key` (one of physical, poly14, affine6); nullopt when absent.
std::optional<calib::SensorModelType> read_model_type(MapReader& r, std::string_view key = "type");

// Reads the parameters of `type` present among the keys of `r` into `params` (which holds the
// model's parameter count, e.g. the nominal values) and returns which were given. Every key
// of `r` that is neither a parameter (or its alias) nor one of `other_keys` is refused,
// naming the model and its parameters.
std::vector<bool> read_model_params(MapReader& r, calib::SensorModelType type,
                                    std::vector<double>& params,
                                    const std::vector<std::string>& other_keys = {});

// Puts the boresight at pixel (cx_px, cy_px) given the other parameters (see above). Throws
// InputError through r.fail(key) when a principal-point parameter was also given (`given`)
// or when the pixel has no image in the model.
void place_principal_point(MapReader& r, std::string_view key, calib::SensorModelType type,
                           const calib::NominalGeometry& geometry, double cx_px, double cy_px,
                           const std::vector<bool>& given, std::vector<double>& params);

// A whole model given by type, geometry and parameters, as startrackd's sensor_model:
//   type: physical | poly14 | affine6             (required)
//   width_px, height_px                           detector size (required)
//   focal_px  OR  fov_deg (across the width)      nominal focal length (one required)
//   cx_px, cy_px                                  boresight pixel (optional; default centre)
//   params: {<name>: value, ...}                  (optional; the alias rule above)
// `r` must hold no other keys. Throws InputError naming the key, file and line.
calib::SensorModel read_sensor_model(MapReader& r);

}  // namespace startrack::config
