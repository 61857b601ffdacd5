#pragma once
// Fully populated samples of every type, every field a distinct value, for round trips.

#include <cstring>
#include <string>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/timestamp.hpp"
#include "adapters/dds/topic_traits.hpp"

namespace startrack::dds::test {

inline Attitude make_attitude(const std::string& sensor_id, std::uint64_t sequence) {
  Attitude a{};
  copy_bounded(a.sensor_id, sensor_id);
  a.sequence = sequence;
  a.frame_time = timestamp_from_utc_posix_ns(1'800'000'000'123'456'789LL +
                                             static_cast<std::int64_t>(sequence) * 100'000'000);
  a.time_source = startrack_TIME_PTP;
  a.time_sigma_s = 1.5e-4;
  a.status = startrack_ATTITUDE_DEGRADED;
  a.mode = startrack_MODE_TRACKING;
  const double q[4] = {0.5, -0.5, 0.5, 0.5 + 1e-9 * static_cast<double>(sequence)};
  std::memcpy(a.q_base_from_icrs, q, sizeof q);
  for (int k = 0; k < 9; ++k)
    a.covariance_rad2[k] = 1e-10 * (k + 1) + 1e-15 * static_cast<double>(sequence);
  a.boresight_ra_rad = 1.25;
  a.boresight_dec_rad = -0.75;
  a.boresight_roll_rad = 3.0;
  a.sigma_cross_boresight_rad = 1e-5;
  a.sigma_roll_rad = 7e-5;
  a.local_level_valid = true;
  a.yaw_rad = 0.1;
  a.pitch_rad = -0.02;
  a.roll_rad = 0.03;
  a.sigma_yaw_rad = 2e-4;
  a.sigma_pitch_rad = 3e-5;
  a.sigma_roll_level_rad = 4e-5;
  a.stars_extracted = 41;
  a.stars_matched = 37;
  a.residual_rms_rad = 4.8e-6;
  a.false_match_probability = 1e-12;
  copy_bounded(a.calibration_id, "cal-20261213T120000Z-0123456789abcdef");
  copy_bounded(a.sensor_model, "physical");
  a.latency_ns = 12'345'678;
  copy_bounded(a.reason, "residuals 3.1 sigma above the model");
  return a;
}

inline CalibrationRequest make_request(const std::string& sensor_id, const std::string& id) {
  CalibrationRequest r{};
  copy_bounded(r.sensor_id, sensor_id);
  copy_bounded(r.request_id, id);
  copy_bounded(r.requester, "operator@bridge");
  r.mode = startrack_CALIBRATION_LEADING;
  copy_bounded(r.model, "poly14");
  r.frames = 120;
  r.duration_s = 0.0;
  r.site_override = true;
  r.site_lon_rad = -0.0731;
  r.site_lat_rad = 0.8901;
  r.site_height_m = 31.5;
  r.weather_override = true;
  r.pressure_hpa = 1013.25;
  r.temperature_c = 11.5;
  r.relative_humidity = 0.62;
  r.dut1_s = -0.125;
  r.dry_run = true;
  return r;
}

inline CalibrationStatus make_status(const std::string& sensor_id, const std::string& id,
                                     startrack_CalibrationState state) {
  CalibrationStatus s{};
  copy_bounded(s.sensor_id, sensor_id);
  copy_bounded(s.request_id, id);
  s.state = state;
  s.progress = 0.25F;
  s.frames_collected = 30;
  s.frames_wanted = 120;
  s.stars_used = 2900;
  s.stars_rejected = 14;
  s.rms_in_sample_rad = 2.1e-6;
  s.rms_out_of_sample_rad = 2.4e-6;
  s.rms_before_rad = 9.7e-5;
  copy_bounded(s.calibration_id_in_use, "cal-old");
  copy_bounded(s.calibration_id_new, "cal-new");
  copy_bounded(s.model, "poly14");
  s.time = timestamp_from_utc_posix_ns(1'800'000'000'000'000'000LL);
  copy_bounded(s.reason, "ok");
  return s;
}

inline SensorHealth make_health(const std::string& sensor_id) {
  SensorHealth h{};
  copy_bounded(h.sensor_id, sensor_id);
  h.time = timestamp_from_utc_posix_ns(1'800'000'001'000'000'000LL);
  copy_bounded(h.source, "aravis");
  h.camera_state = startrack_CAMERA_RECONNECTING;
  copy_bounded(h.camera_detail, "control lost");
  h.frames_received = 1001;
  h.frames_processed = 1000;
  h.frames_valid = 990;
  h.dropped_queue_full = 1;
  h.dropped_incomplete = 2;
  h.dropped_timeout = 3;
  h.dropped_other = 4;
  h.camera_losses = 5;
  h.reconnections = 6;
  h.frame_rate_hz = 10.0;
  h.solve_rate_hz = 9.9;
  h.latency_p50_s = 0.011;
  h.latency_p95_s = 0.019;
  h.latency_p99_s = 0.025;
  h.latency_max_s = 0.031;
  h.exposure_s = 0.05;
  h.gain = 2.0;
  h.sensor_temperature_c = 31.25;
  h.workers = 2;
  h.queue_depth = 3;
  h.queue_capacity = 8;
  h.stage_window_frames = 97;
  h.stage_copy_p50_s = 0.0001;
  h.stage_copy_p99_s = 0.0002;
  h.stage_receive_p50_s = 0.0003;
  h.stage_receive_p99_s = 0.0004;
  h.stage_conditions_p50_s = 0.0005;
  h.stage_conditions_p99_s = 0.0006;
  h.stage_extraction_p50_s = 0.0007;
  h.stage_extraction_p99_s = 0.0008;
  h.stage_identification_p50_s = 0.0009;
  h.stage_identification_p99_s = 0.0010;
  h.stage_solve_p50_s = 0.0011;
  h.stage_solve_p99_s = 0.0012;
  h.stage_handoff_p50_s = 0.0013;
  h.stage_handoff_p99_s = 0.0014;
  h.stage_publish_p50_s = 0.0015;
  h.stage_publish_p99_s = 0.0016;
  return h;
}

}  // namespace startrack::dds::test
