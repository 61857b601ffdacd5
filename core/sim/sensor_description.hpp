#pragma once
// A simulated star sensor: the detector (core/sim/detector.hpp), the optics that set the
// scale and the photon flux, the sky background, and the TRUE sensor model the simulator
// images the sky with (the model the calibration later tries to recover).
//
// Read from YAML by adapters/sim_output/sensor_file.hpp (config/sensors/*.yaml).

#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/calib/sensor_model.hpp"
#include "core/sim/detector.hpp"

namespace startrack::sim {

struct OpticsSpec {
  // Focal length, millimetres. (A sensor file may give the field of view across the detector
  // width instead; the loader converts: f_px = (width / 2) / tan(fov / 2).)
  double focal_length_mm = std::numeric_limits<double>::quiet_NaN();
  // Electrons per second collected from a V = 0 star (aperture x transmission x QE x band):
  // a star of magnitude V gives zero_point_e_per_s * 10^(-0.4 V) * exposure_s electrons.
  double zero_point_e_per_s = std::numeric_limits<double>::quiet_NaN();
  // Faintest catalog star rendered, V magnitude.
  double magnitude_limit = std::numeric_limits<double>::quiet_NaN();
};

struct SensorDescription {
  std::string name;  // e.g. "seed-2deg"
  DetectorSpec detector;
  OpticsSpec optics;
  double sky_mag_per_arcsec2 = 21.0;  // sky background surface brightness, V mag / arcsec^2
  double exposure_s = 0.1;            // default exposure
  // The true sensor model: its type and parameters (in the order of sensor_models.hpp);
  // empty parameters = the nominal (perfect) model of that type.
  calib::SensorModelType true_model_type = calib::SensorModelType::kPhysical;
  std::vector<double> true_model_params;
  // The TRUE mounting of the head on the base (core/attitude/mounting.hpp): the true model
  // maps pixels to head-frame directions, v_base = base_from_head v_head. Identity = the
  // nominal mounting (boresight at the base's zenith). A sensor file's `mounting` section.
  Eigen::Matrix3d base_from_head = Eigen::Matrix3d::Identity();

  // Nominal focal length in pixels: focal_length_mm * 1000 / pixel_pitch_um.
  double focal_length_px() const;
  // Plate scale at the centre, arcsec per pixel (nominal).
  double plate_scale_arcsec_per_px() const;
  calib::NominalGeometry nominal_geometry() const;
  // The true model (nominal parameters when true_model_params is empty).
  calib::SensorModel true_model() const;

  // Throws InputError naming the first missing, negative or impossible value and `source`.
  void validate(std::string_view source) const;
};

}  // namespace startrack::sim
