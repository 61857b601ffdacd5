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
// --report DIR: report.json and the figures (adapters/svg): residuals.svg (residual vector
// field over the detector with a scale arrow), radius.svg (residual against radius),
// frames.svg (RMS per frame), each before (starting model) and after (calibrated), and
// histograms.svg. The text summary gives angles in arcsec, never radians.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "adapters/config/mounting_yaml.hpp"
#include "adapters/fits/image_io.hpp"
#include "adapters/fits/observation_keywords.hpp"
#include "adapters/ins_file/ins_file.hpp"
#include "adapters/sim_output/sensor_file.hpp"
#include "adapters/svg/svg_figure.hpp"
#include "core/astro/posix_time.hpp"
#include "core/attitude/base_attitude_series.hpp"
#include "core/attitude/mounting.hpp"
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
  // Leading mode: the head's nominal mounting ("ELEV,AZ,ROT" deg or a YAML file with a
  // `mounting` section; empty = nominal), hold the lens (fit the installation only), fit a
  // constant time offset of the base attitudes (needs per-frame base attitudes).
  std::string mounting;
  std::string base_attitude;  // images, leading: the INS file (adapters/ins_file)
  // The half window (s) the INS samples are smoothed over to each image's mid-exposure
  // (attitude::BaseAttitudeSeries::smoothed_at; 0 = interpolated).
  double base_smoothing_s = attitude::kCalibrationHalfWindowS;
  bool installation_only = false;
  bool time_offset = false;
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

// The INS file's samples as one series for the whole file (its own limits: every sample
// kept, no "now"; gaps and holds as the daemon's defaults). A refused sample (out of order,
// non-finite, not a rotation) is an error naming the file.
attitude::BaseAttitudeSeries base_attitude_series_of(const std::string& path) {
  const std::vector<attitude::BaseAttitudeSample> samples = ins_file::read_ins_file(path);
  if (samples.size() < 2) {
    throw InputError(path + " (--base-attitude): " + std::to_string(samples.size()) +
                     " samples; at least 2 are needed to interpolate");
  }
  attitude::BaseAttitudeLimits limits;
  limits.max_samples = samples.size() + 2;
  const double span_s = 1e-9 * static_cast<double>(samples.back().utc_ns - samples.front().utc_ns);
  limits.max_span_s = std::max(limits.max_span_s, span_s + 1.0);
  limits.max_age_s = limits.max_span_s;
  attitude::BaseAttitudeSeries series(limits);
  std::size_t k = 0;
  for (const attitude::BaseAttitudeSample& sample : samples) {
    ++k;
    const attitude::SampleResult r = series.add(sample, std::numeric_limits<std::int64_t>::max());
    if (r.refusal != attitude::SampleRefusal::kNone) {
      throw InputError(path + " (--base-attitude): sample " + std::to_string(k) + ": " + r.reason);
    }
  }
  return series;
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

  // The base's attitude per frame: the INS file's samples, interpolated to each image's
  // mid-exposure (the daemon's series; the whole file kept).
  std::optional<attitude::BaseAttitudeSeries> base_series;
  if (!a.base_attitude.empty()) {
    if (mode != calib::CalibrationMode::kLeading) {
      throw InputError("--base-attitude: only in leading mode (--mode leading)");
    }
    base_series = base_attitude_series_of(a.base_attitude);
  }
  const ident::PatternDatabase db =
      ident::PatternDatabase::open(a.db.empty() ? default_database_path() : a.db);
  solve::SolverOptions options;
  options.tracking = false;  // the frames are independent (hours apart, any pointing)
  options.centroid_sigma_px = a.centroid_sigma_px;
  if (!a.mounting.empty()) {
    options.base_from_head = config::read_mounting_option(a.mounting, "--mounting");
  }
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
    if (base_series) {
      const attitude::LookupResult looked =
          base_series->smoothed_at(astro::posix_ns_from_utc(obs.time->utc), a.base_smoothing_s);
      if (!looked.reference) {
        const std::string why = "no base attitude from " + a.base_attitude + ": " + looked.reason;
        std::fprintf(stderr, "startrack calibrate: %s skipped (%s)\n", file.c_str(), why.c_str());
        in.skipped.emplace_back(file, why);
        bar.update(++done);
        continue;
      }
      conditions.base_reference = looked.reference;
    } else if (mode == calib::CalibrationMode::kLeading && keywords.base_angles) {
      // The camera's record of the base attitude (no rate: no time offset from these).
      attitude::BaseReference b;
      b.ned_from_base = frames::ned_from_base_of(*keywords.base_angles);
      b.source = file + " keywords BASEYAW/BASEPIT/BASEROL";
      conditions.base_reference = b;
    }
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
      src["base_attitude_source"] = base_series ? a.base_attitude
                                    : keywords.base_angles
                                        ? file + " keywords BASEYAW/BASEPIT/BASEROL"
                                        : std::string("leveled, north-aligned (none given)");
      src["site_source"] = obs.site_source;
      src["weather_source"] = obs.weather_source.empty() ? "defaults" : obs.weather_source;
    }
    in.frame_sources.push_back(std::move(src));
  }
}

// ---- The report's figures (--report DIR): what the fit did, for a person to read ----

// One star of a fitted frame: measured pixel and its residual (measured - model pixel) with
// the starting model (before) and the fitted one (after), px.
struct StarResidual {
  std::size_t frame = 0;  // index into CalibrationRun::fitted
  double x_px = 0.0, y_px = 0.0;
  bool has_before = false;
  double dx_before_px = 0.0, dy_before_px = 0.0;
  double dx_after_px = 0.0, dy_after_px = 0.0;
};

struct ReportData {
  std::vector<StarResidual> stars;
  std::vector<std::string> frame_names;  // per fitted frame
  calib::NominalGeometry geometry;
  double arcsec_per_px = 0.0;  // at the centre, through the nominal focal length
  double sigma_px = 0.0;       // the stars' stated centroid sigma (the first star's)
};

// Every star of the used fitted frames (outliers too). Before: the starting model with each
// frame's attitude solved from its stars through it (optical), or the known base attitude
// (leading); a frame whose before-attitude cannot be solved has no before residuals.
ReportData report_data(std::span<const calib::CalibrationFrame> frames,
                       const calib::CalibrationRun& run, const calib::SensorModel& initial,
                       const calib::NominalGeometry& geometry) {
  ReportData d;
  d.geometry = geometry;
  d.arcsec_per_px = rad_to_arcsec(1.0 / geometry.focal_length_px);
  const calib::MultiFrameResult& r = run.fit;
  for (std::size_t k = 0; k < run.fitted.size(); ++k) {
    const calib::CalibrationFrame& f = frames[run.fitted[k]];
    d.frame_names.push_back(f.name);
    if (!r.frames[k].used) continue;
    std::optional<Eigen::Matrix3d> before;
    try {
      before = f.reference_frame == calib::ReferenceFrame::kObservedEnu
                   ? r.frames[k].base_from_reference
                   : calib::solve_frame_attitude(f, initial);
    } catch (const InputError&) {
      before.reset();
    }
    for (const auto& s : f.stars) {
      if (d.sigma_px == 0.0) d.sigma_px = s.sigma_px;
      const auto after = r.model.base_direction_to_pixel(
          calib::base_direction_of(f, s, r.frames[k].base_from_reference));
      if (!after) continue;
      StarResidual e{k, s.x_px, s.y_px};
      e.dx_after_px = s.x_px - after->x_px;
      e.dy_after_px = s.y_px - after->y_px;
      if (before) {
        const auto p = initial.base_direction_to_pixel(calib::base_direction_of(f, s, *before));
        if (p) {
          e.has_before = true;
          e.dx_before_px = s.x_px - p->x_px;
          e.dy_before_px = s.y_px - p->y_px;
        }
      }
      d.stars.push_back(e);
    }
  }
  if (d.sigma_px == 0.0) d.sigma_px = 0.1;
  return d;
}

// RMS per axis of the residuals, px (the fit's rms_px convention).
double rms_per_axis_px(const std::vector<StarResidual>& stars, bool before,
                       std::optional<std::size_t> frame = std::nullopt) {
  double sum2 = 0.0;
  int n = 0;
  for (const StarResidual& e : stars) {
    if ((before && !e.has_before) || (frame && e.frame != *frame)) continue;
    const double dx = before ? e.dx_before_px : e.dx_after_px;
    const double dy = before ? e.dy_before_px : e.dy_after_px;
    sum2 += dx * dx + dy * dy;
    n += 2;
  }
  return n > 0 ? std::sqrt(sum2 / n) : 0.0;
}

// 1, 2 or 5 x 10^n nearest below `v` (a scale-arrow length).
double nice_below(double v) {
  if (!(v > 0.0)) return 1.0;
  const double mag = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {5.0, 2.0, 1.0}) {
    if (m * mag <= v) return m * mag;
  }
  return mag;
}

std::string sig3(double v) {
  char s[48];
  std::snprintf(s, sizeof s, "%.3g", v);
  return s;
}

std::string fixed(double v, int decimals) {
  char s[48];
  std::snprintf(s, sizeof s, "%.*f", decimals, v);
  return s;
}

const char* stage_name(bool before) {
  return before ? "before: starting model" : "after: calibrated model";
}

// Residual vector field over the detector (axes in px, rows down), before and after, each
// exaggerated so that its RMS residual is drawn as 4 % of the detector, with a scale arrow.
std::string residual_field_svg(const ReportData& d) {
  const calib::NominalGeometry& g = d.geometry;
  std::vector<adapters::svg::Plot> panels;
  for (const bool before : {true, false}) {
    adapters::svg::Plot p(stage_name(before), {"detector x (px)", -0.5, g.width_px - 0.5},
                          {"detector y (px), rows down", -0.5, g.height_px - 0.5, true}, true);
    const double rms = rms_per_axis_px(d.stars, before);
    const double exaggeration = rms > 0.0 ? 0.04 * std::max(g.width_px, g.height_px) / rms : 1.0;
    for (const StarResidual& e : d.stars) {
      if (before && !e.has_before) continue;
      const double dx = before ? e.dx_before_px : e.dx_after_px;
      const double dy = before ? e.dy_before_px : e.dy_after_px;
      p.point(e.x_px, e.y_px, "black", 1.2);
      p.arrow(e.x_px, e.y_px, e.x_px + exaggeration * dx, e.y_px + exaggeration * dy, "red");
    }
    const double length_px = nice_below(2.0 * rms);
    p.scale_arrow(
        length_px * exaggeration,
        "residual " + sig3(length_px) + " px = " + sig3(length_px * d.arcsec_per_px) + " arcsec",
        "red");
    p.note("arrows: measured - model pixel, x " + fixed(exaggeration, 0));
    p.note("rms per axis " + sig3(rms) + " px = " + sig3(rms * d.arcsec_per_px) + " arcsec");
    panels.push_back(std::move(p));
  }
  return adapters::svg::document(
      "Calibration residuals over the detector (" + std::to_string(d.stars.size()) + " stars)",
      panels);
}

// |residual| (arcsec) against the distance from the detector centre (px), with the RMS in
// radius bins, before and after.
std::string residual_radius_svg(const ReportData& d) {
  const double cx = 0.5 * (d.geometry.width_px - 1), cy = 0.5 * (d.geometry.height_px - 1);
  const double r_max = std::hypot(cx + 0.5, cy + 0.5);
  constexpr int kBins = 8;
  std::vector<adapters::svg::Plot> panels;
  for (const bool before : {true, false}) {
    double top = 0.0;
    std::vector<std::pair<double, double>> points;
    std::vector<double> sum2(kBins, 0.0);
    std::vector<int> count(kBins, 0);
    for (const StarResidual& e : d.stars) {
      if (before && !e.has_before) continue;
      const double r = std::hypot(e.x_px - cx, e.y_px - cy);
      const double a = d.arcsec_per_px * (before ? std::hypot(e.dx_before_px, e.dy_before_px)
                                                 : std::hypot(e.dx_after_px, e.dy_after_px));
      points.emplace_back(r, a);
      top = std::max(top, a);
      const int b = std::min(kBins - 1, static_cast<int>(r / r_max * kBins));
      sum2[static_cast<std::size_t>(b)] += a * a;
      ++count[static_cast<std::size_t>(b)];
    }
    adapters::svg::Plot p(stage_name(before),
                          {"distance from the detector centre (px)", 0.0, r_max},
                          {"|residual| (arcsec)", 0.0, top > 0.0 ? 1.05 * top : 1.0});
    for (const auto& [r, a] : points) p.point(r, a, "steelblue", 1.5);
    std::vector<std::pair<double, double>> line;
    for (int b = 0; b < kBins; ++b) {
      if (count[static_cast<std::size_t>(b)] == 0) continue;
      line.emplace_back((b + 0.5) * r_max / kBins, std::sqrt(sum2[static_cast<std::size_t>(b)] /
                                                             count[static_cast<std::size_t>(b)]));
    }
    p.polyline(line, "red");
    p.legend("stars", "steelblue");
    p.legend("RMS |residual| per radius bin", "red");
    panels.push_back(std::move(p));
  }
  return adapters::svg::document("Residual against radius", panels);
}

// RMS per axis of each fitted frame (arcsec), before and after.
std::string frame_rms_svg(const ReportData& d) {
  const std::size_t n = d.frame_names.size();
  std::vector<adapters::svg::Plot> panels;
  for (const bool before : {true, false}) {
    std::vector<double> rms(n, 0.0);
    double top = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      rms[k] = d.arcsec_per_px * rms_per_axis_px(d.stars, before, k);
      top = std::max(top, rms[k]);
    }
    adapters::svg::Plot p(stage_name(before),
                          {"fitted frame (index)", -0.5, static_cast<double>(n) - 0.5},
                          {"rms residual per axis (arcsec)", 0.0, top > 0.0 ? 1.1 * top : 1.0});
    for (std::size_t k = 0; k < n; ++k) {
      const double x = static_cast<double>(k);
      p.bar(x - 0.35, x + 0.35, 0.0, rms[k], before ? "darkorange" : "steelblue");
    }
    p.note("all frames: " + sig3(d.arcsec_per_px * rms_per_axis_px(d.stars, before)) +
           " arcsec per axis");
    p.note("frame k: the k-th fitted frame of the provenance");
    panels.push_back(std::move(p));
  }
  return adapters::svg::document("Residual RMS per frame", panels);
}

// Histograms of the x and y residuals after the fit (px) with the Gaussian of the stated sigma.
std::string histogram_svg(const ReportData& d) {
  constexpr int kBins = 41;
  const double sigma = d.sigma_px, half = 5.0 * sigma, width = 2.0 * half / kBins;
  const double peak = static_cast<double>(d.stars.size()) * width / (std::sqrt(2.0 * kPi) * sigma);
  std::vector<adapters::svg::Plot> panels;
  for (int axis = 0; axis < 2; ++axis) {
    std::vector<int> count(kBins, 0);
    int top = 0;
    for (const StarResidual& e : d.stars) {
      const double v = axis == 0 ? e.dx_after_px : e.dy_after_px;
      const int b = static_cast<int>(std::floor((v + half) / width));
      if (b >= 0 && b < kBins) top = std::max(top, ++count[static_cast<std::size_t>(b)]);
    }
    adapters::svg::Plot p(std::string(axis == 0 ? "x" : "y") + " residual after the fit",
                          {std::string(axis == 0 ? "x" : "y") + " residual (px)", -half, half},
                          {"stars per bin", 0.0, 1.15 * std::max(peak, static_cast<double>(top))});
    for (int b = 0; b < kBins; ++b) {
      const double lo = -half + b * width;
      p.bar(lo, lo + 0.9 * width, 0.0, count[static_cast<std::size_t>(b)], "steelblue");
    }
    std::vector<std::pair<double, double>> gauss;
    for (int i = 0; i <= 4 * kBins; ++i) {
      const double v = -half + i * width / 4.0;
      gauss.emplace_back(v, peak * std::exp(-0.5 * v * v / (sigma * sigma)));
    }
    p.polyline(gauss, "red");
    p.legend("stars", "steelblue");
    p.legend("Gaussian, stated sigma " + fixed(sigma, 4) +
                 " px = " + fixed(sigma * d.arcsec_per_px, 3) + " arcsec",
             "red");
    panels.push_back(std::move(p));
  }
  return adapters::svg::document("Residual histograms (calibrated model)", panels);
}

void write_report(const std::filesystem::path& dir, const calib::CalibrationRecord& rec,
                  const ReportData& d) {
  std::filesystem::create_directories(dir);
  adapters::svg::write_file(dir / "report.json", calib::to_json(rec).dump(2) + "\n");
  adapters::svg::write_file(dir / "residuals.svg", residual_field_svg(d));
  adapters::svg::write_file(dir / "radius.svg", residual_radius_svg(d));
  adapters::svg::write_file(dir / "frames.svg", frame_rms_svg(d));
  adapters::svg::write_file(dir / "histograms.svg", histogram_svg(d));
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
  // Every parameter but the installation angles (the physical model's rx, ry, rz) held.
  if (a.installation_only) calib::hold_all_but_installation(o.fit, type, "--installation-only");
  if (!a.mounting.empty())
    o.fit.base_from_head = config::read_mounting_option(a.mounting, "--mounting");
  o.fit.estimate_time_offset = a.time_offset;
  o.fit.loss = a.loss == "none"     ? calib::RobustLoss::kNone
               : a.loss == "cauchy" ? calib::RobustLoss::kCauchy
                                    : calib::RobustLoss::kHuber;
  o.holdout_every = static_cast<std::size_t>(std::max(0, a.holdout));
  const calib::CalibrationRun run = calib::run_calibration(frames, o);
  const calib::MultiFrameResult& r = run.fit;

  // A leading fit saw its frames in the head frame of the mounting it used.
  const ReportData report = report_data(mode == calib::CalibrationMode::kLeading
                                            ? calib::frames_in_head(frames, r.base_from_head)
                                            : frames,
                                        run, o.fit.initial, *geometry);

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
      a.out.empty() ? state_dir() / "calibration.json" : std::filesystem::path(a.out);
  if (out.has_parent_path()) {
    std::error_code error;
    std::filesystem::create_directories(out.parent_path(), error);
    if (error) {
      throw InputError("calibration file " + out.string() +
                       " (--out): cannot create its folder: " + error.message());
    }
  }
  calib::write_calibration_file(rec, out);
  if (!a.report_dir.empty()) write_report(a.report_dir, rec, report);
  if (a.json) {
    nlohmann::json j = calib::to_json(rec);
    j["file"] = out.string();
    std::printf("%s\n", j.dump().c_str());
    return;
  }
  std::printf("calibration %s (%s, %s) written to %s\n", rec.id.c_str(), a.mode.c_str(),
              r.model.name(), out.c_str());
  std::printf(
      "  %zu frames fitted, %zu held out; %d stars used, %d outliers rejected; rms %.4f px "
      "(%.3f\") per axis; chi2/dof %.3f\n",
      run.fitted.size(), run.held_out.size(), r.stars_used, r.outliers_rejected, r.rms_px,
      r.rms_px * report.arcsec_per_px, r.chi_square / std::max(1, r.degrees_of_freedom));
  std::printf(
      "  residual rms per axis, all stars of the fitted frames: before %.3f\" (starting "
      "model), after %.3f\"\n",
      report.arcsec_per_px * rms_per_axis_px(report.stars, true),
      report.arcsec_per_px * rms_per_axis_px(report.stars, false));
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
    // Angles (the names ending in _rad) in arcsec: text output never prints raw radians.
    std::string name = names[k];
    double value = r.model.params()[k], sigma = sd;
    const char* unit = "";
    if (name.size() > 4 && name.compare(name.size() - 4, 4, "_rad") == 0) {
      name = name.substr(0, name.size() - 4) + "_arcsec";
      value = rad_to_arcsec(value);
      sigma = rad_to_arcsec(sigma);
      unit = "\"";
    }
    if (r.param_free[k]) {
      std::printf("  %-10s %.9g%s +- %.3g%s\n", name.c_str(), value, unit, sigma, unit);
    } else {
      std::printf("  %-10s %.9g%s  (held)\n", name.c_str(), value, unit);
    }
  }
  if (run.installation_vs_nominal) {
    const calib::InstallationComparison& c = *run.installation_vs_nominal;
    std::printf(
        "  installation vs nominal: tilt_x %.3f\" +- %.3f\", tilt_y %.3f\" +- %.3f\", "
        "roll %.3f\" +- %.3f\"\n",
        rad_to_arcsec(c.angles.tilt_x_rad), rad_to_arcsec(c.sigma_rad(0)),
        rad_to_arcsec(c.angles.tilt_y_rad), rad_to_arcsec(c.sigma_rad(1)),
        rad_to_arcsec(c.angles.roll_rad), rad_to_arcsec(c.sigma_rad(2)));
  }
  if (mode == calib::CalibrationMode::kLeading) {
    const frames::MountingAngles m = frames::mounting_angles_of(r.base_from_head);
    std::printf(
        "  mounting fitted with (%s): boresight elevation %.4f deg, azimuth %.4f deg, rotation "
        "%.4f deg\n",
        r.mounting_replaced ? "measured: the configured one contradicted the frames" : "configured",
        rad_to_deg(m.boresight_elevation_rad), rad_to_deg(m.boresight_azimuth_rad),
        rad_to_deg(m.rotation_rad));
    if (r.measured_base_from_head) {
      std::printf("  lost-in-space frames imply a mounting %.4f deg from the configured one\n",
                  rad_to_deg(r.mounting_discrepancy_rad));
    }
  }
  if (r.time_offset_s) {
    std::printf("  time offset of the base attitudes: %.2f ms +- %.2f ms (> 0: late)\n",
                1e3 * *r.time_offset_s, 1e3 * r.time_offset_sigma_s);
  }
  if (!a.report_dir.empty()) {
    std::printf(
        "  report in %s: report.json, residuals.svg, radius.svg, frames.svg, "
        "histograms.svg\n",
        a.report_dir.c_str());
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
  c->add_option(
      "--report", args->report_dir,
      "write report.json and the figures residuals.svg (vector field), radius.svg, frames.svg "
      "(before and after the fit) and histograms.svg to DIR");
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
      "--mounting", args->mounting,
      "leading: the head's nominal mounting on the base, ELEV,AZ,ROT (boresight "
      "elevation and azimuth on the base, rotation about it, deg) or a YAML file with "
      "a `mounting` section (default: boresight at the base's zenith); the fit starts "
      "from the mounting the solved frames imply and reports a contradiction"));
  local_only.push_back(
      c->add_option(
           "--base-attitude", args->base_attitude,
           "images, leading: the base's attitude per frame from an INS file (JSON lines or CSV of "
           "time, attitude NED<-base, sigma: docs/attitude.md), smoothed to each image's "
           "mid-exposure (--base-smoothing-s); without it the base is leveled and north-aligned")
          ->check(CLI::ExistingFile));
  local_only.push_back(
      c->add_option("--base-smoothing-s", args->base_smoothing_s,
                    "with --base-attitude: the half window, s, of the local fit of the INS "
                    "samples about each image's mid-exposure (its white noise cut to ~1.5 / "
                    "sqrt(samples in the window); docs/calibration.md); 0 = interpolated "
                    "between the two nearest samples")
          ->check(CLI::Range(0.0, 5.0))
          ->capture_default_str());
  local_only.push_back(c->add_option(
      "--write-frames", args->write_frames,
      "write the matched stars with their reference directions (calibration-frames JSON) "
      "to F, for reuse as input"));
  // --installation-only and --time-offset are registered with --remote's options (they serve
  // both) and read here from their CLI11 options.
  add_calibrate_remote_options(*c, std::shared_ptr<const std::string>(args, &args->mode),
                               std::shared_ptr<const std::string>(args, &args->model), [args, c] {
                                 args->installation_only =
                                     c->get_option("--installation-only")->count() > 0;
                                 args->time_offset = c->get_option("--time-offset")->count() > 0;
                                 run(*args);
                               });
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
  shared("--installation-only",
         "leading, physical model: hold the lens (focal length, principal point, distortion) "
         "and fit the installation angles only (--remote: the daemon's lens as in use)");
  shared("--time-offset",
         "leading: also fit a constant time offset between the base attitudes (--base-attitude; "
         "--remote: the daemon's INS) and the frame times");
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
