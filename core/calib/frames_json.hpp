#pragma once
// The calibration-frames JSON document: matched stars with explicit reference directions,
// the input of `startrack calibrate` (docs/calibration.md). Pure conversion; the CLI reads
// and writes the files.
//
//   { "format": "startrack-calibration-frames", "version": 1,
//     "geometry": {"width_px", "height_px", "focal_length_px"},
//     "initial_model": {"type", "params": [...]}          (optional: the design)
//     "frames": [ { "name", "reference_frame": "gcrs_apparent|cirs_apparent|observed_enu",
//                   "utc": ISO 8601, "dut1_s", "site": {"longitude_deg", "latitude_deg",
//                   "height_m"}, "weather": {"pressure_hpa", "temperature_c",
//                   "relative_humidity", "wavelength_um"}, "local_era_deg",
//                   "ned_from_base": [[3x3] rows]       (observed_enu frames),
//                   "base_rate_deg_s": [x, y, z]        (optional: the base's rate, base
//                                                        axes, with a per-frame attitude),
//                   "base_covariance_rad2": [[3x3] rows] (optional: its uncertainty, dtheta
//                                                        about the base axes),
//                   "stars": [ {"id", "vmag", "x_px", "y_px", "sigma_px",
//                               "reference": [x, y, z] unit vector in reference_frame} ] } ] }

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/calib/calibration_data.hpp"
#include "core/calib/sensor_model.hpp"

namespace startrack::calib {

struct FramesDocument {
  NominalGeometry geometry;
  std::optional<SensorModel> initial_model;
  std::vector<CalibrationFrame> frames;
};

nlohmann::json to_json(const FramesDocument& document);

// One element of "frames" (above).
nlohmann::json frame_to_json(const CalibrationFrame& frame);

// Throws InputError naming `source`, the frame and the field when something is missing or
// unusable (validate_frame on every frame).
FramesDocument frames_document_from_json(const nlohmann::json& j, const std::string& source);

}  // namespace startrack::calib
