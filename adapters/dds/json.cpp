#include "adapters/dds/json.hpp"

#include <cmath>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/enum_names.hpp"
#include "adapters/dds/timestamp.hpp"
#include "core/astro/posix_time.hpp"
#include "core/common/units.hpp"

namespace startrack::dds {

namespace {

// A double as JSON, null when not finite (JSON has no NaN).
nlohmann::json number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}
nlohmann::json deg(double rad) {
  return number(rad_to_deg(rad));
}
nlohmann::json arcsec(double rad) {
  return number(rad_to_arcsec(rad));
}

}  // namespace

nlohmann::json timestamp_to_json(const Timestamp& t) {
  return {{"utc", astro::format_utc_posix_ns(t.utc_posix_ns, 6)},
          {"utc_posix_ns", t.utc_posix_ns},
          {"tai_ns", t.tai_ns}};
}

nlohmann::json attitude_to_json(const Attitude& a) {
  nlohmann::json j{{"sensor_id", to_string(a.sensor_id)},
                   {"sequence", a.sequence},
                   {"frame_time", timestamp_to_json(a.frame_time)},
                   {"time_source", to_string(a.time_source)},
                   {"time_sigma_s", number(a.time_sigma_s)},
                   {"status", to_string(a.status)},
                   {"mode", to_string(a.mode)},
                   {"q_base_from_icrs",
                    {a.q_base_from_icrs[0], a.q_base_from_icrs[1], a.q_base_from_icrs[2],
                     a.q_base_from_icrs[3]}},
                   {"covariance_rad2", nlohmann::json::array()},
                   {"ra_deg", deg(a.boresight_ra_rad)},
                   {"dec_deg", deg(a.boresight_dec_rad)},
                   {"roll_deg", deg(a.boresight_roll_rad)},
                   {"sigma_cross_boresight_arcsec", arcsec(a.sigma_cross_boresight_rad)},
                   {"sigma_roll_arcsec", arcsec(a.sigma_roll_rad)},
                   {"local_level_valid", a.local_level_valid},
                   {"stars_extracted", a.stars_extracted},
                   {"stars_matched", a.stars_matched},
                   {"residual_rms_arcsec", arcsec(a.residual_rms_rad)},
                   {"false_match_probability", number(a.false_match_probability)},
                   {"calibration_id", to_string(a.calibration_id)},
                   {"sensor_model", to_string(a.sensor_model)},
                   {"latency_s", static_cast<double>(a.latency_ns) * 1e-9},
                   {"reason", to_string(a.reason)},
                   {"head", to_string(a.head)},
                   {"heads_used", to_string(a.heads_used)},
                   {"heads_configured", a.heads_configured}};
  for (double c : a.covariance_rad2) j["covariance_rad2"].push_back(number(c));
  if (a.local_level_valid) {
    j["yaw_deg"] = deg(a.yaw_rad);
    j["pitch_deg"] = deg(a.pitch_rad);
    j["roll_level_deg"] = deg(a.roll_rad);
    j["sigma_yaw_arcsec"] = arcsec(a.sigma_yaw_rad);
    j["sigma_pitch_arcsec"] = arcsec(a.sigma_pitch_rad);
    j["sigma_roll_level_arcsec"] = arcsec(a.sigma_roll_level_rad);
    j["q_base_from_ned"] = {a.q_base_from_ned[0], a.q_base_from_ned[1], a.q_base_from_ned[2],
                            a.q_base_from_ned[3]};
    j["level_covariance_rad2"] = nlohmann::json::array();
    for (double c : a.level_covariance_rad2) j["level_covariance_rad2"].push_back(number(c));
  }
  // The base reference (INS) and star minus INS.
  j["base_reference_valid"] = a.base_reference_valid;
  if (a.base_reference_valid) {
    j["base_reference_source"] = to_string(a.base_reference_source);
    j["q_ned_from_base_reference"] = {
        a.q_ned_from_base_reference[0], a.q_ned_from_base_reference[1],
        a.q_ned_from_base_reference[2], a.q_ned_from_base_reference[3]};
  } else {
    j["base_reference_reason"] = to_string(a.base_reference_reason);
  }
  j["star_minus_base_valid"] = a.star_minus_base_valid;
  if (a.star_minus_base_valid) {
    j["star_minus_base_yaw_deg"] = deg(a.star_minus_base_rad[0]);
    j["star_minus_base_pitch_deg"] = deg(a.star_minus_base_rad[1]);
    j["star_minus_base_roll_deg"] = deg(a.star_minus_base_rad[2]);
    j["star_minus_base_sigma_yaw_arcsec"] = arcsec(a.star_minus_base_sigma_rad[0]);
    j["star_minus_base_sigma_pitch_arcsec"] = arcsec(a.star_minus_base_sigma_rad[1]);
    j["star_minus_base_sigma_roll_arcsec"] = arcsec(a.star_minus_base_sigma_rad[2]);
  }
  return j;
}

// The fields every SensorHealth had before the base reference.
static nlohmann::json health_fields_to_json(const SensorHealth& h) {
  return {{"sensor_id", to_string(h.sensor_id)},
          {"time", timestamp_to_json(h.time)},
          {"source", to_string(h.source)},
          {"camera_state", to_string(h.camera_state)},
          {"camera_detail", to_string(h.camera_detail)},
          {"frames_received", h.frames_received},
          {"frames_processed", h.frames_processed},
          {"frames_valid", h.frames_valid},
          {"dropped_queue_full", h.dropped_queue_full},
          {"dropped_incomplete", h.dropped_incomplete},
          {"dropped_timeout", h.dropped_timeout},
          {"dropped_other", h.dropped_other},
          {"camera_losses", h.camera_losses},
          {"reconnections", h.reconnections},
          {"frame_rate_hz", number(h.frame_rate_hz)},
          {"solve_rate_hz", number(h.solve_rate_hz)},
          {"latency_p50_s", number(h.latency_p50_s)},
          {"latency_p95_s", number(h.latency_p95_s)},
          {"latency_p99_s", number(h.latency_p99_s)},
          {"latency_max_s", number(h.latency_max_s)},
          {"exposure_s", number(h.exposure_s)},
          {"gain", number(h.gain)},
          {"sensor_temperature_c", number(h.sensor_temperature_c)},
          {"workers", h.workers},
          {"queue_depth", h.queue_depth},
          {"queue_capacity", h.queue_capacity},
          {"software_version", to_string(h.software_version)},
          {"stage_window_frames", h.stage_window_frames},
          {"stage_copy_p50_s", number(h.stage_copy_p50_s)},
          {"stage_copy_p99_s", number(h.stage_copy_p99_s)},
          {"stage_receive_p50_s", number(h.stage_receive_p50_s)},
          {"stage_receive_p99_s", number(h.stage_receive_p99_s)},
          {"stage_conditions_p50_s", number(h.stage_conditions_p50_s)},
          {"stage_conditions_p99_s", number(h.stage_conditions_p99_s)},
          {"stage_extraction_p50_s", number(h.stage_extraction_p50_s)},
          {"stage_extraction_p99_s", number(h.stage_extraction_p99_s)},
          {"stage_identification_p50_s", number(h.stage_identification_p50_s)},
          {"stage_identification_p99_s", number(h.stage_identification_p99_s)},
          {"stage_solve_p50_s", number(h.stage_solve_p50_s)},
          {"stage_solve_p99_s", number(h.stage_solve_p99_s)},
          {"stage_handoff_p50_s", number(h.stage_handoff_p50_s)},
          {"stage_handoff_p99_s", number(h.stage_handoff_p99_s)},
          {"stage_publish_p50_s", number(h.stage_publish_p50_s)},
          {"stage_publish_p99_s", number(h.stage_publish_p99_s)},
          {"fixed_pattern_pixels", h.fixed_pattern_pixels},
          {"head", to_string(h.head)},
          {"heads_status", to_string(h.heads_status)}};
}

nlohmann::json health_to_json(const SensorHealth& h) {
  nlohmann::json j = health_fields_to_json(h);
  j["base_samples_accepted"] = h.base_samples_accepted;
  j["base_refused"] = {{"non_finite", h.base_refused_non_finite},
                       {"not_rotation", h.base_refused_not_rotation},
                       {"bad_sigma", h.base_refused_bad_sigma},
                       {"out_of_order", h.base_refused_out_of_order},
                       {"future", h.base_refused_future}};
  j["base_missing"] = {{"no_samples", h.base_missing_no_samples},
                       {"stale", h.base_missing_stale},
                       {"gap", h.base_missing_gap},
                       {"beyond_newest", h.base_missing_beyond},
                       {"before_oldest", h.base_missing_before}};
  j["star_minus_base_count"] = h.star_minus_base_count;
  if (h.star_minus_base_count > 0) {
    j["star_minus_base_mean_deg"] = {deg(h.star_minus_base_mean_rad[0]),
                                     deg(h.star_minus_base_mean_rad[1]),
                                     deg(h.star_minus_base_mean_rad[2])};
    j["star_minus_base_spread_deg"] = {deg(h.star_minus_base_spread_rad[0]),
                                       deg(h.star_minus_base_spread_rad[1]),
                                       deg(h.star_minus_base_spread_rad[2])};
  }
  return j;
}

nlohmann::json status_to_json(const CalibrationStatus& s) {
  return {{"sensor_id", to_string(s.sensor_id)},
          {"request_id", to_string(s.request_id)},
          {"state", to_string(s.state)},
          {"progress", number(static_cast<double>(s.progress))},
          {"frames_collected", s.frames_collected},
          {"frames_wanted", s.frames_wanted},
          {"stars_used", s.stars_used},
          {"stars_rejected", s.stars_rejected},
          {"rms_in_sample_arcsec", arcsec(s.rms_in_sample_rad)},
          {"rms_out_of_sample_arcsec", arcsec(s.rms_out_of_sample_rad)},
          {"rms_before_arcsec", arcsec(s.rms_before_rad)},
          {"calibration_id_in_use", to_string(s.calibration_id_in_use)},
          {"calibration_id_new", to_string(s.calibration_id_new)},
          {"model", to_string(s.model)},
          {"time", timestamp_to_json(s.time)},
          {"reason", to_string(s.reason)},
          {"requester", to_string(s.requester)},
          {"overrides", to_string(s.overrides)},
          {"head", to_string(s.head)}};
}

nlohmann::json request_to_json(const CalibrationRequest& r) {
  nlohmann::json j{{"sensor_id", to_string(r.sensor_id)},
                   {"request_id", to_string(r.request_id)},
                   {"requester", to_string(r.requester)},
                   {"mode", to_string(r.mode)},
                   {"model", to_string(r.model)},
                   {"frames", r.frames},
                   {"duration_s", number(r.duration_s)},
                   {"site_override", r.site_override},
                   {"weather_override", r.weather_override},
                   {"dut1_s", number(r.dut1_s)},
                   {"dry_run", r.dry_run},
                   {"cancel", r.cancel},
                   {"rollback_id", to_string(r.rollback_id)},
                   {"head", to_string(r.head)}};
  if (r.site_override) {
    j["site_lon_deg"] = deg(r.site_lon_rad);
    j["site_lat_deg"] = deg(r.site_lat_rad);
    j["site_height_m"] = number(r.site_height_m);
  }
  if (r.weather_override) {
    j["pressure_hpa"] = number(r.pressure_hpa);
    j["temperature_c"] = number(r.temperature_c);
    j["relative_humidity"] = number(r.relative_humidity);
  }
  return j;
}

}  // namespace startrack::dds
