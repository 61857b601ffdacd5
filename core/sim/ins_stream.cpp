#include "core/sim/ins_stream.hpp"

#include <cmath>
#include <random>

#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::sim {
namespace {

void check(bool ok, std::string_view what, double value, std::string_view problem) {
  if (!ok) throw_bad_value(what, value, "INS simulation", problem);
}

double wrap_two_pi(double a) {
  a = std::fmod(a, kTwoPi);
  if (a < 0.0) a += kTwoPi;
  return a >= kTwoPi ? 0.0 : a;
}

}  // namespace

std::vector<InsSample> simulate_ins(const SkySequence& sequence, const InsSpec& spec,
                                    std::int64_t t0_ns, std::int64_t t1_ns) {
  check(spec.rate_hz > 0.0 && spec.rate_hz <= 2000.0, "INS rate (Hz)", spec.rate_hz,
        "must be in (0, 2000]");
  check(spec.roll_pitch_noise_rad >= 0.0 && std::isfinite(spec.roll_pitch_noise_rad),
        "INS roll/pitch noise (rad)", spec.roll_pitch_noise_rad, "must be finite and >= 0");
  check(spec.heading_noise_rad >= 0.0 && std::isfinite(spec.heading_noise_rad),
        "INS heading noise (rad)", spec.heading_noise_rad, "must be finite and >= 0");
  check(spec.latency_s >= 0.0 && spec.latency_s <= 1.0, "INS latency (s)", spec.latency_s,
        "must be in [0, 1]");
  for (const double b : {spec.bias.yaw_rad, spec.bias.pitch_rad, spec.bias.roll_rad}) {
    check(std::isfinite(b), "INS bias (rad)", b, "must be finite");
  }
  check(t1_ns >= t0_ns, "INS end time (ns after the start)", static_cast<double>(t1_ns - t0_ns),
        "must not be negative");
  const double span_s = static_cast<double>(t1_ns - t0_ns) * 1e-9;
  const double count = std::floor(span_s * spec.rate_hz + 1e-9) + 1.0;
  check(count <= 1e7, "INS sample count", count, "exceeds 10^7: shorten the span or the rate");
  if (!sequence.base_angles_at(t0_ns)) {
    throw InputError("INS simulation: the sky sequence has no site, so no base attitude to NED");
  }

  std::mt19937_64 rng(spec.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto latency_ns = static_cast<std::int64_t>(std::llround(spec.latency_s * 1e9));
  std::vector<InsSample> samples;
  samples.reserve(static_cast<std::size_t>(count));
  for (std::int64_t k = 0; k < static_cast<std::int64_t>(count); ++k) {
    InsSample s;
    s.utc_ns = t0_ns +
               static_cast<std::int64_t>(std::llround(static_cast<double>(k) * 1e9 / spec.rate_hz));
    if (s.utc_ns > t1_ns) break;
    s.truth_at_stamp = *sequence.base_angles_at(s.utc_ns);
    const frames::BaseAngles seen = *sequence.base_angles_at(s.utc_ns - latency_ns);
    // Draws in a fixed order (yaw, pitch, roll) so a seed gives the same stream.
    const double n_yaw = normal(rng), n_pitch = normal(rng), n_roll = normal(rng);
    s.measured.yaw_rad =
        wrap_two_pi(seen.yaw_rad + spec.bias.yaw_rad + spec.heading_noise_rad * n_yaw);
    s.measured.pitch_rad =
        seen.pitch_rad + spec.bias.pitch_rad + spec.roll_pitch_noise_rad * n_pitch;
    s.measured.roll_rad = seen.roll_rad + spec.bias.roll_rad + spec.roll_pitch_noise_rad * n_roll;
    s.sigma_rad = {spec.roll_pitch_noise_rad, spec.roll_pitch_noise_rad, spec.heading_noise_rad};
    samples.push_back(s);
  }
  return samples;
}

}  // namespace startrack::sim
