#include "daemon/service/messages.hpp"

#include <cmath>
#include <cstring>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/timestamp.hpp"
#include "core/attitude/base_comparison.hpp"
#include "core/attitude/frames.hpp"
#include "core/common/units.hpp"

namespace startrack::daemon {

namespace {

startrack_AttitudeStatus status_of(solve::SolveStatus s) {
  switch (s) {
    case solve::SolveStatus::kValid:
      return startrack_ATTITUDE_VALID;
    case solve::SolveStatus::kNoStars:
      return startrack_ATTITUDE_NO_STARS;
    case solve::SolveStatus::kNotIdentified:
      return startrack_ATTITUDE_NOT_IDENTIFIED;
    case solve::SolveStatus::kDegraded:
      return startrack_ATTITUDE_DEGRADED;
  }
  return startrack_ATTITUDE_NOT_IDENTIFIED;
}

startrack_AttitudeMode mode_of(solve::SolveMode m) {
  switch (m) {
    case solve::SolveMode::kLostInSpace:
      return startrack_MODE_LOST_IN_SPACE;
    case solve::SolveMode::kTracking:
      return startrack_MODE_TRACKING;
  }
  return startrack_MODE_LOST_IN_SPACE;
}

startrack_FrameTimeSource time_source_of(plugins::FrameTimeSource s) {
  switch (s) {
    case plugins::FrameTimeSource::kSimulated:
      return startrack_TIME_SIMULATED;
    case plugins::FrameTimeSource::kPtp:
      return startrack_TIME_PTP;
    case plugins::FrameTimeSource::kHostCorrected:
      return startrack_TIME_HOST_CORRECTED;
    case plugins::FrameTimeSource::kFile:
      return startrack_TIME_FILE;
  }
  return startrack_TIME_HOST_CORRECTED;
}

startrack_CalibrationState state_of(CalibrationState s) {
  switch (s) {
    case CalibrationState::kIdle:
      return startrack_CALIBRATION_IDLE;
    case CalibrationState::kCollecting:
      return startrack_CALIBRATION_COLLECTING;
    case CalibrationState::kFitting:
      return startrack_CALIBRATION_FITTING;
    case CalibrationState::kValidating:
      return startrack_CALIBRATION_VALIDATING;
    case CalibrationState::kApplied:
      return startrack_CALIBRATION_APPLIED;
    case CalibrationState::kRejected:
      return startrack_CALIBRATION_REJECTED;
    case CalibrationState::kFailed:
      return startrack_CALIBRATION_FAILED;
    case CalibrationState::kDryRunDone:
      return startrack_CALIBRATION_DRY_RUN_DONE;
  }
  return startrack_CALIBRATION_FAILED;
}

template <std::size_t N>
bool terminated(const char (&text)[N]) {
  return std::memchr(text, '\0', N) != nullptr;
}

// The base reference of the frame's conditions and the star-minus-INS difference.
void set_base_reference(dds::Attitude& a, const ProcessedFrame& frame) {
  a.q_ned_from_base_reference[0] = 1.0;
  if (!frame.conditions) return;
  const solve::FrameConditions& c = *frame.conditions;
  if (!c.base_reference) {
    dds::copy_bounded(a.base_reference_reason, c.base_reference_missing_reason);
    return;
  }
  a.base_reference_valid = true;
  dds::copy_bounded(a.base_reference_source, c.base_reference->source);
  const Eigen::Quaterniond q(c.base_reference->ned_from_base);
  const auto qs = frames::scalar_first(q.w() < 0.0 ? Eigen::Quaterniond(-q.coeffs()) : q);
  for (std::size_t i = 0; i < 4; ++i) a.q_ned_from_base_reference[i] = qs[i];
  if (const std::optional<attitude::StarMinusBase> d = star_minus_base_of(frame)) {
    a.star_minus_base_valid = true;
    for (int i = 0; i < 3; ++i) {
      a.star_minus_base_rad[i] = d->yaw_pitch_roll_rad[i];
      a.star_minus_base_sigma_rad[i] = d->sigma_rad[i];
    }
  }
}

}  // namespace

dds::Attitude attitude_message(const ProcessedFrame& frame, const std::string& sensor_id) {
  dds::Attitude a{};
  const solve::FrameSolution& s = frame.solution;
  dds::copy_bounded(a.sensor_id, sensor_id);
  a.sequence = frame.sequence;
  a.frame_time = dds::timestamp_from_utc_posix_ns(frame.info.utc_mid_exposure_ns);
  a.time_source = time_source_of(frame.info.time_source);
  a.time_sigma_s = frame.info.time_sigma_s;
  a.status = status_of(s.status);
  a.mode = mode_of(s.mode);
  a.q_base_from_ned[0] = 1.0;  // identity until a local level is known
  const bool solved = solve::has_attitude(s);
  const Eigen::Matrix3d base_from_icrs =
      solved ? s.base_from_icrs : Eigen::Matrix3d::Identity().eval();
  const auto q = frames::scalar_first(frames::attitude_quaternion(base_from_icrs));
  for (int i = 0; i < 4; ++i) a.q_base_from_icrs[i] = q[static_cast<std::size_t>(i)];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      a.covariance_rad2[3 * r + c] = solved ? s.covariance_rad2(r, c) : 0.0;
  }
  if (solved) {
    a.boresight_ra_rad = s.pointing.ra_rad;
    a.boresight_dec_rad = s.pointing.dec_rad;
    a.boresight_roll_rad = s.pointing.roll_rad;
    a.sigma_cross_boresight_rad = s.sigma_cross_boresight_rad;
    a.sigma_roll_rad = s.sigma_roll_rad;
    if (s.base_angles) {
      a.local_level_valid = true;
      a.yaw_rad = s.base_angles->yaw_rad;
      a.pitch_rad = s.base_angles->pitch_rad;
      a.roll_rad = s.base_angles->roll_rad;
      a.sigma_yaw_rad = s.base_angles_sigma_rad.x();
      a.sigma_pitch_rad = s.base_angles_sigma_rad.y();
      a.sigma_roll_level_rad = s.base_angles_sigma_rad.z();
      const frames::OrientationWithCovariance level = frames::native_base_from_ned(s.local_level);
      const auto ql = frames::scalar_first(level.q);
      for (std::size_t i = 0; i < 4; ++i) a.q_base_from_ned[i] = ql[i];
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c)
          a.level_covariance_rad2[3 * r + c] = level.covariance_rad2(r, c);
      }
    }
    a.residual_rms_rad = arcsec_to_rad(s.residual_rms_arcsec);
  }
  a.stars_extracted = static_cast<std::uint32_t>(std::max(0, s.stars_extracted));
  a.stars_matched = static_cast<std::uint32_t>(s.matched.size());
  a.false_match_probability = s.false_match_probability;
  dds::copy_bounded(a.calibration_id, frame.calibration_id);
  dds::copy_bounded(a.sensor_model, frame.model_name);
  a.latency_ns = static_cast<std::int64_t>(std::llround(frame.latency_s * 1e9));
  std::string reason = s.reason;
  if (solved && !s.base_angles && frame.conditions &&
      !frame.conditions->site_missing_reason.empty()) {
    // Solved, but no local level: say why (e.g. a stale ShipPosition).
    reason += (reason.empty() ? "no local level: " : "; no local level: ") +
              frame.conditions->site_missing_reason;
  }
  dds::copy_bounded(a.reason, reason);
  set_base_reference(a, frame);
  a.heads_configured = 1;  // head "": the sensor's own attitude (several heads: the daemon sets)
  return a;
}

std::optional<attitude::StarMinusBase> star_minus_base_of(const ProcessedFrame& frame) {
  if (!solve::has_attitude(frame.solution) || !frame.solution.base_angles || !frame.conditions ||
      !frame.conditions->base_reference)
    return std::nullopt;
  return attitude::star_minus_base(frame.solution.local_level, *frame.conditions->base_reference);
}

attitude::BaseAttitudeSample base_sample_from_message(const dds::BaseAttitude& m) {
  attitude::BaseAttitudeSample s;
  s.utc_ns = m.time.utc_posix_ns;
  s.q_ned_from_base =
      Eigen::Quaterniond(m.q_ned_from_base[0], m.q_ned_from_base[1], m.q_ned_from_base[2],
                         m.q_ned_from_base[3]);  // not normalised: the series judges the norm
  s.sigma_rad = Eigen::Vector3d(m.sigma_rad[0], m.sigma_rad[1], m.sigma_rad[2]);
  s.source = dds::to_string(m.source);
  return s;
}

dds::CalibrationStatus status_message(const CalibrationStatusUpdate& u,
                                      const std::string& sensor_id) {
  dds::CalibrationStatus m{};
  dds::copy_bounded(m.sensor_id, sensor_id);
  dds::copy_bounded(m.request_id, u.request_id);
  m.state = state_of(u.state);
  m.progress = static_cast<float>(u.progress);
  m.frames_collected = u.frames_collected;
  m.frames_wanted = u.frames_wanted;
  m.stars_used = u.stars_used;
  m.stars_rejected = u.stars_rejected;
  m.rms_in_sample_rad = u.rms_in_sample_rad;
  m.rms_out_of_sample_rad = u.rms_out_of_sample_rad;
  m.rms_before_rad = u.rms_before_rad;
  dds::copy_bounded(m.calibration_id_in_use, u.calibration_id_in_use);
  dds::copy_bounded(m.calibration_id_new, u.calibration_id_new);
  dds::copy_bounded(m.model, u.model);
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(u.time.time_since_epoch());
  m.time = dds::timestamp_from_utc_posix_ns(static_cast<std::int64_t>(ns.count()));
  dds::copy_bounded(m.reason, u.reason);
  dds::copy_bounded(m.requester, u.requester);
  dds::copy_bounded(m.overrides, u.overrides);
  dds::copy_bounded(m.head, u.head);
  return m;
}

WireRequest request_from_message(const dds::CalibrationRequest& m) {
  WireRequest w;
  if (!terminated(m.sensor_id) || !terminated(m.request_id) || !terminated(m.requester) ||
      !terminated(m.model) || !terminated(m.rollback_id) || !terminated(m.head)) {
    w.wire_problem = "a string field is not terminated within its bound";
  }
  w.sensor_id = dds::to_string(m.sensor_id);
  CalibrationRequestSpec& s = w.spec;
  s.request_id = dds::to_string(m.request_id);
  s.requester = dds::to_string(m.requester);
  switch (m.mode) {
    case startrack_CALIBRATION_OPTICAL:
      s.mode = calib::CalibrationMode::kOptical;
      break;
    case startrack_CALIBRATION_LEADING:
      s.mode = calib::CalibrationMode::kLeading;
      break;
    default:
      if (w.wire_problem.empty()) {
        w.wire_problem = "mode " + std::to_string(static_cast<int>(m.mode)) +
                         " is not a CalibrationMode (0 optical, 1 leading)";
      }
  }
  s.model = dds::to_string(m.model);
  s.frames = m.frames;
  s.duration_s = m.duration_s;
  if (m.site_override) {
    // The manager validates the values (finite, in range); only the units change here.
    astro::Site site;
    site.longitude_rad = m.site_lon_rad;
    site.latitude_rad = m.site_lat_rad;
    site.height_m = m.site_height_m;
    s.site = site;
  }
  if (m.weather_override) {
    astro::Weather weather;
    weather.pressure_hpa = m.pressure_hpa;
    weather.temperature_c = m.temperature_c;
    weather.relative_humidity = m.relative_humidity;
    s.weather = weather;
  }
  if (m.dut1_s != 0.0) s.dut1_s = m.dut1_s;
  s.dry_run = m.dry_run;
  s.rollback_id = dds::to_string(m.rollback_id);
  s.estimate_time_offset = m.estimate_time_offset;
  s.installation_only = m.installation_only;
  s.head = dds::to_string(m.head);
  w.cancel = m.cancel;
  return w;
}

}  // namespace startrack::daemon
