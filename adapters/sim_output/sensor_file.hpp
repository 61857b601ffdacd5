#pragma once
// Sensor description files (YAML, config/sensors/*.yaml) -> sim::SensorDescription.
//
// Layout (every key is checked: an unknown key is an error, so a typo never passes silently):
//   name: seed-2deg
//   detector:            # core/sim/detector.hpp DetectorSpec, same key names
//     width_px, height_px, pixel_pitch_um, bit_depth, gain_e_per_adu, read_noise_e,
//     full_well_e, psf_sigma_px                                   (required)
//     dark_current_e_per_s, bias_adu, psf_halo_sigma_px, psf_halo_fraction,
//     hot_pixel_fraction, hot_pixel_current_e_per_s, hot_pixel_seed,
//     hot_pixel_current_max_e_per_s, spike_pixel_fraction, spike_min_e, spike_max_e (optional)
//   optics:
//     focal_length_mm  OR  fov_deg (across the detector width)     (one required)
//     zero_point_e_per_s   electrons/s from a V = 0 star           (required)
//     magnitude_limit      faintest star rendered, V               (required)
//   sky:
//     mag_per_arcsec2      sky background (optional, default 21)
//   exposure_s             default exposure (optional, default 0.1)
//   true_model:            (optional; default the nominal physical model)
//     type: affine6 | poly14 | physical
//     <parameter>: value   by the names of core/calib/sensor_models.hpp, read by the one
//                          sensor-model reader (adapters/config/sensor_model_yaml.hpp): an
//                          angle <base>_rad is given in radians, or in arcsec as
//                          <base>_arcsec; parameters not given keep their nominal value.

#include <filesystem>

#include "core/sim/sensor_description.hpp"

namespace startrack::sim_output {

// Reads and validates a sensor file. Throws InputError naming the file, the key (with the
// line, adapters/config/yaml_reader.hpp) for a missing, negative, non-numeric, unknown or
// impossible value, and for an unreadable file.
sim::SensorDescription load_sensor_description(const std::filesystem::path& path);

// The same from YAML text; `source` names it in messages.
sim::SensorDescription parse_sensor_description(const std::string& yaml_text,
                                                const std::string& source);

}  // namespace startrack::sim_output
