#include "daemon/calibration/calibration_request.hpp"

#include <cmath>
#include <sstream>

#include "core/calib/sensor_model.hpp"
#include "core/common/input_error.hpp"

namespace startrack::daemon {

const char* to_string(CalibrationState state) {
  switch (state) {
    case CalibrationState::kIdle:
      return "idle";
    case CalibrationState::kCollecting:
      return "collecting";
    case CalibrationState::kFitting:
      return "fitting";
    case CalibrationState::kValidating:
      return "validating";
    case CalibrationState::kApplied:
      return "applied";
    case CalibrationState::kRejected:
      return "rejected";
    case CalibrationState::kFailed:
      return "failed";
    case CalibrationState::kDryRunDone:
      break;
  }
  return "dry_run_done";
}

namespace {

// The first non-finite field of a site or weather override, named as on the wire ("" = all
// finite).
std::string non_finite_site_field(const astro::Site& s) {
  if (!std::isfinite(s.longitude_rad)) return "site_lon_rad";
  if (!std::isfinite(s.latitude_rad)) return "site_lat_rad";
  if (!std::isfinite(s.height_m)) return "site_height_m";
  return "";
}

std::string non_finite_weather_field(const astro::Weather& w) {
  if (!std::isfinite(w.pressure_hpa)) return "pressure_hpa";
  if (!std::isfinite(w.temperature_c)) return "temperature_c";
  if (!std::isfinite(w.relative_humidity)) return "relative_humidity";
  if (!std::isfinite(w.wavelength_um)) return "wavelength_um";
  return "";
}

}  // namespace

std::string request_problem(const CalibrationRequestSpec& spec, const CalibrationLimits& limits,
                            const CalibrationConditions& conditions) {
  std::ostringstream m;
  if (spec.request_id.empty()) return "request_id is empty";
  try {
    (void)calib::sensor_model_type_from_string(spec.model, "the request's model");
  } catch (const InputError& e) {
    return std::string("unknown model: ") + e.what();
  }
  if (!std::isfinite(spec.duration_s) || spec.duration_s < 0.0) {
    m << "duration_s " << spec.duration_s << " is not a finite value >= 0";
    return m.str();
  }
  if (spec.frames == 0 && spec.duration_s == 0.0) {
    return "neither frames nor duration_s given (both 0)";
  }
  if (spec.frames > limits.max_frames) {
    m << "huge frame count: frames " << spec.frames << " exceeds max_frames " << limits.max_frames;
    return m.str();
  }
  if (spec.frames > 0 && spec.frames < limits.min_frames) {
    m << "frames " << spec.frames << " is below min_frames " << limits.min_frames << " (every "
      << limits.holdout_every << "th frame is held out for validation)";
    return m.str();
  }
  if (spec.duration_s > limits.max_duration_s) {
    m << "duration_s " << spec.duration_s << " exceeds max_duration_s " << limits.max_duration_s;
    return m.str();
  }
  if (spec.site) {
    if (const std::string f = non_finite_site_field(*spec.site); !f.empty()) {
      return "site override: " + f + " is not finite";
    }
    try {
      astro::validate_site(*spec.site, "the request's site override");
    } catch (const InputError& e) {
      return e.what();
    }
  }
  if (spec.weather) {
    if (const std::string f = non_finite_weather_field(*spec.weather); !f.empty()) {
      return "weather override: " + f + " is not finite";
    }
    try {
      astro::validate_weather(*spec.weather, "the request's weather override");
    } catch (const InputError& e) {
      return e.what();
    }
  }
  if (spec.dut1_s) {
    if (!std::isfinite(*spec.dut1_s) || std::fabs(*spec.dut1_s) > astro::kMaxAbsDut1_s) {
      m << "dut1_s " << *spec.dut1_s << " is outside [-0.9, 0.9] s";
      return m.str();
    }
  }
  if (spec.mode == calib::CalibrationMode::kLeading && !spec.site && !conditions.site_available) {
    return "leading mode needs a site: none is configured (site, or position.from_dds) and the "
           "request gives none";
  }
  return "";
}

void validate_limits(const CalibrationLimits& limits) {
  const std::string source = "calibration limits";
  if (limits.holdout_every < 2) {
    throw_bad_value("holdout_every", limits.holdout_every, source,
                    "must be >= 2 (every n-th frame held out for validation)");
  }
  if (limits.min_frames < limits.holdout_every) {
    throw_bad_value("min_frames", limits.min_frames, source,
                    "must be >= holdout_every (at least one held-out frame)");
  }
  if (limits.max_frames < limits.min_frames) {
    throw_bad_value("max_frames", limits.max_frames, source, "must be >= min_frames");
  }
  const auto positive = [&](const char* what, double value) {
    if (!std::isfinite(value) || value <= 0.0) {
      throw_bad_value(what, value, source, "must be a finite value > 0");
    }
  };
  positive("max_duration_s", limits.max_duration_s);
  positive("accept_max_rms_out_of_sample_arcsec", limits.accept_max_rms_out_of_sample_arcsec);
  positive("accept_max_rms_ratio", limits.accept_max_rms_ratio);
  positive("accept_max_installation_change_arcsec", limits.accept_max_installation_change_arcsec);
  positive("progress_max_rate_hz", limits.progress_max_rate_hz);
  positive("max_fit_time_s", limits.max_fit_time_s);
  if (limits.max_requests_per_minute == 0) {
    throw_bad_value("max_requests_per_minute", limits.max_requests_per_minute, source,
                    "must be >= 1");
  }
  if (limits.min_stars_per_frame < 3) {
    throw_bad_value("min_stars_per_frame", limits.min_stars_per_frame, source, "must be >= 3");
  }
  if (limits.calibration_dir.empty()) {
    throw InputError("calibration_dir (from calibration limits) is empty");
  }
}

}  // namespace startrack::daemon
