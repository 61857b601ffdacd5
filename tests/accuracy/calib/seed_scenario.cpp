#include "tests/accuracy/calib/seed_scenario.hpp"

#include <cmath>

#include "core/astro/places.hpp"
#include "core/astro/sidereal.hpp"
#include "core/common/units.hpp"

namespace startrack::calib::seed {

sim::SensorDescription seed_sensor(double design_tilt_rad, double magnitude_limit) {
  sim::SensorDescription s;
  s.name = "seed-2deg";
  s.detector.width_px = 1024;
  s.detector.height_px = 1024;
  s.detector.pixel_pitch_um = 5.5;
  s.detector.bit_depth = 16;
  s.detector.gain_e_per_adu = 0.5;
  s.detector.read_noise_e = 5.0;
  s.detector.full_well_e = 30000;
  s.detector.psf_sigma_px = 1.0;
  s.optics.focal_length_mm = 512.0 / std::tan(deg_to_rad(1.0)) * 5.5e-3;
  s.optics.zero_point_e_per_s = 1.5e7;
  s.optics.magnitude_limit = magnitude_limit;
  s.true_model_type = SensorModelType::kPhysical;
  s.true_model_params = {29356.0,
                         29358.0,
                         515.3,
                         508.1,
                         2.0,
                         0.0,
                         0.0,
                         2e-5,
                         -3e-5,
                         design_tilt_rad + arcsec_to_rad(120.0),
                         arcsec_to_rad(-80.0),
                         arcsec_to_rad(200.0)};
  return s;
}

SensorModel design_model(const sim::SensorDescription& sensor, double design_tilt_rad) {
  auto p = Physical::nominal_params(sensor.nominal_geometry());
  p[9] = design_tilt_rad;
  return SensorModel(SensorModelType::kPhysical, sensor.nominal_geometry(),
                     std::vector<double>(p.begin(), p.end()), "design");
}

astro::Site seed_site() {
  return astro::make_site_deg(121.0 + 23.0 / 60 + 40.0 / 3600, 38.0 + 31.0 / 60 + 20.0 / 3600, 50.0,
                              "seed site");
}

astro::TwoPartJd seed_utc(double hours_after_12) {
  astro::TwoPartJd t = astro::utc_from_calendar(2013, 12, 14, 12, 0, 0.0, "seed experiment");
  t.jd2 += hours_after_12 / 24.0;
  return t;
}

std::map<std::uint32_t, sim::SkyStar> stars_about_centre(const sim::StarSource& stars,
                                                         const sim::SensorDescription& sensor,
                                                         const sim::SceneTruth& truth) {
  const SensorModel model = sensor.true_model();
  const auto centre_base = model.pixel_to_base_direction(
      {model.geometry().centre_x_px(), model.geometry().centre_y_px()});
  const Eigen::Vector3d centre =
      truth.base_from_icrs.transpose() * truth.base_from_head * *centre_base;
  std::map<std::uint32_t, sim::SkyStar> by_id;
  std::map<std::uint32_t, int> count;
  for (const sim::SkyStar& s : stars(centre, deg_to_rad(2.5), sensor.optics.magnitude_limit)) {
    by_id[s.id] = s;
    ++count[s.id];
  }
  for (const auto& [id, n] : count) {
    if (n != 1) by_id.erase(id);
  }
  return by_id;
}

CalibrationFrame leading_frame(const sim::StarSource& stars, const sim::SensorDescription& sensor,
                               const LeadingFrameSpec& spec, std::mt19937_64& rng,
                               sim::SceneTruth* truth_out) {
  sim::SitePointing pointing;
  pointing.site = spec.site;
  pointing.utc = spec.utc;
  pointing.weather = spec.true_weather;
  pointing.base = spec.base;
  sim::SceneSpec scene;
  scene.pointing = pointing;
  const sim::SceneTruth truth = sim::compute_scene(sensor, scene, stars);
  if (truth_out != nullptr) *truth_out = truth;
  const std::map<std::uint32_t, sim::SkyStar> by_id = stars_about_centre(stars, sensor, truth);
  const astro::TimeScales ts = astro::time_scales_from_utc(spec.utc, 0.0, "DUT1");
  const astro::ObservedPlaces places(ts, spec.site, spec.fit_weather);
  CalibrationFrame f;
  f.name = spec.name;
  f.reference_frame = ReferenceFrame::kObservedEnu;
  f.utc = spec.utc;
  f.site = spec.site;
  f.weather = spec.fit_weather;
  f.ned_from_base = frames::ned_from_base_of(spec.base);
  f.local_era_rad = astro::earth_rotation_angle_rad(ts) + spec.site.longitude_rad;
  std::normal_distribution<double> noise(0.0, spec.sigma_px);
  for (const sim::TruthStar& t : truth.stars) {
    if (!t.on_detector) continue;
    const auto it = by_id.find(t.id);
    if (it == by_id.end()) continue;
    MatchedStar m;
    m.catalog_id = t.id;
    m.vmag = t.vmag;
    m.x_px = t.x_px + noise(rng);
    m.y_px = t.y_px + noise(rng);
    m.sigma_px = spec.sigma_px;
    m.reference_unit = astro::east_north_up(places.observe(it->second.astrometry));
    f.stars.push_back(m);
  }
  return f;
}

}  // namespace startrack::calib::seed
