#include "tests/accuracy/calib/ship_scenario.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "core/astro/posix_time.hpp"
#include "core/attitude/base_attitude_series.hpp"
#include "core/attitude/frames.hpp"
#include "core/attitude/mounting.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/sim/ins_stream.hpp"
#include "core/sim/sky_sequence.hpp"
#include "core/sim/synthetic_sky.hpp"
#include "tests/accuracy/calib/seed_scenario.hpp"

namespace startrack::calib::seed {

ShipScenario ship_scenario(const ShipSpec& spec_in) {
  const double duration_s = spec_in.frames / spec_in.rate_hz;
  // The head: the seed's sensor, its installation error in the true model's rotation.
  ShipScenario out;
  out.sensor = seed_sensor(0.0, 4.7);
  sim::SensorDescription& sensor = out.sensor;
  const Eigen::Vector3d installation_rad(arcsec_to_rad(6 * 60.0), arcsec_to_rad(-5 * 60.0),
                                         arcsec_to_rad(8 * 60.0));
  sensor.true_model_params[9] = installation_rad.x();
  sensor.true_model_params[10] = installation_rad.y();
  sensor.true_model_params[11] = installation_rad.z();
  out.mounting = frames::base_from_head_of({deg_to_rad(60.0), deg_to_rad(135.0), deg_to_rad(37.0)},
                                           "the ship scenario's mounting");
  sensor.base_from_head = out.mounting;

  // The ship.
  sim::SequenceSpec spec;
  spec.site = seed_site();
  spec.epoch_utc_ns = astro::posix_ns_from_utc(seed_utc(-3.0));
  spec.motion.profile = sim::MotionProfile::kShip;
  spec.motion.heading_rad = deg_to_rad(30.0);
  spec.motion.roll_amplitude_rad = deg_to_rad(10.0);
  spec.motion.roll_period_s = 9.0;
  spec.motion.pitch_amplitude_rad = deg_to_rad(3.0);
  spec.motion.pitch_period_s = 7.0;
  spec.motion.turns = {{duration_s / 3.0, 60.0, deg_to_rad(90.0)},
                       {2.0 * duration_s / 3.0, 60.0, deg_to_rad(90.0)}};
  const sim::StarSource stars = sim::synthetic_sky({});
  const sim::SkySequence sequence(sensor, stars, spec);

  // The INS and its series (the whole run kept: a file's worth).
  sim::InsSpec ins;
  ins.rate_hz = 50.0;
  ins.roll_pitch_noise_rad = deg_to_rad(0.01) * spec_in.noise_scale;
  ins.heading_noise_rad = deg_to_rad(0.05) * spec_in.noise_scale;
  ins.latency_s = spec_in.latency_s;
  ins.seed = spec_in.seed;
  const std::int64_t t0 = spec.epoch_utc_ns;
  const std::int64_t t1 = t0 + static_cast<std::int64_t>((duration_s + 2.0) * 1e9);
  const std::vector<sim::InsSample> samples = sim::simulate_ins(sequence, ins, t0, t1);
  attitude::BaseAttitudeLimits limits;
  limits.max_span_s = duration_s + 10.0;
  limits.max_samples = samples.size() + 2;
  limits.max_age_s = duration_s + 10.0;
  attitude::BaseAttitudeSeries series(limits);
  for (const sim::InsSample& s : samples) {
    attitude::BaseAttitudeSample b;
    b.utc_ns = s.utc_ns;
    b.q_ned_from_base = Eigen::Quaterniond(frames::ned_from_base_of(s.measured));
    b.sigma_rad = s.sigma_rad;  // roll, pitch, yaw ~ base x, y, z
    b.source = "sim-ins";
    const attitude::SampleResult r = series.add(b, std::numeric_limits<std::int64_t>::max());
    if (r.refusal != attitude::SampleRefusal::kNone) throw InputError(r.reason);
  }

  // The frames: truth from the ship's attitude at mid-exposure, base attitude from the INS.
  std::mt19937_64 rng(spec_in.seed);
  for (int k = 0; k < spec_in.frames; ++k) {
    const std::int64_t t =
        t0 + static_cast<std::int64_t>(std::llround((1.0 + k / spec_in.rate_hz) * 1e9));
    LeadingFrameSpec f;
    f.site = *spec.site;
    f.utc = astro::utc_from_posix_ns(t);
    f.sigma_px = 0.05;
    f.name = "frame " + std::to_string(k);
    f.base = *sequence.base_angles_at(t);
    CalibrationFrame frame = leading_frame(stars, sensor, f, rng);
    const attitude::LookupResult looked = series.smoothed_at(t, spec_in.half_window_s);
    if (!looked.reference) throw InputError(frame.name + ": " + looked.reason);
    frame.ned_from_base = looked.reference->ned_from_base;
    frame.base_rate_rad_s = looked.reference->rate_base_rad_s;
    frame.base_covariance_rad2 = looked.reference->covariance_rad2;
    out.largest_rate_rad_s =
        std::max(out.largest_rate_rad_s, looked.reference->rate_base_rad_s.norm());
    if (frame.stars.size() >= 3) out.frames.push_back(std::move(frame));
  }

  return out;
}

}  // namespace startrack::calib::seed
