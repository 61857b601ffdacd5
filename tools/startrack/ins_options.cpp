#include "tools/startrack/ins_options.hpp"

#include <Eigen/Geometry>

#include "core/attitude/frames.hpp"
#include "core/common/units.hpp"

namespace startrack::cli {
namespace {

// "--PREFIXNAME-UNIT" and, with aliases, also "--PREFIXNAME".
std::string names(const std::string& prefix, const std::string& name, const std::string& unit,
                  bool aliases) {
  std::string n = "--" + prefix + name + "-" + unit;
  if (aliases) n += ",--" + prefix + name;
  return n;
}

}  // namespace

void add_ins_options(CLI::App& c, InsOptions& o, const std::string& prefix,
                     const std::string& help_prefix, bool aliases) {
  const std::string& h = help_prefix;
  c.add_option(names(prefix, "rate", "hz", aliases), o.rate_hz, h + "INS output rate, Hz")
      ->capture_default_str();
  c.add_option(names(prefix, "roll-pitch-noise", "deg", aliases), o.roll_pitch_noise_deg,
               h + "INS 1-sigma white noise of roll and pitch, deg")
      ->capture_default_str();
  c.add_option(names(prefix, "heading-noise", "deg", aliases), o.heading_noise_deg,
               h + "INS 1-sigma white noise of heading, deg")
      ->capture_default_str();
  c.add_option(names(prefix, "heading-bias", "deg", aliases), o.heading_bias_deg,
               h + "INS heading bias (added to every heading), deg")
      ->capture_default_str();
  c.add_option(names(prefix, "pitch-bias", "deg", aliases), o.pitch_bias_deg,
               h + "INS pitch bias, deg")
      ->capture_default_str();
  c.add_option(names(prefix, "roll-bias", "deg", aliases), o.roll_bias_deg,
               h + "INS roll bias, deg")
      ->capture_default_str();
  c.add_option(names(prefix, "latency", "ms", aliases), o.latency_ms,
               h + "INS latency, ms: a sample stamped t describes the ship at t - latency")
      ->capture_default_str();
}

sim::InsSpec ins_spec_of(const InsOptions& o, std::uint64_t seed) {
  sim::InsSpec spec;
  spec.rate_hz = o.rate_hz;
  spec.roll_pitch_noise_rad = deg_to_rad(o.roll_pitch_noise_deg);
  spec.heading_noise_rad = deg_to_rad(o.heading_noise_deg);
  spec.bias = {deg_to_rad(o.heading_bias_deg), deg_to_rad(o.pitch_bias_deg),
               deg_to_rad(o.roll_bias_deg)};
  spec.latency_s = 1e-3 * o.latency_ms;
  spec.seed = seed;
  return spec;
}

ins_file::InsRecord ins_record_of(const sim::InsSample& s, const std::string& source) {
  ins_file::InsRecord r;
  r.sample.utc_ns = s.utc_ns;
  r.sample.q_ned_from_base = Eigen::Quaterniond(frames::ned_from_base_of(s.measured));
  r.sample.sigma_rad = s.sigma_rad;  // roll, pitch, yaw = about base x, y, z
  r.sample.source = source;
  r.truth = s.truth_at_stamp;
  return r;
}

}  // namespace startrack::cli
