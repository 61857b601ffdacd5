#include "core/calib/calibration_run.hpp"

#include <cmath>
#include <ctime>
#include <utility>

#include "core/attitude/mounting.hpp"
#include "core/calib/frames_json.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::calib {

bool is_held_out(std::size_t index, std::size_t holdout_every) {
  return holdout_every > 1 && index % holdout_every == holdout_every - 1;
}

Table1Statistics held_out_statistics(std::span<const CalibrationFrame> frames,
                                     const SensorModel& model) {
  std::vector<StarComparison> all;
  for (const CalibrationFrame& f : frames) {
    const Eigen::Matrix3d attitude = f.reference_frame == ReferenceFrame::kObservedEnu
                                         ? Eigen::Matrix3d::Identity()  // the known one is used
                                         : solve_frame_attitude(f, model);
    const auto c = compare_frame(f, model, attitude);
    all.insert(all.end(), c.begin(), c.end());
  }
  return table1_statistics(all);
}

namespace {

// The inlier stars of the fitted frames, each with its fitted attitude.
Table1Statistics in_sample_statistics(std::span<const CalibrationFrame> fitted,
                                      const MultiFrameResult& fit) {
  std::vector<StarComparison> all;
  for (std::size_t k = 0; k < fitted.size(); ++k) {
    const FrameFit& ff = fit.frames[k];
    if (!ff.used) continue;
    std::vector<std::size_t> use;
    for (std::size_t i = 0; i < ff.inlier.size(); ++i) {
      if (ff.inlier[i]) use.push_back(i);
    }
    if (use.empty()) continue;
    const auto c = compare_frame(fitted[k], fit.model, ff.base_from_reference, use);
    all.insert(all.end(), c.begin(), c.end());
  }
  return table1_statistics(all);
}

nlohmann::json installation_json(const InstallationAngles& a) {
  return {{"tilt_x", rad_to_arcsec(a.tilt_x_rad)},
          {"tilt_y", rad_to_arcsec(a.tilt_y_rad)},
          {"roll", rad_to_arcsec(a.roll_rad)}};
}

nlohmann::json mounting_angles_json(const Eigen::Matrix3d& base_from_head) {
  const frames::MountingAngles a = frames::mounting_angles_of(base_from_head);
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) {
    rows.push_back({base_from_head(i, 0), base_from_head(i, 1), base_from_head(i, 2)});
  }
  return {{"boresight_elevation_deg", a.boresight_elevation_rad * kDegPerRad},
          {"boresight_azimuth_deg", a.boresight_azimuth_rad * kDegPerRad},
          {"rotation_deg", a.rotation_rad * kDegPerRad},
          {"base_from_head", rows}};
}

// Which mounting the model was fitted with (fitted_with), the one the frames imply (measured)
// and whether the configured one was replaced for contradicting them.
nlohmann::json mounting_json(const MultiFrameResult& fit) {
  nlohmann::json j = {{"fitted_with", mounting_angles_json(fit.base_from_head)},
                      {"configured_replaced", fit.mounting_replaced}};
  if (fit.measured_base_from_head) {
    j["measured"] = mounting_angles_json(*fit.measured_base_from_head);
    j["measured_vs_configured_deg"] = rad_to_deg(fit.mounting_discrepancy_rad);
  }
  return j;
}

}  // namespace

CalibrationRun run_calibration(std::span<const CalibrationFrame> frames,
                               const CalibrationRunOptions& options) {
  CalibrationRun run;
  std::vector<CalibrationFrame> fitted, held_out;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    if (is_held_out(k, options.holdout_every)) {
      run.held_out.push_back(k);
      held_out.push_back(frames[k]);
    } else {
      run.fitted.push_back(k);
      fitted.push_back(frames[k]);
    }
  }
  if (fitted.empty()) throw InputError("calibration: no frames given");
  run.fit = fit_multi_frame(fitted, options.fit);
  if (options.fit.mode == CalibrationMode::kLeading) {
    // The statistics see the frames as the fit did: in the head frame of the mounting used.
    fitted = frames_in_head(fitted, run.fit.base_from_head);
    held_out = frames_in_head(held_out, run.fit.base_from_head);
  }
  run.in_sample = in_sample_statistics(fitted, run.fit);
  if (!held_out.empty()) {
    run.out_of_sample = held_out_statistics(held_out, run.fit.model);
    if (options.before) run.before_out_of_sample = held_out_statistics(held_out, *options.before);
  }
  if (options.before)
    run.installation_change = installation_difference(run.fit.model, *options.before);
  const SensorModel& model = run.fit.model;
  if (model.type() == SensorModelType::kPhysical && run.fit.covariance_ok) {
    InstallationComparison c;
    c.angles = installation_difference(model, SensorModel::nominal(model.type(), model.geometry()));
    const Eigen::Matrix3d cov = installation_covariance(model, run.fit.covariance);
    c.sigma_rad = cov.diagonal().cwiseMax(0.0).cwiseSqrt();
    run.installation_vs_nominal = c;
  }
  return run;
}

CalibrationRecord calibration_record(const CalibrationRun& run, CalibrationMode mode,
                                     std::chrono::system_clock::time_point created,
                                     const std::string& software_version) {
  const MultiFrameResult& fit = run.fit;
  CalibrationRecord record;
  record.created_utc = format_created_utc(created);
  record.software_version = software_version;
  record.mode = to_string(mode);
  record.model = fit.model;
  record.param_free = fit.param_free;
  record.covariance = fit.covariance;
  record.warnings = fit.warnings;
  nlohmann::json& s = record.statistics;
  s["in_sample"] = to_json(run.in_sample, "in-sample (inlier stars of the fitted frames)");
  if (run.out_of_sample) {
    s["out_of_sample"] =
        to_json(*run.out_of_sample,
                mode == CalibrationMode::kOptical
                    ? "out-of-sample (held-out frames; their attitude from their own stars)"
                    : "out-of-sample (held-out frames)");
  }
  if (run.before_out_of_sample) {
    s["before_out_of_sample"] =
        to_json(*run.before_out_of_sample, "model in use before, on the same held-out frames");
  }
  if (run.installation_change) {
    s["installation_change_arcsec"] = installation_json(*run.installation_change);
  }
  if (run.installation_vs_nominal) {
    const Eigen::Vector3d& sd = run.installation_vs_nominal->sigma_rad;
    nlohmann::json j = installation_json(run.installation_vs_nominal->angles);
    j["sigma"] = {rad_to_arcsec(sd(0)), rad_to_arcsec(sd(1)), rad_to_arcsec(sd(2))};
    s["installation_vs_nominal_arcsec"] = j;
  }
  s["rms_px"] = fit.rms_px;
  s["stars_used"] = fit.stars_used;
  s["outliers_rejected"] = fit.outliers_rejected;
  s["chi_square"] = fit.chi_square;
  s["degrees_of_freedom"] = fit.degrees_of_freedom;
  s["covariance_ok"] = fit.covariance_ok;
  if (mode == CalibrationMode::kLeading) s["mounting"] = mounting_json(fit);
  if (fit.time_offset_s) {
    s["time_offset_ms"] = {{"value", 1e3 * *fit.time_offset_s},
                           {"sigma", 1e3 * fit.time_offset_sigma_s},
                           {"meaning", "> 0: the base attitudes' time stamps are late"}};
  }
  return record;
}

std::string format_created_utc(std::chrono::system_clock::time_point t) {
  const auto ms = std::chrono::floor<std::chrono::milliseconds>(t).time_since_epoch().count();
  const std::time_t seconds = static_cast<std::time_t>(ms >= 0 ? ms / 1000 : (ms - 999) / 1000);
  const int millis = static_cast<int>(ms - static_cast<long long>(seconds) * 1000);
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[48];
  std::snprintf(out, sizeof out, "%s.%03dZ", text, millis);
  return out;
}

nlohmann::json to_json(const Table1Statistics& t, const std::string& label) {
  const auto axis = [](const AxisStatistics& a) {
    return nlohmann::json{{"largest_abs_arcsec", a.largest_abs_arcsec},
                          {"mean_abs_arcsec", a.mean_abs_arcsec},
                          {"rms_arcsec", a.rms_arcsec}};
  };
  return {{"label", label},
          {"count", t.count},
          {"ra", axis(t.ra)},
          {"dec", axis(t.dec)},
          {"ra_cosdec", axis(t.ra_cosdec)},
          {"angle", axis(t.angle)},
          {"total_sigma_arcsec", t.total_sigma_arcsec},
          {"total_true_rms_arcsec", t.total_true_rms_arcsec}};
}

Table1Statistics table1_statistics_from_json(const nlohmann::json& j, const std::string& source) {
  // The first key of `names` that `object` has (current key first, then the former one).
  const auto number = [&](const nlohmann::json& object, std::initializer_list<const char*> names,
                          const std::string& where) -> double {
    for (const char* name : names) {
      if (object.contains(name) && object[name].is_number()) return object[name].get<double>();
    }
    throw InputError(source + ": " + where + *names.begin() + " is missing or not a number");
  };
  const auto axis = [&](const char* name, bool optional) {
    AxisStatistics a;
    if (!j.contains(name)) {
      if (optional) return a;
      throw InputError(source + ": " + name + " is missing");
    }
    const nlohmann::json& o = j[name];
    const std::string where = std::string(name) + ".";
    a.largest_abs_arcsec = number(o, {"largest_abs_arcsec", "largest_arcsec"}, where);
    a.mean_abs_arcsec = number(o, {"mean_abs_arcsec"}, where);
    a.rms_arcsec = number(o, {"rms_arcsec"}, where);
    return a;
  };
  if (!j.is_object()) throw InputError(source + ": the statistics are not an object");
  Table1Statistics t;
  t.count = static_cast<int>(number(j, {"count", "stars"}, ""));
  t.ra = axis("ra", false);
  t.dec = axis("dec", false);
  t.ra_cosdec = axis("ra_cosdec", false);
  t.angle = axis("angle", true);  // the former CLI key set had none
  t.total_sigma_arcsec = number(j, {"total_sigma_arcsec", "total_sigma_arcsec_eq10"}, "");
  t.total_true_rms_arcsec = number(j, {"total_true_rms_arcsec"}, "");
  return t;
}

nlohmann::json frames_provenance(std::span<const CalibrationFrame> frames,
                                 std::size_t holdout_every) {
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t k = 0; k < frames.size(); ++k) {
    nlohmann::json j = frame_to_json(frames[k]);
    j["stars"] = frames[k].stars.size();
    j["held_out"] = is_held_out(k, holdout_every);
    out.push_back(std::move(j));
  }
  return out;
}

}  // namespace startrack::calib
