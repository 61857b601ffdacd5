// `startrack calibrate FRAMES.json...`: calibration against the stars (docs/calibration.md).
//
// Input: calibration-frames JSON documents (core/calib/frames_json.hpp): per frame the matched
// stars (pixel, sigma, catalog id) with their reference directions in an explicit frame, and
// time, site, weather and (leading mode) the known base attitude. Image solving does not feed
// this command yet: produce the input with `seed_experiment --write-frames` (simulation) or by
// hand from `startrack solve` matches.
//
// Output: a calibration file (atomic, previous kept), a summary (or --json), and with
// --report DIR: report.json, residuals.svg and histograms.svg (residual vector field over the
// detector).
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/calib/calibration_file.hpp"
#include "core/calib/frames_json.hpp"
#include "core/calib/multi_frame_fit.hpp"
#include "core/calib/validation.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "tools/startrack/commands.hpp"

namespace startrack::cli {

// cmd_calibrate_remote.cpp: adds --remote (a request to a running startrackd over DDS) and
// sets the callback, which runs `offline` without --remote.
void add_calibrate_remote_options(CLI::App& c, std::shared_ptr<const std::string> mode,
                                  std::shared_ptr<const std::string> model,
                                  std::function<void()> offline);

namespace {

struct CalibrateArgs {
  std::vector<std::string> inputs;
  std::string mode = "leading";
  std::string model = "physical";
  int holdout = 0;
  std::string out;
  std::string report_dir;
  bool json = false;
  std::vector<std::string> fix;
  std::string loss = "huber";
  std::string validate;
};

nlohmann::json stats_json(const calib::Table1Statistics& t, const std::string& label) {
  const auto axis = [](const calib::AxisStatistics& a) {
    return nlohmann::json{{"largest_arcsec", a.largest_abs_arcsec},
                          {"mean_abs_arcsec", a.mean_abs_arcsec},
                          {"rms_arcsec", a.rms_arcsec}};
  };
  return {{"label", label},
          {"stars", t.count},
          {"ra", axis(t.ra)},
          {"dec", axis(t.dec)},
          {"ra_cosdec", axis(t.ra_cosdec)},
          {"total_sigma_arcsec_eq10", t.total_sigma_arcsec},
          {"total_true_rms_arcsec", t.total_true_rms_arcsec}};
}

std::string now_utc_iso() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// Residual vector field over the detector (exaggerated), one arrow per star.
void write_residual_svg(const std::filesystem::path& path, const calib::NominalGeometry& g,
                        const std::vector<std::array<double, 4>>& arrows, double exaggeration) {
  std::ofstream o(path);
  const double s = 600.0 / std::max(g.width_px, g.height_px);
  o << "<svg xmlns='http://www.w3.org/2000/svg' width='640' height='680'>\n"
    << "<rect x='20' y='20' width='" << g.width_px * s << "' height='" << g.height_px * s
    << "' fill='white' stroke='black'/>\n";
  for (const auto& a : arrows) {
    const double x0 = 20 + a[0] * s, y0 = 20 + a[1] * s;
    const double x1 = x0 + a[2] * exaggeration * s, y1 = y0 + a[3] * exaggeration * s;
    o << "<line x1='" << x0 << "' y1='" << y0 << "' x2='" << x1 << "' y2='" << y1
      << "' stroke='red' stroke-width='1'/><circle cx='" << x0 << "' cy='" << y0
      << "' r='1.5' fill='black'/>\n";
  }
  o << "<text x='20' y='650' font-size='14'>residuals (measured - model) x " << exaggeration
    << ", pixel frame (x right, y down)</text>\n</svg>\n";
  if (!o) throw InputError("cannot write " + path.string());
}

// Histograms of the x and y residuals (px) with the Gaussian of the stated sigma.
void write_histogram_svg(const std::filesystem::path& path,
                         const std::vector<std::array<double, 4>>& arrows, double sigma_px) {
  const int bins = 41;
  const double half = 5.0 * sigma_px, width = 2.0 * half / bins;
  std::ofstream o(path);
  o << "<svg xmlns='http://www.w3.org/2000/svg' width='900' height='340'>\n";
  for (int axis = 0; axis < 2; ++axis) {
    std::vector<int> count(bins, 0);
    for (const auto& a : arrows) {
      const int b =
          static_cast<int>(std::floor((a[static_cast<std::size_t>(2 + axis)] + half) / width));
      if (b >= 0 && b < bins) ++count[static_cast<std::size_t>(b)];
    }
    const double x0 = 30 + 440 * axis, peak = static_cast<double>(arrows.size()) * width /
                                              (std::sqrt(2 * kPi) * sigma_px);
    const double scale = 260.0 / std::max(1.0, peak * 1.2);
    for (int b = 0; b < bins; ++b) {
      const double h = count[static_cast<std::size_t>(b)] * scale;
      o << "<rect x='" << x0 + b * 10 << "' y='" << 290 - h << "' width='9' height='" << h
        << "' fill='steelblue'/>\n";
    }
    o << "<polyline fill='none' stroke='red' points='";
    for (int b = 0; b <= 4 * bins; ++b) {
      const double r = -half + b * width / 4.0;
      o << x0 + b * 2.5 << ','
        << 290 - scale * peak * std::exp(-0.5 * r * r / (sigma_px * sigma_px)) << ' ';
    }
    o << "'/>\n<text x='" << x0 << "' y='320' font-size='13'>" << (axis ? "y" : "x")
      << " residual, +-" << half << " px (red: Gaussian of sigma " << sigma_px << " px)</text>\n";
  }
  o << "</svg>\n";
  if (!o) throw InputError("cannot write " + path.string());
}

void run(const CalibrateArgs& a) {
  if (!a.validate.empty()) {
    const calib::CalibrationRecord r = calib::read_calibration_file(a.validate);  // throws
    std::printf("%s: valid calibration %s (%s, %s, created %s)\n", a.validate.c_str(), r.id.c_str(),
                r.mode.c_str(), r.model.name(), r.created_utc.c_str());
    return;
  }
  if (a.inputs.empty())
    throw InputError("calibrate: no FRAMES files given (or use --validate FILE)");
  const calib::CalibrationMode mode = calib::calibration_mode_from_string(a.mode, "--mode");
  const calib::SensorModelType type = calib::sensor_model_type_from_string(a.model, "--model");
  std::vector<calib::CalibrationFrame> frames;
  std::optional<calib::NominalGeometry> geometry;
  std::optional<calib::SensorModel> initial;
  for (const std::string& in : a.inputs) {
    std::ifstream f(in);
    if (!f) throw InputError("cannot open " + in);
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(f);
    } catch (const nlohmann::json::exception& e) {
      throw InputError(in + ": not valid JSON: " + e.what());
    }
    calib::FramesDocument d = calib::frames_document_from_json(j, in);
    if (geometry &&
        (geometry->width_px != d.geometry.width_px || geometry->height_px != d.geometry.height_px ||
         geometry->focal_length_px != d.geometry.focal_length_px)) {
      throw InputError(in + ": its detector geometry differs from the first input's");
    }
    geometry = d.geometry;
    if (d.initial_model && d.initial_model->type() == type && !initial) initial = d.initial_model;
    for (auto& fr : d.frames) frames.push_back(std::move(fr));
  }
  if (frames.empty()) throw InputError("no frames in the inputs");
  std::vector<calib::CalibrationFrame> train, test;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    (a.holdout > 1 &&
             k % static_cast<std::size_t>(a.holdout) == static_cast<std::size_t>(a.holdout - 1)
         ? test
         : train)
        .push_back(frames[k]);
  }
  calib::MultiFrameOptions o;
  o.mode = mode;
  o.initial = initial ? *initial : calib::SensorModel::nominal(type, *geometry);
  o.fixed_params = a.fix;
  o.loss = a.loss == "none"     ? calib::RobustLoss::kNone
           : a.loss == "cauchy" ? calib::RobustLoss::kCauchy
                                : calib::RobustLoss::kHuber;
  const calib::MultiFrameResult r = calib::fit_multi_frame(train, o);

  // Statistics: in-sample on the fitted frames; out-of-sample on the held-out ones (optical
  // mode: their attitude is solved with the calibrated model from their own stars).
  std::vector<calib::StarComparison> in_sample, out_of_sample;
  std::vector<std::array<double, 4>> arrows;
  for (std::size_t k = 0; k < train.size(); ++k) {
    if (!r.frames[k].used) continue;
    const auto c = calib::compare_frame(train[k], r.model, r.frames[k].base_from_reference);
    in_sample.insert(in_sample.end(), c.begin(), c.end());
    for (const auto& s : train[k].stars) {
      const Eigen::Vector3d ref =
          calib::base_direction_of(train[k], s, r.frames[k].base_from_reference);
      const auto p = r.model.base_direction_to_pixel(ref);
      if (p) arrows.push_back({s.x_px, s.y_px, s.x_px - p->x_px, s.y_px - p->y_px});
    }
  }
  for (const auto& f : test) {
    const Eigen::Matrix3d att = mode == calib::CalibrationMode::kOptical
                                    ? calib::solve_frame_attitude(f, r.model)
                                    : Eigen::Matrix3d::Identity();
    const auto c = calib::compare_frame(f, r.model, att);
    out_of_sample.insert(out_of_sample.end(), c.begin(), c.end());
  }
  const auto t_in = calib::table1_statistics(in_sample);
  const auto t_out = calib::table1_statistics(out_of_sample);

  calib::CalibrationRecord rec;
  rec.created_utc = now_utc_iso();
  rec.software_version = STARTRACK_VERSION;
  rec.mode = a.mode;
  rec.model = r.model;
  rec.param_free = r.param_free;
  rec.covariance = r.covariance;
  rec.warnings = r.warnings;
  rec.statistics = {{"in_sample", stats_json(t_in, "in-sample (stars of the fitted frames)")},
                    {"rms_px", r.rms_px},
                    {"stars_used", r.stars_used},
                    {"outliers_rejected", r.outliers_rejected},
                    {"chi_square", r.chi_square},
                    {"degrees_of_freedom", r.degrees_of_freedom},
                    {"covariance_ok", r.covariance_ok}};
  if (!test.empty()) {
    rec.statistics["out_of_sample"] = stats_json(
        t_out, mode == calib::CalibrationMode::kOptical
                   ? "out-of-sample (held-out frames; their attitude from their own stars)"
                   : "out-of-sample (held-out frames)");
  }
  if (type == calib::SensorModelType::kPhysical && r.covariance_ok) {
    const auto ang =
        calib::installation_difference(r.model, calib::SensorModel::nominal(type, *geometry));
    const Eigen::Matrix3d cov = calib::installation_covariance(r.model, r.covariance);
    rec.statistics["installation_vs_nominal_arcsec"] = {
        {"tilt_x", rad_to_arcsec(ang.tilt_x_rad)},
        {"tilt_y", rad_to_arcsec(ang.tilt_y_rad)},
        {"roll", rad_to_arcsec(ang.roll_rad)},
        {"sigma",
         {rad_to_arcsec(std::sqrt(cov(0, 0))), rad_to_arcsec(std::sqrt(cov(1, 1))),
          rad_to_arcsec(std::sqrt(cov(2, 2)))}}};
  }
  nlohmann::json prov_frames = nlohmann::json::array();
  for (std::size_t k = 0; k < frames.size(); ++k) {
    nlohmann::json pf =
        calib::to_json(calib::FramesDocument{*geometry, std::nullopt, {frames[k]}})["frames"][0];
    pf.erase("stars");
    pf["stars"] = frames[k].stars.size();
    prov_frames.push_back(pf);
  }
  rec.provenance = {{"inputs", a.inputs},         {"frames", prov_frames}, {"holdout", a.holdout},
                    {"model_requested", a.model}, {"loss", a.loss},        {"fixed", a.fix}};
  calib::finalize_record(rec);
  const std::filesystem::path out =
      a.out.empty() ? std::filesystem::path(STARTRACK_STATE_DIR) / "calibration.json"
                    : std::filesystem::path(a.out);
  calib::write_calibration_file(rec, out);
  if (!a.report_dir.empty()) {
    std::filesystem::create_directories(a.report_dir);
    std::ofstream(std::filesystem::path(a.report_dir) / "report.json")
        << calib::to_json(rec).dump(2) << "\n";
    write_residual_svg(std::filesystem::path(a.report_dir) / "residuals.svg", *geometry, arrows,
                       200.0);
    const double sigma_px =
        frames.front().stars.empty() ? 0.1 : frames.front().stars.front().sigma_px;
    write_histogram_svg(std::filesystem::path(a.report_dir) / "histograms.svg", arrows, sigma_px);
  }
  if (a.json) {
    nlohmann::json j = calib::to_json(rec);
    j["file"] = out.string();
    std::printf("%s\n", j.dump().c_str());
    return;
  }
  std::printf("calibration %s (%s, %s) written to %s\n", rec.id.c_str(), a.mode.c_str(),
              r.model.name(), out.c_str());
  std::printf(
      "  %zu frames fitted, %zu held out; %d stars used, %d outliers rejected; rms %.4f px; "
      "chi2/dof %.3f\n",
      train.size(), test.size(), r.stars_used, r.outliers_rejected, r.rms_px,
      r.chi_square / std::max(1, r.degrees_of_freedom));
  const auto line = [](const char* label, const calib::Table1Statistics& t) {
    std::printf(
        "  %-14s n=%4d RA rms %.3f\" (max %.2f\") Dec rms %.3f\" (max %.2f\") sigma_s %.3f\" "
        "true total %.3f\"\n",
        label, t.count, t.ra.rms_arcsec, t.ra.largest_abs_arcsec, t.dec.rms_arcsec,
        t.dec.largest_abs_arcsec, t.total_sigma_arcsec, t.total_true_rms_arcsec);
  };
  line("IN-SAMPLE", t_in);
  if (!test.empty()) line("OUT-OF-SAMPLE", t_out);
  const auto names = calib::param_names(r.model.type());
  for (std::size_t k = 0; k < names.size(); ++k) {
    const double sd = std::sqrt(
        std::max(0.0, r.covariance(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k))));
    if (r.param_free[k]) {
      std::printf("  %-8s %.9g +- %.3g\n", names[k].c_str(), r.model.params()[k], sd);
    } else {
      std::printf("  %-8s %.9g  (held)\n", names[k].c_str(), r.model.params()[k]);
    }
  }
  if (rec.statistics.contains("installation_vs_nominal_arcsec")) {
    std::printf("  installation vs nominal: %s\n",
                rec.statistics["installation_vs_nominal_arcsec"].dump().c_str());
  }
  for (const auto& w : r.warnings) std::printf("  warning: %s\n", w.c_str());
}

}  // namespace

void add_calibrate_command(CLI::App& app) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* c = app.add_subcommand(
      "calibrate",
      "Calibrate the sensor model (and, in leading mode, its installation on the base) against "
      "the stars.\nInput: calibration-frames JSON (matched stars with explicit reference "
      "directions, docs/calibration.md);\nimage solving does not feed it yet: use "
      "`seed_experiment --write-frames` or matches from `startrack solve`.");
  c->add_option("FRAMES", args->inputs, "calibration-frames JSON files")
      ->expected(0, 1 << 20)
      ->check(CLI::ExistingFile);
  c->add_option("--mode", args->mode,
                "optical (any pointing, attitude per frame) or leading "
                "(known base attitude per frame)")
      ->check(CLI::IsMember({"optical", "leading"}));
  c->add_option("--model", args->model, "affine6 | poly14 | physical")
      ->check(CLI::IsMember({"affine6", "poly14", "physical"}));
  c->add_option("--holdout", args->holdout,
                "hold out every K-th frame for out-of-sample scores (0: none)");
  c->add_option("--out", args->out,
                "calibration file to write (default: state dir calibration.json; "
                "the previous one is kept as calibration.<id>.json)");
  c->add_option("--report", args->report_dir,
                "write report.json, residuals.svg (vector field) and histograms.svg to DIR");
  c->add_option("--fix", args->fix,
                "hold a parameter at its start (repeatable; default: the mode's gauge)");
  c->add_option("--loss", args->loss, "huber | cauchy | none")
      ->check(CLI::IsMember({"huber", "cauchy", "none"}));
  c->add_option("--validate", args->validate,
                "only load and validate a calibration file; names what is wrong");
  c->add_flag("--json", args->json, "print the calibration as one JSON object");
  add_calibrate_remote_options(*c, std::shared_ptr<const std::string>(args, &args->mode),
                               std::shared_ptr<const std::string>(args, &args->model),
                               [args] { run(*args); });
}

}  // namespace startrack::cli
