#pragma once
// Shared fixtures of the frame-source tests: a small sensor (fast to render), the seed's site
// and time, and a scratch folder removed at the end of the test.

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "core/astro/site.hpp"
#include "core/common/units.hpp"
#include "core/sim/sensor_description.hpp"

namespace startrack::plugins::testing {

// 256 x 256 px, 2 deg across (28"/px), stars to V = 10.5, a distorted physical true model.
inline sim::SensorDescription small_sensor() {
  sim::SensorDescription s;
  s.name = "test-small-2deg";
  s.detector.width_px = 256;
  s.detector.height_px = 256;
  s.detector.pixel_pitch_um = 5.5;
  s.detector.bit_depth = 16;
  s.detector.gain_e_per_adu = 0.5;
  s.detector.read_noise_e = 5.0;
  s.detector.dark_current_e_per_s = 1.0;
  s.detector.full_well_e = 200000.0;
  s.detector.bias_adu = 100.0;
  s.detector.psf_sigma_px = 1.0;
  s.optics.focal_length_mm = 128.0 / std::tan(deg_to_rad(1.0)) * 5.5e-3;
  s.optics.zero_point_e_per_s = 1.5e7;
  s.optics.magnitude_limit = 10.5;
  s.exposure_s = 0.1;
  const double f = s.focal_length_px();
  s.true_model_type = calib::SensorModelType::kPhysical;
  s.true_model_params = {f * 1.0008,
                         f * 1.0008,
                         128.6,
                         127.2,
                         0.35,
                         -2.0,
                         10.0,
                         2e-5,
                         -3e-5,
                         arcsec_to_rad(120.0),
                         arcsec_to_rad(-80.0),
                         arcsec_to_rad(200.0)};
  return s;
}

// The same sensor as a sensor file (adapters/sim_output/sensor_file.hpp).
inline std::string small_sensor_yaml() {
  return R"(name: test-small-2deg
detector:
  width_px: 256
  height_px: 256
  pixel_pitch_um: 5.5
  bit_depth: 16
  gain_e_per_adu: 0.5
  read_noise_e: 5.0
  full_well_e: 200000
  bias_adu: 100
  psf_sigma_px: 1.0
optics:
  fov_deg: 2.0
  zero_point_e_per_s: 1.5e7
  magnitude_limit: 10.5
exposure_s: 0.1
)";
}

// The seed's experiment site: E 121 23'40", N 38 31'20", 50 m.
inline astro::Site seed_site() {
  return astro::make_site_deg(121.0 + 23.0 / 60 + 40.0 / 3600, 38.0 + 31.0 / 60 + 20.0 / 3600, 50.0,
                              "test");
}

// 2013-12-14T12:00:00Z as POSIX nanoseconds.
inline std::int64_t seed_utc_ns() {
  return 1387022400LL * 1'000'000'000LL;
}

// A fresh folder under the system temp dir, removed when the object goes.
class ScratchDir {
 public:
  ScratchDir() {
    std::random_device device;
    path_ = std::filesystem::temp_directory_path() /
            ("startrack-plugins-" + std::to_string(device()) + std::to_string(device()));
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path write(const std::string& name, const std::string& text) const {
    const std::filesystem::path p = path_ / name;
    std::ofstream(p) << text;
    return p;
  }

 private:
  std::filesystem::path path_;
};

}  // namespace startrack::plugins::testing
