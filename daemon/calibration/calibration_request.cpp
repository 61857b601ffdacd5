#include "daemon/calibration/calibration_request.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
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

bool printable(char c) {
  return c >= ' ' && c <= '~';
}

bool id_char(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' ||
         c == '_' || c == ':' || c == '-';
}

constexpr std::size_t kMaxRequestIdChars = 40;
constexpr std::size_t kMaxRequesterChars = 64;

}  // namespace

std::string overrides_of(const CalibrationRequestSpec& spec) {
  std::string out;
  const auto add = [&](bool given, const char* name) {
    if (!given) return;
    if (!out.empty()) out += ',';
    out += name;
  };
  add(spec.site.has_value(), "site");
  add(spec.weather.has_value(), "weather");
  add(spec.dut1_s.has_value(), "dut1");
  return out;
}

bool is_calibration_id(const std::string& id) {
  return id.size() == 20 && id.rfind("cal-", 0) == 0 &&
         std::all_of(id.begin() + 4, id.end(),
                     [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

solve::MatchedFrame with_request_overrides(solve::MatchedFrame frame,
                                           const CalibrationRequestSpec& spec) {
  solve::FrameConditions& c = frame.conditions;
  if (spec.site) c.site = spec.site;
  if (spec.weather) c.weather = spec.weather;
  if (spec.dut1_s) c = solve::with_dut1(std::move(c), *spec.dut1_s, "the request's dut1_s");
  return frame;
}

calib::CalibrationFrame request_calibration_frame(const solve::MatchedFrame& frame,
                                                  const CalibrationRequestSpec& spec) {
  const solve::MatchedFrame f = with_request_overrides(frame, spec);
  return spec.mode == calib::CalibrationMode::kLeading ? solve::leading_calibration_frame(f)
                                                       : solve::optical_calibration_frame(f);
}

CalibrationStatusUpdate status_of(const CalibrationRequestSpec& spec, CalibrationState state) {
  CalibrationStatusUpdate u;
  u.request_id = spec.request_id;
  u.state = state;
  u.frames_wanted = spec.frames;
  u.model = spec.model;
  u.requester = spec.requester;
  u.overrides = overrides_of(spec);
  return u;
}

std::string escape_for_log(std::string_view text, std::size_t max_chars) {
  std::string out;
  const std::size_t n = std::min(text.size(), max_chars);
  out.reserve(n + 8);
  for (std::size_t k = 0; k < n; ++k) {
    const char c = text[k];
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (printable(c)) {
      out += c;
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02X",
                    static_cast<unsigned>(static_cast<unsigned char>(c)));
      out += hex;
    }
  }
  if (text.size() > max_chars) out += "...";
  return out;
}

std::string identity_problem(const CalibrationRequestSpec& spec) {
  const std::string& id = spec.request_id;
  if (id.empty()) return "request_id is empty";
  if (id.size() > kMaxRequestIdChars || !std::all_of(id.begin(), id.end(), id_char)) {
    return "request_id \"" + escape_for_log(id, kMaxRequestIdChars) +
           "\" refused: 1..40 characters of A-Z a-z 0-9 . _ : - only";
  }
  const std::string& who = spec.requester;
  if (who.empty()) return "requester is empty (who asks, for the log and the provenance)";
  if (who.size() > kMaxRequesterChars || !std::all_of(who.begin(), who.end(), printable)) {
    return "requester \"" + escape_for_log(who, kMaxRequesterChars) +
           "\" refused: 1..64 printable ASCII characters only";
  }
  return "";
}

std::string request_problem(const CalibrationRequestSpec& spec, const CalibrationLimits& limits,
                            const CalibrationConditions& conditions) {
  std::ostringstream m;
  if (std::string p = identity_problem(spec); !p.empty()) return p;
  if (!spec.rollback_id.empty()) {
    // Only a name calib::calibration_content_id makes: never a path.
    const std::string& id = spec.rollback_id;
    if (!is_calibration_id(id)) {
      return "rollback_id \"" + escape_for_log(id, 40) +
             "\" is not a calibration id (\"cal-\" and 16 hex digits)";
    }
  } else {
    try {
      (void)calib::sensor_model_type_from_string(spec.model, "the request's model");
    } catch (const InputError& e) {
      return std::string("unknown model: ") + e.what();
    }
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
  if (spec.mode != calib::CalibrationMode::kLeading &&
      (spec.estimate_time_offset || spec.installation_only)) {
    return std::string(spec.estimate_time_offset ? "estimate_time_offset" : "installation_only") +
           " is only for leading mode (the request's mode is optical)";
  }
  if (spec.installation_only && spec.rollback_id.empty() && spec.model != "physical") {
    return "installation_only needs the physical model (its rx, ry, rz are the installation), "
           "not \"" +
           escape_for_log(spec.model, 16) + "\"";
  }
  if (spec.mode == calib::CalibrationMode::kLeading && !spec.site && !conditions.site_available) {
    return "leading mode needs a site: none is configured (site, or position.from_dds) and the "
           "request gives none";
  }
  if (spec.mode == calib::CalibrationMode::kLeading && !limits.allow_request_overrides) {
    if (const std::string o = overrides_of(spec); !o.empty()) {
      return "override refused: a leading request may not set its own " + o +
             " (calibration.allow_request_overrides is off): the daemon's configured "
             "conditions are used";
    }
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
  positive("max_collection_s", limits.max_collection_s);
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
