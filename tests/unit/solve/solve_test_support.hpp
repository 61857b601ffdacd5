#pragma once
// Shared fixtures of the solver and pipeline tests: a 10 deg sensor with a distorted, tilted
// true model, a synthetic sky, its pattern database, and rendered frames with exact truth.

#include <cmath>
#include <cstdint>
#include <vector>

#include "core/astro/places.hpp"
#include "core/astro/time_scales.hpp"
#include "core/common/units.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/image/image.hpp"
#include "core/sim/sky_scene.hpp"
#include "core/sim/synthetic_sky.hpp"

namespace startrack::solve::testing {

// A 10 deg, 1024 x 1024 sensor (~35"/px) with a distorted, tilted true model.
inline sim::SensorDescription wide_sensor() {
  sim::SensorDescription s;
  s.name = "test-wide-10deg";
  s.detector.width_px = 1024;
  s.detector.height_px = 1024;
  s.detector.pixel_pitch_um = 5.5;
  s.detector.bit_depth = 16;
  s.detector.gain_e_per_adu = 0.5;
  s.detector.read_noise_e = 5.0;
  s.detector.dark_current_e_per_s = 2.0;
  s.detector.full_well_e = 30000.0;
  s.detector.bias_adu = 200.0;
  s.detector.psf_sigma_px = 1.0;
  s.optics.focal_length_mm = 512.0 / std::tan(deg_to_rad(5.0)) * 5.5e-3;
  s.optics.zero_point_e_per_s = 2.0e6;
  s.optics.magnitude_limit = 7.0;
  s.exposure_s = 0.1;
  s.sky_mag_per_arcsec2 = 20.5;
  const double f = s.focal_length_px();
  // fx, fy, cx, cy, k1, k2, k3, p1, p2, rx, ry, rz (core/calib/sensor_models.hpp Physical)
  s.true_model_type = calib::SensorModelType::kPhysical;
  s.true_model_params = {f * 1.002,
                         f * 1.002,
                         513.0,
                         509.0,
                         -0.05,
                         0.0,
                         0.0,
                         1e-5,
                         0.0,
                         arcsec_to_rad(60.0),
                         arcsec_to_rad(30.0),
                         arcsec_to_rad(-90.0)};
  return s;
}

inline sim::StarSource sky() {
  return sim::synthetic_sky({0.4, 1.5, 7.0, 7});
}

inline const ident::PatternDatabase& database() {
  static const ident::PatternDatabase db = [] {
    std::vector<ident::DatabaseStarInput> stars;
    for (const sim::SkyStar& s : sky()(Eigen::Vector3d::UnitZ(), kPi, 7.0)) {
      ident::DatabaseStarInput in;
      in.icrs_unit = astro::unit_vector({s.astrometry.ra_rad, s.astrometry.dec_rad});
      in.vmag = s.vmag;
      in.astrometry = s.astrometry;
      in.catalog_id = s.id;
      in.catalog_index = s.id;
      stars.push_back(in);
    }
    ident::DatabaseBuildOptions options;
    options.fov_min_rad = deg_to_rad(8.0);
    options.fov_max_rad = deg_to_rad(12.0);
    options.mag_limit = 7.0;
    return ident::PatternDatabase::from_image(
        ident::build_pattern_database(stars, options, "synthetic"), "synthetic test database");
  }();
  return db;
}

struct RenderedFrame {
  sim::SceneTruth truth;
  image::Image pixels;
};

inline RenderedFrame render(double ra_deg, double dec_deg, double roll_deg, std::uint64_t seed) {
  const sim::SensorDescription sensor = wide_sensor();
  sim::SceneSpec spec;
  sim::IcrsPointing pointing;
  pointing.sky = {deg_to_rad(ra_deg), deg_to_rad(dec_deg), deg_to_rad(roll_deg)};
  pointing.utc = astro::utc_from_calendar(2026, 12, 13, 20, 0, 0.0, "test");
  spec.pointing = pointing;
  spec.seed = seed;
  RenderedFrame f;
  f.truth = sim::compute_scene(sensor, spec, sky());
  f.pixels = sim::render_scene(sensor, f.truth);
  return f;
}

}  // namespace startrack::solve::testing
