#pragma once
// A known Attitude per sequence number, every field set and most varying with it (enums
// cycle through their values, strings reach their bounds), and the "raw" JSON of a sample:
// the IDL member names with the values exactly as on the wire (radians, ns, enum numbers).
// The Fast DDS subscriber prints the same raw JSON from its own types.

#include <cmath>
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/timestamp.hpp"
#include "adapters/dds/topic_traits.hpp"

namespace startrack::dds::test {

inline Attitude attitude_pattern(const std::string& sensor_id, std::uint64_t seq) {
  Attitude a{};
  copy_bounded(a.sensor_id, sensor_id);
  a.sequence = seq;
  const auto k = static_cast<double>(seq);
  a.frame_time = timestamp_from_utc_posix_ns(1'797'000'000'000'000'000LL +
                                             static_cast<std::int64_t>(seq) * 50'000'000);
  a.time_source = static_cast<startrack_FrameTimeSource>(seq % 4);
  a.time_sigma_s = 1e-4 + 1e-7 * k;
  a.status = static_cast<startrack_AttitudeStatus>(seq % 4);
  a.mode = static_cast<startrack_AttitudeMode>(seq % 2);
  // A unit quaternion, scalar first, w >= 0, turning with the sequence.
  const double angle = 0.01 * k, n = std::sqrt(1.0 + 4.0 + 9.0);
  a.q_base_from_icrs[0] = std::cos(angle / 2);
  a.q_base_from_icrs[1] = std::sin(angle / 2) * 1.0 / n;
  a.q_base_from_icrs[2] = std::sin(angle / 2) * -2.0 / n;
  a.q_base_from_icrs[3] = std::sin(angle / 2) * 3.0 / n;
  for (int i = 0; i < 9; ++i)
    a.covariance_rad2[i] = (i % 4 == 0 ? 2.3e-10 : -1.7e-12 * i) * (1 + k);
  a.boresight_ra_rad = std::fmod(0.3 + 0.001 * k, 6.283185307179586);
  a.boresight_dec_rad = -0.4 + 1e-5 * k;
  a.boresight_roll_rad = 2.9 - 1e-4 * k;
  a.sigma_cross_boresight_rad = 9.7e-6;
  a.sigma_roll_rad = 6.1e-5;
  a.local_level_valid = seq % 3 != 0;
  a.yaw_rad = 1.1 + 1e-3 * k;
  a.pitch_rad = -0.012;
  a.roll_rad = 0.034;
  a.sigma_yaw_rad = 1.2e-4;
  a.sigma_pitch_rad = 1.3e-5;
  a.sigma_roll_level_rad = 1.4e-5;
  a.stars_extracted = static_cast<std::uint32_t>(40 + seq % 7);
  a.stars_matched = static_cast<std::uint32_t>(30 + seq % 5);
  a.residual_rms_rad = 4.4e-6 + 1e-9 * k;
  a.false_match_probability = 1e-12 * (1 + k);
  copy_bounded(a.calibration_id, "cal-20261213T140000Z-" + std::to_string(1000000 + seq) +
                                     "-abcdefghijk");  // 40 bytes: at the bound
  copy_bounded(a.sensor_model, seq % 2 == 0 ? "physical" : "poly14");
  a.latency_ns = 10'000'000 + static_cast<std::int64_t>(seq) * 1000;
  copy_bounded(a.reason, std::string(96, static_cast<char>('a' + seq % 26)));  // at the bound
  return a;
}

inline nlohmann::json attitude_raw_json(const Attitude& a) {
  nlohmann::json cov = nlohmann::json::array();
  for (double c : a.covariance_rad2) cov.push_back(c);
  return {{"sensor_id", to_string(a.sensor_id)},
          {"sequence", a.sequence},
          {"frame_time",
           {{"utc_posix_ns", a.frame_time.utc_posix_ns}, {"tai_ns", a.frame_time.tai_ns}}},
          {"time_source", static_cast<int>(a.time_source)},
          {"time_sigma_s", a.time_sigma_s},
          {"status", static_cast<int>(a.status)},
          {"mode", static_cast<int>(a.mode)},
          {"q_base_from_icrs",
           {a.q_base_from_icrs[0], a.q_base_from_icrs[1], a.q_base_from_icrs[2],
            a.q_base_from_icrs[3]}},
          {"covariance_rad2", cov},
          {"boresight_ra_rad", a.boresight_ra_rad},
          {"boresight_dec_rad", a.boresight_dec_rad},
          {"boresight_roll_rad", a.boresight_roll_rad},
          {"sigma_cross_boresight_rad", a.sigma_cross_boresight_rad},
          {"sigma_roll_rad", a.sigma_roll_rad},
          {"local_level_valid", a.local_level_valid},
          {"yaw_rad", a.yaw_rad},
          {"pitch_rad", a.pitch_rad},
          {"roll_rad", a.roll_rad},
          {"sigma_yaw_rad", a.sigma_yaw_rad},
          {"sigma_pitch_rad", a.sigma_pitch_rad},
          {"sigma_roll_level_rad", a.sigma_roll_level_rad},
          {"stars_extracted", a.stars_extracted},
          {"stars_matched", a.stars_matched},
          {"residual_rms_rad", a.residual_rms_rad},
          {"false_match_probability", a.false_match_probability},
          {"calibration_id", to_string(a.calibration_id)},
          {"sensor_model", to_string(a.sensor_model)},
          {"latency_ns", a.latency_ns},
          {"reason", to_string(a.reason)}};
}

}  // namespace startrack::dds::test
