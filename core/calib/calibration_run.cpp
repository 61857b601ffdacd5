#include "core/calib/calibration_run.hpp"

#include <cmath>
#include <ctime>
#include <utility>

#include <algorithm>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "core/attitude/frames.hpp"
#include "core/attitude/mounting.hpp"
#include "core/attitude/wahba.hpp"
#include "core/calib/frames_json.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::calib {

void hold_all_but_installation(MultiFrameOptions& fit, SensorModelType type,
                               const std::string& option) {
  if (fit.mode != CalibrationMode::kLeading) {
    throw InputError(option + ": only in leading mode (the installation is on the base)");
  }
  if (type != SensorModelType::kPhysical) {
    throw InputError(option +
                     ": only for the physical model (its rx, ry, rz are the "
                     "installation), not " +
                     std::string(to_string(type)));
  }
  for (const std::string& name : param_names(type)) {
    if (name != "rx_rad" && name != "ry_rad" && name != "rz_rad" &&
        std::find(fit.fixed_params.begin(), fit.fixed_params.end(), name) ==
            fit.fixed_params.end()) {
      fit.fixed_params.push_back(name);
    }
  }
}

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

double chi_square_quantile(int dof, double rate) {
  if (dof <= 0) return 0.0;
  const double r = std::clamp(rate, 1e-6, 0.02);
  // The standard normal's (1 - r) quantile (Acklam's tail approximation, r < 0.02425).
  const double q = std::sqrt(-2.0 * std::log(r));
  const double z =
      -(((((-7.784894002430293e-03 * q - 3.223964580411365e-01) * q - 2.400758277161838e+00) * q -
          2.549732539343734e+00) *
             q +
         4.374664141464968e+00) *
            q +
        2.938163982698783e+00) /
      ((((7.784695709041462e-03 * q + 3.224671290700398e-01) * q + 2.445134137142996e+00) * q +
        3.754408661907416e+00) *
           q +
       1.0);
  const double k = static_cast<double>(dof);
  const double a = 2.0 / (9.0 * k);
  const double c = 1.0 - a + z * std::sqrt(a);
  return k * c * c * c;
}

namespace {

bool has_base_covariance(const CalibrationFrame& f) {
  return f.reference_frame == ReferenceFrame::kObservedEnu && f.base_covariance_rad2.has_value();
}

// The frame's base attitude corrected by its own stars: the rotation Q (Wahba of the model's
// head directions against the references through the base attitude) folded into
// ned_from_base, so base_from_enu becomes Q base_from_enu.
CalibrationFrame with_attitude_from_stars(const CalibrationFrame& f, const SensorModel& model) {
  const Eigen::Matrix3d b_from_enu = base_from_enu(f);
  std::vector<attitude::VectorObservation> obs;
  for (const MatchedStar& s : f.stars) {
    const auto body = model.pixel_to_base_direction({s.x_px, s.y_px});
    if (!body) continue;
    obs.push_back(
        {*body, b_from_enu * s.reference_unit, s.sigma_px / model.geometry().focal_length_px});
  }
  if (obs.size() < 2) return f;  // scored through the base attitude, as held_out_statistics
  const Eigen::Matrix3d q = attitude::solve_wahba(obs).sensor_from_reference;
  CalibrationFrame out = f;
  out.ned_from_base = *f.ned_from_base * q.transpose();
  return out;
}

}  // namespace

std::vector<CalibrationFrame> frames_with_time_offset(std::span<const CalibrationFrame> frames,
                                                      double time_offset_s) {
  std::vector<CalibrationFrame> out(frames.begin(), frames.end());
  for (CalibrationFrame& f : out) {
    if (!f.ned_from_base || !f.base_rate_rad_s) continue;
    // head directions b' = R(-dt rate) b (first order: b - dt rate x b, as the fit), so
    // ned_from_base' = ned_from_base R(-dt rate)^T.
    const Eigen::Vector3d w = -time_offset_s * *f.base_rate_rad_s;
    const double angle = w.norm();
    if (angle == 0.0) continue;
    const Eigen::Matrix3d r = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
    f.ned_from_base = *f.ned_from_base * r.transpose();
  }
  return out;
}

Table1Statistics held_out_lens_statistics(std::span<const CalibrationFrame> frames,
                                          const SensorModel& model) {
  std::vector<StarComparison> all;
  for (const CalibrationFrame& f : frames) {
    std::vector<StarComparison> c;
    if (has_base_covariance(f)) {
      c = compare_frame(with_attitude_from_stars(f, model), model, Eigen::Matrix3d::Identity());
    } else {
      const Eigen::Matrix3d attitude = f.reference_frame == ReferenceFrame::kObservedEnu
                                           ? Eigen::Matrix3d::Identity()
                                           : solve_frame_attitude(f, model);
      c = compare_frame(f, model, attitude);
    }
    all.insert(all.end(), c.begin(), c.end());
  }
  return table1_statistics(all);
}

std::optional<HeldOutConsistency> held_out_consistency(std::span<const CalibrationFrame> frames,
                                                       const SensorModel& model,
                                                       const Eigen::Matrix3d& fit_rotation_rad2) {
  struct FrameTerms {
    Eigen::VectorXd r;  // 2 per star, rad
    Eigen::MatrixXd j;  // 2 per star x 3
    Eigen::VectorXd var;
    Eigen::Matrix3d c;  // C_base + C_fit
  };
  std::vector<FrameTerms> terms;
  // The stars' own scatter: each frame's residuals with its best rotation removed, against
  // the stated centroid sigmas (reduced chi-square s2 over 2 n - 3 per frame).
  double star_chi = 0.0;
  int star_dof = 0;
  for (const CalibrationFrame& f : frames) {
    if (!has_base_covariance(f)) continue;
    const Eigen::Matrix3d b_from_enu = base_from_enu(f);
    std::vector<Eigen::Vector2d> r;
    std::vector<Eigen::Matrix<double, 2, 3>> jac;
    std::vector<double> var;
    for (const MatchedStar& s : f.stars) {
      const auto d = model.pixel_to_base_direction({s.x_px, s.y_px});
      if (!d) continue;
      const Eigen::Vector3d ref = b_from_enu * s.reference_unit;
      const Eigen::Vector3d e1 = ref.unitOrthogonal();
      const Eigen::Vector3d e2 = ref.cross(e1);
      Eigen::Matrix<double, 2, 3> e;
      e.row(0) = e1.transpose();
      e.row(1) = e2.transpose();
      Eigen::Matrix3d ref_cross;
      ref_cross << 0, -ref.z(), ref.y(), ref.z(), 0, -ref.x(), -ref.y(), ref.x(), 0;
      r.push_back(e * *d);
      jac.push_back(e * ref_cross);
      const double sigma_rad = s.sigma_px / model.geometry().focal_length_px;
      var.push_back(sigma_rad * sigma_rad);
    }
    if (r.empty()) continue;
    const int n = static_cast<int>(r.size());
    FrameTerms t{Eigen::VectorXd(2 * n), Eigen::MatrixXd(2 * n, 3), Eigen::VectorXd(2 * n),
                 *f.base_covariance_rad2 + fit_rotation_rad2};
    for (int i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      t.r.segment<2>(2 * i) = r[k];
      t.j.block<2, 3>(2 * i, 0) = jac[k];
      t.var(2 * i) = t.var(2 * i + 1) = var[k];
    }
    if (n >= 2) {
      const Eigen::VectorXd w = t.var.cwiseInverse();
      const Eigen::Matrix3d info = t.j.transpose() * w.asDiagonal() * t.j;
      const Eigen::Vector3d theta = info.ldlt().solve(t.j.transpose() * w.asDiagonal() * t.r);
      const Eigen::VectorXd res = t.r - t.j * theta;
      star_chi += res.cwiseProduct(res).dot(w);
      star_dof += 2 * n - 3;
    }
    terms.push_back(std::move(t));
  }
  HeldOutConsistency h;
  if (terms.empty()) return std::nullopt;
  // Stated sigmas that understate the stars' scatter (an extractor's estimate, a lens the
  // model leaves a residual of) are scaled up by it, as the fit scales its covariance; the
  // stars' own scatter is judged by the arcsecond bound on held_out_lens_statistics.
  h.star_noise_scale = star_dof > 0 ? std::sqrt(std::max(1.0, star_chi / star_dof)) : 1.0;
  const double scale2 = h.star_noise_scale * h.star_noise_scale;
  for (const FrameTerms& t : terms) {
    Eigen::MatrixXd cov = t.j * t.c * t.j.transpose();
    cov.diagonal() += scale2 * t.var;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(cov);
    h.chi_square += t.r.dot(ldlt.solve(t.r));
    h.degrees_of_freedom += static_cast<int>(t.r.size());
    h.stars += static_cast<int>(t.r.size()) / 2;
    ++h.frames;
  }
  if (h.frames == 0) return std::nullopt;
  h.normalised_rms = std::sqrt(h.chi_square / h.degrees_of_freedom);
  h.chi_square_bound = chi_square_quantile(h.degrees_of_freedom, kHeldOutFalseRefusalRate);
  return h;
}

Eigen::Matrix3d installation_rotation_covariance(const MultiFrameResult& fit) {
  if (fit.model.type() != SensorModelType::kPhysical || !fit.covariance_ok)
    return Eigen::Matrix3d::Zero();
  const Eigen::Matrix3d c = installation_covariance(fit.model, fit.covariance);
  // Detector axes: the centre ray (+z) moves by w x z = (w_y, -w_x, 0); roll about it.
  Eigen::Matrix3d t;
  t << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  const Eigen::Matrix3d to_head = frames::nominal_base_from_detector() * t;
  return to_head * c * to_head.transpose();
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
    if (run.fit.time_offset_s) {
      // Every statistic sees the base attitudes as the fit did: the fitted offset applied.
      fitted = frames_with_time_offset(fitted, *run.fit.time_offset_s);
      held_out = frames_with_time_offset(held_out, *run.fit.time_offset_s);
    }
  }
  run.in_sample = in_sample_statistics(fitted, run.fit);
  if (!held_out.empty()) {
    run.out_of_sample = held_out_statistics(held_out, run.fit.model);
    if (options.before) run.before_out_of_sample = held_out_statistics(held_out, *options.before);
    run.out_of_sample_consistency =
        held_out_consistency(held_out, run.fit.model, installation_rotation_covariance(run.fit));
    if (run.out_of_sample_consistency) {
      run.out_of_sample_lens = held_out_lens_statistics(held_out, run.fit.model);
      if (options.before)
        run.before_out_of_sample_lens = held_out_lens_statistics(held_out, *options.before);
    }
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
  if (run.out_of_sample_lens) {
    s["out_of_sample_lens"] = to_json(
        *run.out_of_sample_lens,
        "out-of-sample, the held-out frames with a base covariance (an INS) scored with their "
        "attitude from their own stars: the lens");
  }
  if (run.before_out_of_sample_lens) {
    s["before_out_of_sample_lens"] =
        to_json(*run.before_out_of_sample_lens, "model in use before, likewise");
  }
  if (run.out_of_sample_consistency) {
    const HeldOutConsistency& h = *run.out_of_sample_consistency;
    s["out_of_sample_consistency"] = {
        {"label",
         "held-out residuals through the base attitudes against their predicted spread (star "
         "noise, base covariance, fit covariance)"},
        {"frames", h.frames},
        {"stars", h.stars},
        {"chi_square", h.chi_square},
        {"degrees_of_freedom", h.degrees_of_freedom},
        {"normalised_rms", h.normalised_rms},
        {"chi_square_bound", h.chi_square_bound},
        {"star_noise_scale", h.star_noise_scale},
        {"false_refusal_rate", kHeldOutFalseRefusalRate}};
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
