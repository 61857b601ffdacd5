// `startrack calibrate FRAMES...`: calibration against the stars (docs/calibration.md).
//
// Input, any mix of:
//   - image files (FITS, PNG, TIFF, JPEG): each is solved with core/solve's FrameSolver
//     (pattern database --db, starting sensor model from --sensor FILE.yaml or --initial
//     CALIBRATION.json), and its matched stars become a calibration frame through
//     core/solve/calibration_frames.hpp, the same code the daemon's remote calibration uses.
//     Time, site, weather and DUT1 come from the FITS keywords
//     (adapters/fits/observation_keywords.hpp) unless given as options, which win. Frames
//     that do not solve are named on stderr and skipped.
//   - calibration-frames JSON documents (core/calib/frames_json.hpp; `--write-frames`
//     writes one, `seed_experiment --write-frames` too).
//
// Output: a calibration file (atomic, previous kept), a summary (or --json), and with
// --report DIR: report.json, residuals.svg and histograms.svg (residual vector field over the
// detector).
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "adapters/fits/image_io.hpp"
#include "adapters/fits/observation_keywords.hpp"
#include "adapters/sim_output/sensor_file.hpp"
#include "core/calib/calibration_file.hpp"
#include "core/calib/calibration_run.hpp"
#include "core/calib/frames_json.hpp"
#include "core/calib/multi_frame_fit.hpp"
#include "core/calib/validation.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/common/version.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/image/image_view.hpp"
#include "core/solve/calibration_frames.hpp"
#include "core/solve/frame_solver.hpp"
#include "tools/startrack/commands.hpp"
#include "tools/startrack/progress.hpp"
#include "tools/startrack/state_paths.hpp"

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
  // Image inputs.
  std::string db;
  std::string sensor;   // sensor description (YAML): the nominal geometry and model
  std::string initial;  // or a calibration file: its model solves the images and starts the fit
  std::string time;     // UTC mid-exposure (one image only)
  std::optional<double> wavelength_um;
  double centroid_sigma_px = 0.0;
  std::string write_frames;
  // The site, weather and DUT1 options are registered by cmd_calibrate_remote.cpp (they
  // serve --remote too); read here from their CLI11 options.
  const CLI::Option* site_lon = nullptr;
  const CLI::Option* site_lat = nullptr;
  const CLI::Option* site_height = nullptr;
  const CLI::Option* pressure = nullptr;
  const CLI::Option* temperature = nullptr;
  const CLI::Option* humidity = nullptr;
  const CLI::Option* dut1 = nullptr;
};

std::optional<double> value_of(const CLI::Option* o) {
  if (o == nullptr || o->count() == 0) return std::nullopt;
  return o->as<double>();
}

bool is_json_input(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return ext == ".json";
}

// Everything the fit gets, and where it came from.
struct Inputs {
  std::optional<calib::NominalGeometry> geometry;
  std::optional<calib::SensorModel> initial;
  std::vector<calib::CalibrationFrame> frames;
  std::vector<nlohmann::json> frame_sources;  // per frame: file, time/site/weather sources
  std::vector<std::pair<std::string, std::string>> skipped;  // image, why
  int images = 0;
};

void add_geometry(Inputs& in, const calib::NominalGeometry& g, const std::string& source) {
  if (in.geometry &&
      (in.geometry->width_px != g.width_px || in.geometry->height_px != g.height_px ||
       in.geometry->focal_length_px != g.focal_length_px)) {
    throw InputError(source + ": its detector geometry differs from the first input's");
  }
  in.geometry = g;
}

void read_frames_document(Inputs& in, const std::string& path, calib::SensorModelType type) {
  std::ifstream f(path);
  if (!f) throw InputError("cannot open " + path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(f);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not valid JSON: " + e.what());
  }
  calib::FramesDocument d = calib::frames_document_from_json(j, path);
  add_geometry(in, d.geometry, path);
  if (d.initial_model && d.initial_model->type() == type && !in.initial) {
    in.initial = d.initial_model;
  }
  for (auto& fr : d.frames) {
    in.frame_sources.push_back({{"file", path}, {"frame", fr.name}});
    in.frames.push_back(std::move(fr));
  }
}

// The images: each solved with the starting model, its matched stars converted to a
// calibration frame by the daemon's code (core/solve/calibration_frames.hpp).
void read_images(Inputs& in, const CalibrateArgs& a, const std::vector<std::string>& images,
                 calib::CalibrationMode mode, calib::SensorModelType type) {
  if (images.empty()) return;
  if (a.sensor.empty() == a.initial.empty()) {
    throw InputError(
        "image inputs need the starting sensor model: give --sensor FILE.yaml (the nominal "
        "design) or --initial CALIBRATION.json (a previous calibration), not both");
  }
  if (!a.time.empty() && images.size() > 1) {
    throw InputError("--time gives one instant: it only makes sense for one image, not " +
                     std::to_string(images.size()) +
                     " (per-image times come from the FITS keywords DATE-AVG or DATE-OBS)");
  }
  // The model that solves the images (and starts the fit when it has the requested type).
  std::optional<calib::SensorModel> solving;
  if (!a.sensor.empty()) {
    const sim::SensorDescription d = sim_output::load_sensor_description(a.sensor);
    solving = calib::SensorModel::nominal(calib::SensorModelType::kPhysical, d.nominal_geometry());
  } else {
    const calib::CalibrationRecord r = calib::read_calibration_file(a.initial);
    solving = r.model;
  }
  add_geometry(in, solving->geometry(), a.sensor.empty() ? a.initial : a.sensor);
  if (solving->type() == type && !in.initial) in.initial = solving;

  adapters::ObservationOverrides over;
  if (!a.time.empty()) over.utc_mid = astro::parse_utc_iso8601(a.time, "--time");
  const auto lon = value_of(a.site_lon), lat = value_of(a.site_lat);
  if (lon.has_value() != lat.has_value()) {
    throw InputError("site: give both --site-lon and --site-lat (or neither)");
  }
  if (lon) {
    over.site = astro::make_site_deg(*lon, *lat, value_of(a.site_height).value_or(0.0),
                                     "--site-lon/--site-lat/--site-height");
  } else if (value_of(a.site_height)) {
    throw InputError("--site-height without --site-lon/--site-lat");
  }
  over.dut1_s = value_of(a.dut1);
  over.pressure_hpa = value_of(a.pressure);
  over.temperature_c = value_of(a.temperature);
  over.relative_humidity = value_of(a.humidity);
  over.wavelength_um = a.wavelength_um;

  const ident::PatternDatabase db =
      ident::PatternDatabase::open(a.db.empty() ? default_database_path() : a.db);
  solve::SolverOptions options;
  options.tracking = false;  // the frames are independent (hours apart, any pointing)
  options.centroid_sigma_px = a.centroid_sigma_px;
  const solve::FrameSolver solver(db, options);
  bool warned_pressure = false;
  ProgressBar bar("calibrate: solving images", images.size());
  std::size_t done = 0;
  for (const std::string& file : images) {
    ++in.images;
    const adapters::LoadedImage loaded = adapters::read_image(file);
    const adapters::ObservationKeywords keywords =
        adapters::read_observation_keywords(loaded, file);
    const adapters::Observation obs = adapters::resolve_observation(keywords, over, file);
    if (!obs.time) {
      throw InputError(file +
                       ": no time of exposure: give --time (one image) or the FITS keyword "
                       "DATE-AVG or DATE-OBS (UTC)");
    }
    if (mode == calib::CalibrationMode::kLeading && !obs.site) {
      throw InputError(file +
                       ": leading mode needs the site: give --site-lon/--site-lat or the FITS "
                       "keywords OBSGEO-B/-L/-H or SITELAT/SITELONG");
    }
    if (mode == calib::CalibrationMode::kLeading && !obs.pressure_known && !warned_pressure) {
      warned_pressure = true;
      std::fprintf(stderr,
                   "startrack calibrate: warning: %s has no air pressure (--pressure or the "
                   "PRESSURE keyword): refraction left out of the references\n",
                   file.c_str());
    }
    solve::FrameConditions conditions;
    conditions.time = obs.time;  // with obs.dut1_s
    conditions.site = obs.site;
    conditions.eop.dut1_s = obs.dut1_s;
    conditions.weather = obs.weather;
    const solve::FrameSolution s =
        solver.solve(image::view_of(loaded.pixels), loaded.bit_depth <= 16 ? loaded.bit_depth : 16,
                     *solving, conditions);
    bar.update(++done);
    const bool solved =
        s.status == solve::SolveStatus::kValid || s.status == solve::SolveStatus::kDegraded;
    if (!solved) {
      const std::string why = std::string(solve::to_string(s.status)) +
                              (s.reason.empty() ? std::string() : ": " + s.reason);
      std::fprintf(stderr, "startrack calibrate: %s not solved, skipped (%s)\n", file.c_str(),
                   why.c_str());
      in.skipped.emplace_back(file, why);
      continue;
    }
    const solve::MatchedFrame matched{file, conditions, s.matched};
    in.frames.push_back(mode == calib::CalibrationMode::kLeading
                            ? solve::leading_calibration_frame(matched)
                            : solve::optical_calibration_frame(matched));
    nlohmann::json src{{"file", file},
                       {"solve_status", solve::to_string(s.status)},
                       {"matched", s.matched.size()},
                       {"time_source", obs.time_source},
                       {"dut1_source", obs.dut1_source}};
    if (mode == calib::CalibrationMode::kLeading) {
      src["site_source"] = obs.site_source;
      src["weather_source"] = obs.weather_source.empty() ? "defaults" : obs.weather_source;
    }
    in.frame_sources.push_back(std::move(src));
  }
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
  Inputs in;
  std::vector<std::string> images;
  for (const std::string& path : a.inputs) {
    if (is_json_input(path)) {
      read_frames_document(in, path, type);
    } else {
      images.push_back(path);
    }
  }
  read_images(in, a, images, mode, type);
  const std::vector<calib::CalibrationFrame>& frames = in.frames;
  const std::optional<calib::NominalGeometry>& geometry = in.geometry;
  const std::optional<calib::SensorModel>& initial = in.initial;
  const std::size_t needed = static_cast<std::size_t>(std::max(1, a.holdout));
  if (frames.size() < needed) {
    std::ostringstream m;
    m << "only " << frames.size() << " usable frames";
    if (in.images > 0) {
      m << " (" << in.skipped.size() << " of " << in.images << " images not solved";
      for (const auto& [file, why] : in.skipped) m << "; " << file << ": " << why;
      m << ")";
    }
    m << ": the fit needs at least " << needed
      << (a.holdout > 1 ? " (--holdout " + std::to_string(a.holdout) + " holds out every " +
                              std::to_string(a.holdout) + "-th)"
                        : std::string());
    throw InputError(m.str());
  }
  if (in.images > 0) {
    std::fprintf(stderr, "startrack calibrate: %d images, %d solved, %zu skipped\n", in.images,
                 in.images - static_cast<int>(in.skipped.size()), in.skipped.size());
  }
  if (!a.write_frames.empty()) {
    calib::FramesDocument doc{*geometry, initial, frames};
    const std::filesystem::path tmp = a.write_frames + ".tmp";
    {
      std::ofstream o(tmp);
      o << calib::to_json(doc).dump(1) << "\n";
      if (!o) throw InputError("cannot write " + tmp.string() + " (--write-frames)");
    }
    std::filesystem::rename(tmp, a.write_frames);
  }
  calib::CalibrationRunOptions o;
  o.fit.mode = mode;
  o.fit.initial = initial ? *initial : calib::SensorModel::nominal(type, *geometry);
  o.fit.fixed_params = a.fix;
  o.fit.loss = a.loss == "none"     ? calib::RobustLoss::kNone
               : a.loss == "cauchy" ? calib::RobustLoss::kCauchy
                                    : calib::RobustLoss::kHuber;
  o.holdout_every = static_cast<std::size_t>(std::max(0, a.holdout));
  const calib::CalibrationRun run = calib::run_calibration(frames, o);
  const calib::MultiFrameResult& r = run.fit;

  // The report's residual field: every star of the fitted frames (outliers too).
  std::vector<std::array<double, 4>> arrows;
  for (std::size_t k = 0; k < run.fitted.size(); ++k) {
    if (!r.frames[k].used) continue;
    const calib::CalibrationFrame& f = frames[run.fitted[k]];
    for (const auto& s : f.stars) {
      const Eigen::Vector3d ref = calib::base_direction_of(f, s, r.frames[k].base_from_reference);
      const auto p = r.model.base_direction_to_pixel(ref);
      if (p) arrows.push_back({s.x_px, s.y_px, s.x_px - p->x_px, s.y_px - p->y_px});
    }
  }

  calib::CalibrationRecord rec =
      calib::calibration_record(run, mode, std::chrono::system_clock::now(), software_version());
  nlohmann::json prov_frames = calib::frames_provenance(frames, o.holdout_every);
  for (std::size_t k = 0; k < frames.size(); ++k) prov_frames[k]["source"] = in.frame_sources[k];
  nlohmann::json skipped = nlohmann::json::array();
  for (const auto& [file, why] : in.skipped) skipped.push_back({{"file", file}, {"reason", why}});
  rec.provenance = {{"inputs", a.inputs},   {"frames", prov_frames},
                    {"holdout", a.holdout}, {"model_requested", a.model},
                    {"loss", a.loss},       {"fixed", a.fix},
                    {"images", in.images},  {"images_skipped", skipped}};
  calib::finalize_record(rec);
  const std::filesystem::path out =
      a.out.empty() ? std::filesystem::path(STARTRACK_STATE_DIR) / "calibration.json"
                    : std::filesystem::path(a.out);
  if (out.has_parent_path()) {
    std::error_code error;
    std::filesystem::create_directories(out.parent_path(), error);
    if (error) {
      throw InputError("calibration file " + out.string() +
                       " (--out): cannot create its folder: " + error.message());
    }
  }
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
      run.fitted.size(), run.held_out.size(), r.stars_used, r.outliers_rejected, r.rms_px,
      r.chi_square / std::max(1, r.degrees_of_freedom));
  if (in.images > 0) {
    std::printf("  %d images: %d solved, %zu skipped\n", in.images,
                in.images - static_cast<int>(in.skipped.size()), in.skipped.size());
  }
  const auto line = [](const char* label, const calib::Table1Statistics& t) {
    std::printf(
        "  %-14s n=%4d RA rms %.3f\" (max %.2f\") Dec rms %.3f\" (max %.2f\") sigma_s %.3f\" "
        "true total %.3f\"\n",
        label, t.count, t.ra.rms_arcsec, t.ra.largest_abs_arcsec, t.dec.rms_arcsec,
        t.dec.largest_abs_arcsec, t.total_sigma_arcsec, t.total_true_rms_arcsec);
  };
  line("IN-SAMPLE", run.in_sample);
  if (run.out_of_sample) line("OUT-OF-SAMPLE", *run.out_of_sample);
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
      "the stars.\nInputs: image files (FITS, PNG, TIFF, JPEG), each solved with the pattern "
      "database and the\nstarting model (--sensor or --initial), time/site/weather from the FITS "
      "keywords or the options;\nand/or calibration-frames JSON (matched stars with explicit "
      "reference directions, docs/calibration.md).\nLeading mode: the base is leveled and "
      "north-aligned in every frame.");
  c->add_option("FRAMES", args->inputs,
                "image files (solved here) and/or calibration-frames JSON files (*.json)")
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
  std::vector<CLI::Option*> local_only;
  local_only.push_back(c->add_option(
      "--db", args->db, "images: pattern database (default " + default_database_path() + ")"));
  local_only.push_back(c->add_option(
      "--sensor", args->sensor,
      "images: sensor description (YAML, as `startrack simulate` reads it): the nominal "
      "geometry; the nominal model solves the images and starts the fit"));
  local_only.push_back(c->add_option(
      "--initial", args->initial,
      "images: a calibration file instead of --sensor: its model solves the images and starts "
      "the fit when it is of the --model type"));
  local_only.push_back(c->add_option(
      "--time", args->time,
      "images: UTC of mid-exposure, ISO 8601, for ONE image (else from the FITS keywords "
      "DATE-AVG, or DATE-OBS + EXPTIME/2)"));
  local_only.push_back(
      c->add_option("--wavelength", args->wavelength_um,
                    "images: effective wavelength, um (else WAVELENG, else 0.55)"));
  local_only.push_back(c->add_option(
      "--centroid-sigma", args->centroid_sigma_px,
      "images: centroid noise per axis, px (0 = the extractor's estimate per frame)"));
  local_only.push_back(c->add_option(
      "--write-frames", args->write_frames,
      "write the matched stars with their reference directions (calibration-frames JSON) "
      "to F, for reuse as input"));
  add_calibrate_remote_options(*c, std::shared_ptr<const std::string>(args, &args->mode),
                               std::shared_ptr<const std::string>(args, &args->model),
                               [args] { run(*args); });
  // The site, weather and DUT1 options of --remote serve the local fit of images too: they
  // override the FITS keywords there.
  CLI::Option* remote = c->get_option("--remote");
  for (CLI::Option* o : local_only) remote->excludes(o);
  const auto shared = [&](const char* name, const std::string& description) {
    CLI::Option* o = c->get_option(name);
    o->remove_needs(remote);
    o->description(description);
    return o;
  };
  args->site_lon = shared("--site-lon",
                          "site east longitude, deg (images: overrides OBSGEO-L/SITELONG; "
                          "--remote: overrides the daemon's site)");
  args->site_lat =
      shared("--site-lat", "site geodetic latitude, deg (images: overrides OBSGEO-B/SITELAT)");
  args->site_height =
      shared("--site-height", "site height above WGS84, m (images: overrides OBSGEO-H/SITEELEV)");
  args->pressure = shared("--pressure",
                          "air pressure, hPa, for refraction (images: overrides PRESSURE; "
                          "none anywhere = no refraction)");
  args->temperature = shared("--temperature", "air temperature, deg C (overrides TEMPERAT)");
  args->humidity =
      shared("--humidity", "relative humidity, fraction 0..1 (overrides RELHUM, or HUMIDITY in %)");
  args->dut1 = shared("--dut1", "UT1 - UTC, s (images: overrides DUT1; else 0)");
}

}  // namespace startrack::cli
