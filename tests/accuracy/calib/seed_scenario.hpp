#pragma once
// The seed's simulated calibration experiment (Tang, Li, Xu 2015; docs/calibration.md), shared
// by bench/calib/seed_experiment (the full report), tests/accuracy/calib (the targets) and
// tests/unit/daemon_calibration (the daemon's manager on the same sky):
//
//   the seed's 2 deg x 2 deg, 1024^2 px, ~7"/px sensor (config/sensors/seed-2deg.yaml) with a
//   TRUE physical model: +0.08 % focal length, principal point 4 px off, k1 = 2 (0.9 px at
//   the corners), p1/p2, a 120"/-80" tilt and 200" about the boresight (plus a design tilt
//   about base x for a channel mounted off the zenith); the site E 121 23'40" N 38 31'20",
//   50 m, and 2013-12-14 12:00 UTC; a leveled, north-aligned base.
//
// Measured stars = the simulator's exact truth positions (core/sim compute_scene) plus
// Gaussian centroid noise: no rendering, extraction or identification (tested elsewhere).

#include <cstdint>
#include <map>
#include <random>
#include <string>

#include "core/astro/site.hpp"
#include "core/astro/time_scales.hpp"
#include "core/attitude/frames.hpp"
#include "core/calib/calibration_data.hpp"
#include "core/calib/sensor_model.hpp"
#include "core/sim/sensor_description.hpp"
#include "core/sim/sky_scene.hpp"

namespace startrack::calib::seed {

// The seed's sensor with the true model above; `magnitude_limit` sets how many stars a frame
// holds (about 20: V 4.7 on core/sim's synthetic sky, ~9.4 on the real catalog).
sim::SensorDescription seed_sensor(double design_tilt_rad, double magnitude_limit);

// The model the engineer starts from: the design (nominal optics, channel tilt by design).
SensorModel design_model(const sim::SensorDescription& sensor, double design_tilt_rad);

astro::Site seed_site();  // E 121 23'40" N 38 31'20", 50 m

// 2013-12-14 12:00 UTC + `hours`.
astro::TwoPartJd seed_utc(double hours_after_12);

// The catalog astrometry of the stars around the TRUE centre ray of a simulated frame (a
// channel may be mounted off the base's -z), by id; ids seen more than once (ambiguous in
// the star source) are left out.
std::map<std::uint32_t, sim::SkyStar> stars_about_centre(const sim::StarSource& stars,
                                                         const sim::SensorDescription& sensor,
                                                         const sim::SceneTruth& truth);

struct LeadingFrameSpec {
  astro::Site site;
  astro::TwoPartJd utc;
  astro::Weather true_weather;  // the simulation's refraction
  astro::Weather fit_weather;   // the references' refraction (pressure 0 = none)
  double sigma_px = 0.1;        // Gaussian centroid noise per axis
  std::string name = "sim";
  frames::BaseAngles base{};  // the base to local NED (the frame's known ned_from_base)
};

// One leading-mode frame (observed ENU references, ned_from_base of spec.base): truth at the
// site and time, the noise drawn from `rng` (x then y per star, in truth order). The truth of
// the frame goes to `truth_out` when given.
CalibrationFrame leading_frame(const sim::StarSource& stars, const sim::SensorDescription& sensor,
                               const LeadingFrameSpec& spec, std::mt19937_64& rng,
                               sim::SceneTruth* truth_out = nullptr);

}  // namespace startrack::calib::seed
