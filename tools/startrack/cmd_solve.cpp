// `startrack solve IMAGE...`: each image through core/solve's SolveSession (the same
// FrameSolver, attempts and prior the daemon uses), with the calibrated sensor model of
// --calibration or uncalibrated (the identification's fitted pinhole, nominal mounting);
// this file keeps files, options and printing. Options: core/solve/solver_settings.hpp.
//
// Output: a table per image, or with --json one JSON object per image per line (JSON lines):
//   file, solved, reason (when not), mode, frame, ra_deg, dec_deg, roll_deg, fov_deg,
//   focal_px, matched, stars, residual_rms_arcsec, false_match_probability,
//   attitude_sigma_arcsec {cross_boresight, roll}, quaternion_base_from_icrs [w, x, y, z],
//   status, width, height, rejected_wide, centroid_sigma_px, point_sources (compact retry),
//   t_load_ms, t_extract_ms, t_solve_ms, and with --time: ra_catalog_deg, dec_catalog_deg;
//   with --time and the site: yaw_deg, pitch_deg, roll_base_deg (against the stars' observed
//   places: diurnal aberration, and refraction when the pressure is known), refraction;
//   time_source, site_source, weather_source say where each came from (option or FITS
//   keyword, adapters/fits/observation_keywords.hpp); with --wcs-dir: wcs,
//   wcs_type, wcs_max_error_px (or wcs_error when no SIP polynomial reaches the model);
//   with --corr-dir: corr (the matched-star table); with --new-fits-dir: new_fits; with
//   --ra/--dec/--radius: hint_distance_deg; with a scale hint: fov_hint_deg [lo, hi].
// solve-field's habits (docs/attitude.md "solve-field users"): `-` reads image names from stdin,
// --ra/--dec/--radius reject a solution whose field centre is outside the hint,
// --scale-low/--scale-high/--scale-units restrict the identification's field of view,
// --centroids solves star lists (extract's JSON lines or a FITS table like .xyls) instead of
// images, --corr-dir and --new-fits-dir write the matched stars and the image with its WCS.
//   uncalibrated, wcs_sip {order (or "tan"), terms, reason, stars, tan_rms_arcsec, rms_arcsec,
//   held_out_rms_arcsec, orders [...]}: SIP fitted to the matched stars, or refused.
// Conventions (docs/attitude.md): boresight = direction of the principal point (the image
// centre for the nominal pinhole); roll = position angle on the sky of the detector's +y axis
// (towards increasing row index), from north through east.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "adapters/config/mounting_yaml.hpp"
#include "adapters/fits/calibration_frame_io.hpp"
#include "adapters/fits/fits_table.hpp"
#include "adapters/fits/image_io.hpp"
#include "adapters/fits/observation_keywords.hpp"
#include "adapters/fits/wcs_file.hpp"
#include "core/astro/places.hpp"
#include "core/astro/site.hpp"
#include "core/astro/time_scales.hpp"
#include "core/attitude/frames.hpp"
#include "core/calib/calibration_file.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/ident/point_sources.hpp"
#include "core/solve/sip_wcs.hpp"
#include "core/solve/solve_session.hpp"
#include "core/solve/solver_settings.hpp"
#include "tools/startrack/commands.hpp"
#include "tools/startrack/state_paths.hpp"

namespace startrack::cli {

namespace {

struct SolveArgs {
  std::vector<std::string> images;
  std::string mounting;  // --mounting: ELEV,AZ,ROT deg or a YAML file; empty = nominal
  std::string db;
  double fov_deg = 0.0;
  double fov_tolerance = 0.1;
  std::string time;
  std::optional<double> dut1_s;
  std::optional<double> lon_deg, lat_deg;
  double height_m = 0.0;
  std::optional<double> pressure_hpa, temperature_c, humidity;
  solve::SolverSettings solver;  // the flags of core/solve/solver_settings.hpp's table
  bool track = false;
  bool json = false;
  std::string wcs_dir;
  std::string calibration;  // calibration file: solve through its sensor model (core/solve)
  // solve-field's habits.
  std::optional<double> hint_ra_deg, hint_dec_deg, hint_radius_deg;
  std::optional<double> scale_low, scale_high;
  std::string scale_units = "degwidth";
  std::string centroids;  // file of star lists instead of images
  std::optional<int> image_width_px, image_height_px;
  std::string corr_dir;
  std::string new_fits_dir;
  // Pixel correction (core/image/pixel_correction.hpp, core/image/fixed_pattern.hpp).
  std::string dark;
  std::string flat;
  bool learn_fixed_pattern = false;
};

// The field-of-view range (across the larger image dimension, rad) a scale hint means for a
// `width_px` x `height_px` frame: degwidth / arcminwidth give the image WIDTH, arcsecperpix
// the pixel scale at the centre (pinhole).
struct FovRange {
  double lo_rad = 0.0, hi_rad = 0.0;
  std::string source;  // where it came from, for messages
};

double fov_of_scale(double value, const std::string& units, int width_px, int height_px) {
  const double half_larger_px = 0.5 * std::max(width_px, height_px);
  if (units == "arcsecperpix") return 2.0 * std::atan(half_larger_px * arcsec_to_rad(value));
  const double width_rad = deg_to_rad(units == "arcminwidth" ? value / 60.0 : value);
  const double focal_px = 0.5 * width_px / std::tan(0.5 * width_rad);
  return 2.0 * std::atan(half_larger_px / focal_px);
}

std::optional<FovRange> scale_hint_fov(const SolveArgs& a, int width_px, int height_px) {
  if (!a.scale_low) return std::nullopt;
  const double f1 = fov_of_scale(*a.scale_low, a.scale_units, width_px, height_px);
  const double f2 = fov_of_scale(*a.scale_high, a.scale_units, width_px, height_px);
  return FovRange{std::min(f1, f2), std::max(f1, f2), "--scale-low/--scale-high"};
}

// The field of view the frame is expected to have: the scale hint, else --fov, else the
// sensor model's; nullopt when nothing says.
std::optional<FovRange> implied_fov(const SolveArgs& a, const calib::SensorModel* model,
                                    int width_px, int height_px) {
  if (auto hint = scale_hint_fov(a, width_px, height_px)) return hint;
  if (a.solver.fov_deg > 0.0) {
    const double f = deg_to_rad(a.solver.fov_deg);
    return FovRange{f * (1.0 - a.solver.fov_tolerance), f * (1.0 + a.solver.fov_tolerance),
                    "--fov/--fov-tolerance"};
  }
  if (model != nullptr) {
    const calib::NominalGeometry& g = model->geometry();
    const double f = 2.0 * std::atan(0.5 * std::max(g.width_px, g.height_px) / g.focal_length_px);
    return FovRange{f, f, "the sensor model of --calibration"};
  }
  return std::nullopt;
}

// Why a failed frame could not have solved on this database: its expected field of view
// lies outside the database's range; "" when it does not (or nothing says). Names the
// `startrack db build` that would cover it, the magnitude limit scaled from the database's
// for about the same number of stars per field (star counts grow ~10^(0.5 m), fields as fov^2).
std::string outside_database_reason(const std::optional<FovRange>& fov,
                                    const ident::PatternDatabase& db, const std::string& db_path) {
  if (!fov) return "";
  const ident::DbHeader& h = db.header();
  if (fov->hi_rad >= h.fov_min_rad && fov->lo_rad <= h.fov_max_rad) return "";
  const double lo_deg = rad_to_deg(fov->lo_rad), hi_deg = rad_to_deg(fov->hi_rad);
  const double build_lo =
      std::floor(10.0 * lo_deg * (fov->lo_rad == fov->hi_rad ? 0.9 : 1.0) + 1e-6) / 10.0;
  const double build_hi =
      std::ceil(10.0 * hi_deg * (fov->lo_rad == fov->hi_rad ? 1.1 : 1.0) - 1e-6) / 10.0;
  const double db_mid = std::sqrt(h.fov_min_rad * h.fov_max_rad);
  const double mid = std::sqrt(std::max(fov->lo_rad, 1e-9) * fov->hi_rad);
  const double mag = std::round(2.0 * (h.mag_limit + 4.0 * std::log10(db_mid / mid))) / 2.0;
  char text[640];
  std::snprintf(text, sizeof text,
                "the frame's field of view (%.3g..%.3g deg across the larger dimension, from %s) "
                "is outside the database's range %.3g..%.3g deg (%s): build one that covers it, "
                "e.g. startrack db build --fov-min %.1f --fov-max %.1f --mag-limit %.1f --out "
                "FILE, and solve with --db FILE",
                lo_deg, hi_deg, fov->source.c_str(), rad_to_deg(h.fov_min_rad),
                rad_to_deg(h.fov_max_rad), db_path.c_str(), std::max(build_lo, 0.1),
                std::min(build_hi, 60.0), std::clamp(mag, 4.0, 12.0));
  return text;
}

double round_to(double value, double scale) {
  return std::round(value * scale) / scale;
}

double ms_between(std::chrono::steady_clock::time_point a,
                  std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

std::filesystem::path output_path(const std::string& dir, const std::string& file,
                                  const std::string& suffix) {
  std::filesystem::create_directories(dir);
  return std::filesystem::path(dir) / (std::filesystem::path(file).stem().string() + suffix);
}

// --wcs-dir / --new-fits-dir: the FITS WCS of a solved image (TAN for a distortion-free
// model, TAN-SIP otherwise; core/solve/sip_wcs.hpp), fitted to the CATALOG-frame attitude,
// into DIR/<image stem>.wcs, and (--new-fits-dir, images only) the image itself as FITS with
// the same WCS cards in DIR/<image stem>.new.fits (solve-field's .new). A model no SIP
// polynomial reaches within 0.05 px gives wcs_error instead (the solution itself stands).
void add_wcs(nlohmann::json& out, const SolveArgs& a, const std::string& file,
             const std::function<solve::TanSipWcs()>& fit, const std::string& sensor_model,
             const image::Image* pixels) {
  const bool new_fits = !a.new_fits_dir.empty() && pixels != nullptr;
  if (a.wcs_dir.empty() && !new_fits) return;
  solve::TanSipWcs wcs;
  try {
    wcs = fit();
  } catch (const InputError& e) {
    out["wcs_error"] = e.what();
    return;
  }
  const adapters::WcsProvenance provenance{file, sensor_model};
  if (!a.wcs_dir.empty()) {
    const auto path = output_path(a.wcs_dir, file, ".wcs");
    adapters::write_wcs_file(path, wcs, provenance);
    out["wcs"] = path.string();
  }
  out["wcs_type"] = wcs.is_sip() ? "TAN-SIP" : "TAN";
  if (wcs.stars_fitted == 0) out["wcs_max_error_px"] = wcs.max_error_px;  // vs the model
  if (new_fits) {
    const auto path = output_path(a.new_fits_dir, file, ".new.fits");
    adapters::write_fits(path, image::view_of(*pixels), {},
                         adapters::wcs_header_text(wcs, provenance));
    out["new_fits"] = path.string();
  }
}

// Uncalibrated: TAN-SIP fitted to the matched stars when the data support it, else the
// pinhole's TAN (core/solve/sip_wcs.hpp fit_sip_to_stars); the choice into out["wcs_sip"].
solve::TanSipWcs star_fitted_wcs(nlohmann::json& out, const solve::FrameSolution& s,
                                 const solve::TanSipWcs& tan) {
  std::vector<solve::SkyStar> stars;
  for (const solve::SolvedStar& m : s.matched) stars.push_back({m.x_px, m.y_px, m.catalog_unit});
  const solve::StarSipFit fit = solve::fit_sip_to_stars(tan, stars);
  nlohmann::json orders = nlohmann::json::array();
  for (const solve::SipOrderScore& o : fit.orders) {
    orders.push_back({{"order", o.order},
                      {"terms", o.radial ? "radial" : "all"},
                      {"coefficients_per_axis", o.coefficients},
                      {"rms_arcsec", round_to(o.in_sample_rms_arcsec, 1e3)},
                      {"held_out_rms_arcsec", round_to(o.held_out_rms_arcsec, 1e3)}});
  }
  out["wcs_sip"] = {{"order", fit.sip ? nlohmann::json(fit.order) : nlohmann::json("tan")},
                    {"terms", fit.sip ? (fit.radial ? "radial" : "all") : "none"},
                    {"reason", fit.reason},
                    {"stars", fit.stars},
                    {"tan_rms_arcsec", round_to(fit.tan_rms_arcsec, 1e3)},
                    {"rms_arcsec", round_to(fit.rms_arcsec, 1e3)},
                    {"held_out_rms_arcsec", round_to(fit.held_out_rms_arcsec, 1e3)},
                    {"orders", orders}};
  return fit.wcs;
}

// --corr-dir: the matched stars as a FITS binary table DIR/<stem>.corr (solve-field's .corr
// column names where they mean the same): field_x, field_y (the measured centroid, FITS
// 1-based pixels as solve-field writes them), field_ra, field_dec (the measured direction
// through the catalog-frame attitude, deg), index_ra, index_dec (the catalog star, ICRS
// J2000, deg), index_id (HIP number or the catalog's id), index_vmag, FLUX, residual_arcsec
// (measured vs predicted direction in the solution's own fit: its RMS is the solution's
// residual_rms_arcsec).
void add_corr(nlohmann::json& out, const SolveArgs& a, const std::string& file,
              const solve::FrameSolution& s) {
  if (a.corr_dir.empty()) return;
  const Eigen::Matrix3d icrs_from_base = solve::catalog_base_from_icrs(s).transpose();
  std::vector<adapters::FitsTableColumn> c = {
      {"field_x", "pix", false, {}},  {"field_y", "pix", false, {}},
      {"field_ra", "deg", false, {}}, {"field_dec", "deg", false, {}},
      {"index_ra", "deg", false, {}}, {"index_dec", "deg", false, {}},
      {"index_id", "", true, {}},     {"index_vmag", "mag", false, {}},
      {"FLUX", "", false, {}},        {"residual_arcsec", "arcsec", false, {}}};
  for (const solve::SolvedStar& m : s.matched) {
    const astro::RaDec measured = astro::ra_dec_of(icrs_from_base * m.measured_unit);
    c[0].values.push_back(m.x_px + 1.0);  // FITS pixels are 1-based (docs/conventions.md)
    c[1].values.push_back(m.y_px + 1.0);
    c[2].values.push_back(rad_to_deg(measured.ra_rad));
    c[3].values.push_back(rad_to_deg(measured.dec_rad));
    c[4].values.push_back(rad_to_deg(m.ra_rad));
    c[5].values.push_back(rad_to_deg(m.dec_rad));
    c[6].values.push_back(static_cast<double>(m.catalog_id));
    c[7].values.push_back(m.vmag);
    c[8].values.push_back(m.flux_adu);
    c[9].values.push_back(m.residual_arcsec);
  }
  const std::vector<adapters::FitsKeyword> keywords = {
      {"IMAGEW", static_cast<long long>(s.width_px), "image width, px"},
      {"IMAGEH", static_cast<long long>(s.height_px), "image height, px"},
      {"PIXORIG", std::string("FITS"), "field_x/y 1-based: centre of first pixel = 1"},
      {"RESRMS", s.residual_rms_arcsec, "residual RMS of the solution, arcsec"},
      {"SOURCE", file, "startrack solve"}};
  const auto path = output_path(a.corr_dir, file, ".corr");
  adapters::write_fits_table(path, c, keywords);
  out["corr"] = path.string();
}

// The smallest relative field-of-view tolerance a scale hint gives the identification (the
// pattern's implied field of view scatters by about a percent with the centroid noise).
constexpr double kMinScaleTolerance = 0.02;

struct Context {
  const SolveArgs* args = nullptr;
  const ident::PatternDatabase* db = nullptr;
  std::string db_path;
  adapters::ObservationOverrides overrides;  // from the options; FITS keywords fill the rest
  // --calibration: the calibrated model and its id (else uncalibrated).
  std::optional<calib::CalibrationRecord> calibration;
  solve::ModelInUse model;
  // One session per frame size when a scale hint (whose field of view depends on the size)
  // is given, else one ({0, 0}).
  std::map<std::pair<int, int>, std::unique_ptr<solve::SolveSession>> sessions;
  std::uint64_t sequence = 0;  // frame index, orders the tracking prior (--track)
  // --dark/--flat, read and checked once (adapters/fits/calibration_frame_io.hpp).
  std::shared_ptr<const image::DarkFlat> dark_flat;
  int batch_images = 0;  // images of the batch (--learn-fixed-pattern's time constant)
};

solve::SolveSession& session_for(Context& ctx, int width_px, int height_px) {
  const SolveArgs& a = *ctx.args;
  const std::pair<int, int> key = a.scale_low ? std::pair{width_px, height_px} : std::pair{0, 0};
  std::unique_ptr<solve::SolveSession>& slot = ctx.sessions[key];
  if (!slot) {
    solve::SolverOptions options = solve::to_options(a.solver, a.track);
    if (!a.mounting.empty()) {
      options.base_from_head = config::read_mounting_option(a.mounting, "--mounting");
    }
    if (const std::optional<FovRange> hint = scale_hint_fov(a, width_px, height_px)) {
      options.identify.fov_estimate_rad = 0.5 * (hint->lo_rad + hint->hi_rad);
      options.identify.fov_tolerance = std::max(
          (hint->hi_rad - hint->lo_rad) / (hint->hi_rad + hint->lo_rad), kMinScaleTolerance);
    }
    slot = std::make_unique<solve::SolveSession>(*ctx.db, options, ctx.model);
    if (ctx.dark_flat) slot->set_dark_flat(ctx.dark_flat);
    // --learn-fixed-pattern: the first pass (learn_fixed_pattern_pass) feeds the map; the
    // solves only apply it.
    if (a.learn_fixed_pattern) {
      solve::FixedPatternLearning apply_only;
      apply_only.learn = false;
      // A batch shorter than the time constant still flags a pixel bright in every image
      // (score 1 - (1 - 1/n)^n >= 0.63 after n images) and never one bright in a single
      // image of 3 or more (score <= 1/n).
      apply_only.map.time_constant_frames = std::clamp(ctx.batch_images, 3, 16);
      slot->enable_fixed_pattern(apply_only);
    }
  }
  return *slot;
}

// One frame to solve: an image file, or a star list of --centroids.
struct FrameInput {
  std::string file;  // the image file, or the name the star list gives its frame
  std::optional<adapters::LoadedImage> loaded;  // images
  std::vector<solve::Centroid> centroids;       // star lists
  int width_px = 0, height_px = 0;
};

// The frame size of a star list: --image-width/--image-height, else the file's own (JSON
// width/height, FITS IMAGEW/IMAGEH). Throws naming both when neither gives it.
void set_size(FrameInput& f, const SolveArgs& a, std::optional<long long> w,
              std::optional<long long> h, const std::string& where) {
  if (a.image_width_px) w = *a.image_width_px;
  if (a.image_height_px) h = *a.image_height_px;
  if (!w || !h || *w <= 0 || *h <= 0 || *w > 1000000 || *h > 1000000) {
    throw InputError(where +
                     ": the image size is unknown or invalid (give --image-width and "
                     "--image-height, or IMAGEW/IMAGEH in the file)");
  }
  f.width_px = static_cast<int>(*w);
  f.height_px = static_cast<int>(*h);
}

// A line of `startrack extract --json` (pixel convention of the project: no conversion).
FrameInput centroids_of_json_line(const std::string& line, const SolveArgs& a,
                                  const std::string& where) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(line);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where + ": not JSON (" + e.what() + ")");
  }
  if (!j.is_object() || !j.contains("stars") || !j["stars"].is_array()) {
    throw InputError(where + ": no \"stars\" array (expected a line of startrack extract --json)" +
                     (j.is_object() && j.contains("error") ? ": " + j["error"].get<std::string>()
                                                           : std::string()));
  }
  FrameInput f;
  f.file = j.value("file", where);
  std::optional<long long> w, h;
  if (j.contains("width") && j["width"].is_number_integer()) w = j["width"].get<long long>();
  if (j.contains("height") && j["height"].is_number_integer()) h = j["height"].get<long long>();
  set_size(f, a, w, h, where);
  std::size_t index = 0;
  for (const nlohmann::json& star : j["stars"]) {
    const std::string at = where + ": star " + std::to_string(index++);
    if (!star.is_object() || !star.contains("x") || !star.contains("y") || !star["x"].is_number() ||
        !star["y"].is_number()) {
      throw InputError(at + ": needs numeric x and y");
    }
    // The optional fields: a number, or absent (0 = unknown).
    const auto number = [&](const char* key) {
      if (!star.contains(key)) return 0.0;
      if (!star[key].is_number()) throw InputError(at + ": " + key + " is not a number");
      return star[key].get<double>();
    };
    solve::Centroid c;
    c.x_px = star["x"].get<double>();
    c.y_px = star["y"].get<double>();
    c.flux = number("flux");
    c.snr = number("snr");
    c.fwhm_px = number("fwhm_px");
    const double ex = number("x_err"), ey = number("y_err");
    c.sigma_px = ex > 0.0 && ey > 0.0 ? std::sqrt(0.5 * (ex * ex + ey * ey)) : 0.0;
    f.centroids.push_back(c);
  }
  return f;
}

// A FITS binary table like solve-field's .xyls: columns X, Y (FITS 1-based pixels: the
// centre of the first pixel is 1, converted here to the project's 0-based convention) and
// FLUX when present.
FrameInput centroids_of_fits_table(const std::string& file, const SolveArgs& a) {
  adapters::FitsTableRead info;
  const std::vector<std::string> required = {"X", "Y"}, optional = {"FLUX"};
  const auto columns = adapters::read_fits_table(file, required, optional, info);
  FrameInput f;
  f.file = file;
  set_size(f, a, info.image_width_px, info.image_height_px, file);
  for (long i = 0; i < info.rows; ++i) {
    const auto k = static_cast<std::size_t>(i);
    solve::Centroid c;
    c.x_px = columns[0][k] - 1.0;
    c.y_px = columns[1][k] - 1.0;
    c.flux = columns[2].empty() ? 0.0 : columns[2][k];
    f.centroids.push_back(c);
  }
  return f;
}

// One frame to solve, loaded when its turn comes (a bad one fails alone).
struct Job {
  std::string name;
  std::function<FrameInput()> load;
};

std::vector<Job> jobs_of(const SolveArgs& a) {
  std::vector<Job> jobs;
  if (a.centroids.empty()) {
    for (const std::string& file : a.images) {
      jobs.push_back({file, [file] {
                        FrameInput f;
                        f.file = file;
                        f.loaded = adapters::read_image(file);
                        f.width_px = f.loaded->pixels.width_px();
                        f.height_px = f.loaded->pixels.height_px();
                        return f;
                      }});
    }
    return jobs;
  }
  std::ifstream in(a.centroids, std::ios::binary);
  if (!in) throw InputError(a.centroids + " (--centroids): cannot open");
  char head[9] = {};
  in.read(head, sizeof head);
  if (in.gcount() == 9 && std::string(head, 9) == "SIMPLE  =") {
    const std::string file = a.centroids;
    jobs.push_back({file, [file, &a] { return centroids_of_fits_table(file, a); }});
    return jobs;
  }
  in.clear();
  in.seekg(0);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = a.centroids + ":" + std::to_string(number);
    jobs.push_back({where, [line, where, &a] { return centroids_of_json_line(line, a, where); }});
  }
  return jobs;
}

// Time, site and weather of one frame: the options, else its FITS keywords (images). A site
// without a time is refused (yaw/pitch/roll need both).
adapters::Observation observation_of(const Context& ctx, const FrameInput& frame,
                                     nlohmann::json& out) {
  const adapters::ObservationKeywords keywords =
      frame.loaded ? adapters::read_observation_keywords(*frame.loaded, frame.file)
                   : adapters::ObservationKeywords{};
  adapters::Observation obs = adapters::resolve_observation(keywords, ctx.overrides, frame.file);
  if (obs.site && !obs.time) {
    throw InputError(frame.file + ": site known (" + obs.site_source +
                     ") but no time (--time or DATE-OBS): yaw/pitch/roll need the time");
  }
  if (obs.time) out["time_source"] = obs.time_source;
  if (obs.site) out["site_source"] = obs.site_source;
  if (obs.pressure_known) out["weather_source"] = obs.weather_source;
  return obs;
}
void add_attitude(nlohmann::json& out, const solve::FrameSolution& s) {
  out["frame"] = s.true_attitude
                     ? "icrs (true attitude: apparent places, aberration removed)"
                     : "icrs catalog (J2000 astrometric; no --time, aberration not removed)";
  out["ra_deg"] = round_to(rad_to_deg(s.pointing.ra_rad), 1e7);
  out["dec_deg"] = round_to(rad_to_deg(s.pointing.dec_rad), 1e7);
  out["roll_deg"] = round_to(rad_to_deg(s.pointing.roll_rad), 1e6);
  if (s.true_attitude) {
    const frames::SkyPointing c = frames::sky_pointing_of(solve::catalog_base_from_icrs(s));
    out["ra_catalog_deg"] = round_to(rad_to_deg(c.ra_rad), 1e7);
    out["dec_catalog_deg"] = round_to(rad_to_deg(c.dec_rad), 1e7);
  }
  out["fov_deg"] = round_to(
      rad_to_deg(2.0 * std::atan(0.5 * std::max(s.width_px, s.height_px) / s.focal_px)), 1e5);
  out["focal_px"] = round_to(s.focal_px, 1e3);
  out["matched"] = s.matched.size();
  out["residual_rms_arcsec"] = round_to(s.residual_rms_arcsec, 1e3);
  out["false_match_probability"] = s.false_match_probability;
  out["centroid_sigma_px"] = round_to(s.centroid_sigma_px, 1e4);
  out["attitude_sigma_arcsec"] = {
      {"cross_boresight", round_to(rad_to_arcsec(s.sigma_cross_boresight_rad), 1e4)},
      {"roll", round_to(rad_to_arcsec(s.sigma_roll_rad), 1e4)}};
  // The base attitude quaternion (docs/conventions.md: base_from_icrs, scalar first, w >= 0);
  // uncalibrated, with the nominal detector mounting.
  const auto q = frames::scalar_first(frames::attitude_quaternion(s.base_from_icrs));
  out["quaternion_base_from_icrs"] = {round_to(q[0], 1e12), round_to(q[1], 1e12),
                                      round_to(q[2], 1e12), round_to(q[3], 1e12)};
  if (s.base_angles) {
    out["yaw_deg"] = round_to(rad_to_deg(s.base_angles->yaw_rad), 1e6);
    out["pitch_deg"] = round_to(rad_to_deg(s.base_angles->pitch_rad), 1e6);
    out["roll_base_deg"] = round_to(rad_to_deg(s.base_angles->roll_rad), 1e6);
    out["base_angles_sigma_arcsec"] = {
        {"yaw", round_to(rad_to_arcsec(s.base_angles_sigma_rad[0]), 1e4)},
        {"pitch", round_to(rad_to_arcsec(s.base_angles_sigma_rad[1]), 1e4)},
        {"roll", round_to(rad_to_arcsec(s.base_angles_sigma_rad[2]), 1e4)}};
    out["refraction"] = s.refraction_applied;
  }
}

// --ra/--dec/--radius: the field centre (the catalog-frame boresight, what ra_deg/dec_deg
// give without --time) must lie within the radius of the hint; a solution outside it is
// rejected (solved: false, status outside_hint), as solve-field searches only there.
bool within_hint(nlohmann::json& out, const SolveArgs& a, const solve::FrameSolution& s) {
  if (!a.hint_ra_deg) return true;
  const frames::SkyPointing c = frames::sky_pointing_of(solve::catalog_base_from_icrs(s));
  const Eigen::Vector3d hint =
      astro::unit_vector({deg_to_rad(*a.hint_ra_deg), deg_to_rad(*a.hint_dec_deg)});
  const double distance_deg =
      rad_to_deg(frames::angle_between_rad(astro::unit_vector({c.ra_rad, c.dec_rad}), hint));
  out["hint_distance_deg"] = round_to(distance_deg, 1e6);
  if (distance_deg <= *a.hint_radius_deg) return true;
  char text[320];
  std::snprintf(text, sizeof text,
                "solution at RA %.4f Dec %+.4f deg (catalog frame) is %.3f deg from the "
                "--ra/--dec hint (%.4f, %+.4f), outside --radius %.3g deg: rejected",
                rad_to_deg(c.ra_rad), rad_to_deg(c.dec_rad), distance_deg, *a.hint_ra_deg,
                *a.hint_dec_deg, *a.hint_radius_deg);
  out["solved"] = false;
  out["status"] = "outside_hint";
  out["reason"] = text;
  return false;
}

// One frame through the session: calibrated (--calibration: the attitude is the BASE's,
// the mounting in the model, and the model and its id travel with the solution) or
// uncalibrated (the fitted pinhole with the nominal mounting).
nlohmann::json solve_one(Context& ctx, const Job& job) {
  const SolveArgs& a = *ctx.args;
  nlohmann::json out{{"file", job.name}};
  const auto t0 = std::chrono::steady_clock::now();
  const FrameInput frame = job.load();
  const auto t1 = std::chrono::steady_clock::now();
  out["file"] = frame.file;
  const adapters::Observation obs = observation_of(ctx, frame, out);
  solve::FrameConditions conditions;
  conditions.time = obs.time;
  conditions.site = obs.site;
  conditions.weather = obs.weather;
  solve::SolveSession& session = session_for(ctx, frame.width_px, frame.height_px);
  // Images carry no POSIX frame time here: the prior is the previous image's attitude,
  // not propagated.
  const solve::SessionResult result =
      frame.loaded ? session.solve(image::view_of(frame.loaded->pixels),
                                   frame.loaded->bit_depth <= 16 ? frame.loaded->bit_depth : 0,
                                   ctx.sequence++, std::nullopt, conditions)
                   : session.solve_centroids(frame.centroids, frame.width_px, frame.height_px,
                                             ctx.sequence++, std::nullopt, conditions);
  const solve::FrameSolution& s = result.solution;
  if (ctx.calibration) {
    out["calibration_id"] = ctx.calibration->id;
    out["sensor_model"] = ctx.calibration->model.name();
  }
  if (!frame.loaded) out["input"] = "centroids";
  out["status"] = solve::to_string(s.status);
  out["mode"] = ident::to_string(s.mode);
  out["width"] = s.width_px;
  out["height"] = s.height_px;
  out["stars"] = s.stars_extracted;
  out["rejected_wide"] = s.rejected_wide;
  if (s.compact_retry) {
    out["point_sources"] =
        "compact retry: FWHM <= " + std::to_string(ident::kCompactFwhmRatio * s.compact_fwhm_px) +
        " px";
  }
  const std::optional<FovRange> fov =
      implied_fov(a, ctx.model.model.get(), frame.width_px, frame.height_px);
  if (fov && a.scale_low) {
    out["fov_hint_deg"] = {round_to(rad_to_deg(fov->lo_rad), 1e5),
                           round_to(rad_to_deg(fov->hi_rad), 1e5)};
  }
  const bool solved = solve::has_attitude(s);
  out["solved"] = solved;
  if (!s.reason.empty()) out["reason"] = s.reason;
  if (!solved) {
    const std::string outside = outside_database_reason(fov, *ctx.db, ctx.db_path);
    if (!outside.empty()) out["reason"] = outside + " (solver: " + s.reason + ")";
  }
  if (a.learn_fixed_pattern && frame.loaded) {
    out["fixed_pattern_masked"] = session.fixed_pattern_flagged();
  }
  out["t_load_ms"] = round_to(ms_between(t0, t1), 1e3);
  out["t_extract_ms"] = round_to(s.t_extract_ms, 1e3);
  out["t_solve_ms"] = round_to(s.t_identify_ms + s.t_attitude_ms, 1e3);
  if (!solved) return out;
  add_attitude(out, s);
  if (!within_hint(out, a, s)) return out;
  const image::Image* pixels = frame.loaded ? &frame.loaded->pixels : nullptr;
  if (ctx.calibration) {
    add_wcs(
        out, a, frame.file,
        [&] {
          return solve::fit_tan_sip(ctx.calibration->model, solve::catalog_base_from_icrs(s));
        },
        std::string(ctx.calibration->model.name()) + " (calibration " + ctx.calibration->id + ")",
        pixels);
  } else {
    // The fitted pinhole in its own (sensor) axes: base = nominal mounting * sensor.
    const Eigen::Matrix3d sensor_from_icrs =
        frames::nominal_base_from_detector().transpose() * solve::catalog_base_from_icrs(s);
    add_wcs(
        out, a, frame.file,
        [&] {
          return star_fitted_wcs(out, s,
                                 solve::fit_tan_sip(s.identification.camera, sensor_from_icrs));
        },
        "pinhole (the identification's fitted focal length)", pixels);
  }
  add_corr(out, a, frame.file, s);
  return out;
}

void print_row(const nlohmann::json& j) {
  const std::string file = j.value("file", "");
  if (j.contains("error")) {
    std::printf("%-40s error: %s\n", file.c_str(), j["error"].get<std::string>().c_str());
    return;
  }
  if (!j.value("solved", false)) {
    std::printf("%-40s not solved (%zu stars, %.1f ms): %s\n", file.c_str(),
                j.value("stars", std::size_t{0}),
                j.value("t_extract_ms", 0.0) + j.value("t_solve_ms", 0.0),
                j.value("reason", std::string()).c_str());
    return;
  }
  std::printf(
      "%-40s %-13s RA %11.6f  Dec %+10.6f  roll %10.5f  FOV %7.4f  %3d/%-3d stars  "
      "rms %6.2f\"  sigma %.2f\"/%.1f\"  P(false) %.1e  %6.2f + %6.2f ms\n",
      file.c_str(), j["mode"].get<std::string>().c_str(), j["ra_deg"].get<double>(),
      j["dec_deg"].get<double>(), j["roll_deg"].get<double>(), j["fov_deg"].get<double>(),
      j["matched"].get<int>(), j["stars"].get<int>(), j["residual_rms_arcsec"].get<double>(),
      j["attitude_sigma_arcsec"]["cross_boresight"].get<double>(),
      j["attitude_sigma_arcsec"]["roll"].get<double>(), j["false_match_probability"].get<double>(),
      j["t_extract_ms"].get<double>(), j["t_solve_ms"].get<double>());
  if (j.contains("yaw_deg")) {
    std::printf("%-40s base yaw %.5f  pitch %.5f  roll %.5f deg\n", "", j["yaw_deg"].get<double>(),
                j["pitch_deg"].get<double>(), j["roll_base_deg"].get<double>());
  }
}

// Usage errors (exit 2, like bad input): options that need each other or exclude each other.
void check_usage(const SolveArgs& a) {
  const int hint_given =
      (a.hint_ra_deg ? 1 : 0) + (a.hint_dec_deg ? 1 : 0) + (a.hint_radius_deg ? 1 : 0);
  if (hint_given != 0 && hint_given != 3) {
    throw InputError("position hint: give --ra, --dec and --radius together");
  }
  if (a.hint_dec_deg && !(std::abs(*a.hint_dec_deg) <= 90.0)) {
    throw_bad_value("hint declination", *a.hint_dec_deg, "--dec", "must be in [-90, 90] deg");
  }
  if (a.hint_radius_deg && !(*a.hint_radius_deg > 0.0 && *a.hint_radius_deg <= 180.0)) {
    throw_bad_value("hint radius", *a.hint_radius_deg, "--radius", "must be in (0, 180] deg");
  }
  if (a.scale_low.has_value() != a.scale_high.has_value()) {
    throw InputError("scale hint: give --scale-low and --scale-high together");
  }
  if (a.scale_low) {
    if (a.scale_units != "degwidth" && a.scale_units != "arcminwidth" &&
        a.scale_units != "arcsecperpix") {
      throw InputError("--scale-units \"" + a.scale_units +
                       "\": must be degwidth, arcminwidth or arcsecperpix");
    }
    if (!(*a.scale_low > 0.0) || !(*a.scale_high >= *a.scale_low)) {
      throw InputError("scale hint --scale-low " + std::to_string(*a.scale_low) + " --scale-high " +
                       std::to_string(*a.scale_high) + ": must satisfy 0 < low <= high");
    }
    const double max_width = a.scale_units == "degwidth"      ? 180.0
                             : a.scale_units == "arcminwidth" ? 180.0 * 60.0
                                                              : 3600.0;
    if (*a.scale_high >= max_width) {
      throw InputError("scale hint --scale-high " + std::to_string(*a.scale_high) + " " +
                       a.scale_units + ": not a pinhole field of view (limit " +
                       std::to_string(max_width) + ")");
    }
    if (a.solver.fov_deg > 0.0) {
      throw InputError("--fov and --scale-low/--scale-high both give the field of view: give one");
    }
  }
  if (a.centroids.empty() && a.images.empty()) {
    throw InputError("give image files (or - to read their names from stdin), or --centroids FILE");
  }
  if (!a.centroids.empty() && !a.images.empty()) {
    throw InputError("--centroids FILE solves star lists: give no image files with it");
  }
  if (!a.centroids.empty() && (!a.dark.empty() || !a.flat.empty() || a.learn_fixed_pattern)) {
    throw InputError(
        "--dark, --flat and --learn-fixed-pattern correct pixels: not with --centroids");
  }
  if (!a.centroids.empty() && !a.new_fits_dir.empty()) {
    throw InputError("--new-fits-dir writes the input image: not with --centroids (no image)");
  }
}

// `-` among the image names: the names on stdin, one per line (blank lines skipped).
std::vector<std::string> expand_stdin(const std::vector<std::string>& names) {
  std::vector<std::string> out;
  bool read = false;
  for (const std::string& name : names) {
    if (name != "-") {
      out.push_back(name);
      continue;
    }
    if (read) throw InputError("image list: - (stdin) given twice");
    read = true;
    std::string line;
    while (std::getline(std::cin, line)) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      const auto first = line.find_first_not_of(" \t");
      if (first == std::string::npos) continue;
      out.push_back(line.substr(first, line.find_last_not_of(" \t") - first + 1));
    }
  }
  return out;
}

// --learn-fixed-pattern: every image of the batch feeds its size's fixed-pattern map once
// before any is solved (core/image/fixed_pattern.hpp: a pixel bright at the same place in
// most images while the stars move is not a star). An image that cannot be read is skipped
// here; the solving pass reports it.
void learn_fixed_pattern_pass(Context& ctx, const std::vector<Job>& jobs) {
  for (const Job& job : jobs) {
    try {
      const FrameInput frame = job.load();
      if (!frame.loaded) continue;
      session_for(ctx, frame.width_px, frame.height_px)
          .learn_fixed_pattern(image::view_of(frame.loaded->pixels),
                               frame.loaded->bit_depth <= 16 ? frame.loaded->bit_depth : 0);
    } catch (const std::exception&) {
    }
  }
}

void run_solve(SolveArgs& a) {
  solve::validate(a.solver, [](const solve::SolverSettingSpec& spec) { return spec.flag; });
  a.images = expand_stdin(a.images);
  check_usage(a);
  Context ctx;
  ctx.args = &a;
  ctx.db_path = a.db.empty() ? default_database_path() : a.db;
  const ident::PatternDatabase db = ident::PatternDatabase::open(ctx.db_path);
  ctx.db = &db;
  if (!a.time.empty()) ctx.overrides.utc_mid = astro::parse_utc_iso8601(a.time, "--time");
  ctx.overrides.dut1_s = a.dut1_s;
  if (a.lon_deg.has_value() != a.lat_deg.has_value()) {
    throw InputError("site: give both --lon and --lat (or neither)");
  }
  if (a.lon_deg) {
    ctx.overrides.site =
        astro::make_site_deg(*a.lon_deg, *a.lat_deg, a.height_m, "--lon/--lat/--height");
  }
  ctx.overrides.pressure_hpa = a.pressure_hpa;
  ctx.overrides.temperature_c = a.temperature_c;
  ctx.overrides.relative_humidity = a.humidity;
  if (!a.calibration.empty()) {  // uncalibrated unless --calibration
    ctx.calibration = calib::read_calibration_file(a.calibration);
    ctx.model = {std::make_shared<const calib::SensorModel>(ctx.calibration->model),
                 ctx.calibration->id};
  }
  if (!a.dark.empty() || !a.flat.empty()) {
    ctx.dark_flat = std::make_shared<const image::DarkFlat>(adapters::read_dark_flat(
        a.dark.empty() ? std::nullopt : std::optional<std::filesystem::path>(a.dark),
        a.flat.empty() ? std::nullopt : std::optional<std::filesystem::path>(a.flat)));
  }
  const std::vector<Job> jobs = jobs_of(a);
  ctx.batch_images = static_cast<int>(std::min<std::size_t>(jobs.size(), 1000000));
  if (a.learn_fixed_pattern) learn_fixed_pattern_pass(ctx, jobs);
  int failed = 0;
  for (const Job& job : jobs) {
    nlohmann::json j;
    try {
      j = solve_one(ctx, job);
    } catch (const InputError& e) {
      ++failed;
      j = {{"file", job.name}, {"solved", false}, {"error", e.what()}};
      std::fprintf(stderr, "startrack: error: %s\n", e.what());
    } catch (const std::exception& e) {
      // Anything else (a decoder's exception on a strange file): this image fails, the
      // stream of the others goes on.
      ++failed;
      j = {{"file", job.name}, {"solved", false}, {"error", std::string("internal: ") + e.what()}};
      std::fprintf(stderr, "startrack: internal error on %s: %s\n", job.name.c_str(), e.what());
    }
    if (a.json) {
      std::printf("%s\n", j.dump().c_str());
    } else {
      print_row(j);
    }
    std::fflush(stdout);
  }
  if (failed > 0) {
    throw InputError(std::to_string(failed) + " of " + std::to_string(jobs.size()) +
                     (a.centroids.empty() ? " images" : " star lists") + " could not be read");
  }
}

}  // namespace

void add_solve_command(CLI::App& app) {
  auto a = std::make_shared<SolveArgs>();
  CLI::App* solve = app.add_subcommand(
      "solve",
      "Identify the stars of each image and solve the attitude (FITS, PNG, TIFF, JPEG).\n"
      "Boresight = direction of the image centre; roll = position angle on the sky of the\n"
      "detector's +y axis (towards increasing row index), measured from north through east.\n"
      "ra/dec/roll are ICRS: the true attitude (aberration removed) with --time, else the\n"
      "catalog-frame (J2000 astrometric) one that plate solvers report. With --json: one JSON\n"
      "object per image per line (fields in docs/attitude.md). Unsolvable frames give\n"
      "solved: false with a reason and exit status 0, within 5 s per image (the search is\n"
      "bounded by --pattern-stars and --max-verifications; docs/attitude.md \"Bad input\").\n"
      "Exit status 2 for a usage error, when an image cannot be read or the database is\n"
      "corrupt. solve-field's habits: -, --ra/--dec/--radius, --scale-*, --centroids,\n"
      "--corr-dir, --new-fits-dir (docs/attitude.md).");
  solve->add_option("images", a->images, "image files; - reads the names from stdin, one per line");
  solve->add_option("--db", a->db, "pattern database (default " + default_database_path() + ")");
  solve->add_option("--time", a->time,
                    "UTC of mid-exposure, ISO 8601 (enables aberration removal); default: the "
                    "FITS keywords DATE-AVG, or DATE-OBS + EXPTIME/2");
  solve->add_option("--dut1", a->dut1_s, "UT1 - UTC, s (default: FITS DUT1, else 0)");
  solve->add_option("--lon", a->lon_deg,
                    "site longitude, deg east (with --lat and the time: yaw/pitch/roll); "
                    "default: FITS OBSGEO-L/B/H or SITELONG/SITELAT/SITEELEV");
  solve->add_option("--lat", a->lat_deg, "site geodetic latitude, deg");
  solve->add_option("--height", a->height_m, "site height above the ellipsoid, m")
      ->capture_default_str();
  solve->add_option("--pressure", a->pressure_hpa,
                    "air pressure, hPa: refraction in yaw/pitch/roll (default: FITS PRESSURE, "
                    "else 0 = none)");
  solve->add_option("--temperature", a->temperature_c,
                    "air temperature, C (default: FITS TEMPERAT, else 10)");
  solve->add_option("--humidity", a->humidity,
                    "relative humidity, 0..1 (default: FITS RELHUM or HUMIDITY/100, else 0.5)");
  // The solver's flags, ranges and help: core/solve/solver_settings.hpp's table.
  for (const solve::SolverSettingSpec& spec : solve::solver_setting_specs()) {
    const std::string help = std::string(spec.help) + "; " + spec.range_text();
    CLI::Option* option = spec.integer() ? solve->add_option(spec.flag, a->solver.*spec.whole, help)
                                         : solve->add_option(spec.flag, a->solver.*spec.real, help);
    option->capture_default_str();
  }
  solve->add_flag("--track", a->track,
                  "treat the images as a sequence: track from the previous solution, "
                  "falling back to lost-in-space");
  solve->add_flag("--json", a->json, "one JSON object per image per line");
  solve->add_option("--mounting", a->mounting,
                    "the head's mounting on the base: ELEV,AZ,ROT (boresight elevation and "
                    "azimuth on the base, rotation about it, deg) or a YAML file with a "
                    "`mounting` section; the attitude is then the base's (default: boresight at "
                    "the base's zenith)");
  solve->add_option("--calibration", a->calibration,
                    "calibration file (startrack calibrate, or the daemon's calibrations/): "
                    "solve through its sensor model; the output then gives the base attitude, "
                    "status (valid/degraded), sensor_model and calibration_id");
  solve->add_option("--wcs-dir", a->wcs_dir,
                    "write per solved image DIR/<stem>.wcs: a FITS WCS header (TAN, or TAN-SIP "
                    "with the distortion of the --calibration model, within 0.01 px; "
                    "uncalibrated: TAN-SIP fitted to the matched stars when it lowers their "
                    "cross-validated RMS, the order chosen in the JSON's wcs_sip) mapping "
                    "pixels to ICRS catalog places (J2000 astrometric, as plate solvers fit)");
  // solve-field's habits (docs/attitude.md "solve-field users").
  solve->add_option("--ra", a->hint_ra_deg,
                    "position hint: RA of the field centre, deg (ICRS J2000; with --dec and "
                    "--radius): a solution whose centre is farther is rejected "
                    "(status outside_hint)");
  solve->add_option("--dec", a->hint_dec_deg, "position hint: Dec of the field centre, deg");
  solve->add_option("--radius", a->hint_radius_deg, "position hint: search radius, deg");
  solve->add_option("--scale-low", a->scale_low,
                    "scale hint, lower bound (in --scale-units; with --scale-high): the "
                    "identification only accepts fields of view in the range (at least +-2%)");
  solve->add_option("--scale-high", a->scale_high, "scale hint, upper bound");
  solve
      ->add_option("--scale-units", a->scale_units,
                   "degwidth (image width, deg), arcminwidth (image width, arcmin) or "
                   "arcsecperpix (pixel scale at the centre)")
      ->capture_default_str();
  solve->add_option("--centroids", a->centroids,
                    "solve star lists instead of images: JSON lines of startrack extract --json "
                    "(one frame per line, project pixels), or a FITS binary table like "
                    "solve-field's .xyls (columns X, Y, FLUX optional; 1-based FITS pixels, "
                    "converted; size from IMAGEW/IMAGEH)");
  solve->add_option("--image-width", a->image_width_px,
                    "frame width of the --centroids star lists, px (default: the file's)");
  solve->add_option("--image-height", a->image_height_px,
                    "frame height of the --centroids star lists, px (default: the file's)");
  solve->add_option("--corr-dir", a->corr_dir,
                    "write per solved frame DIR/<stem>.corr: the matched stars as a FITS binary "
                    "table (field_x/field_y 1-based pixels, field_ra/dec, index_ra/dec, "
                    "index_id, index_vmag, FLUX, residual_arcsec), as solve-field's .corr");
  solve->add_option("--new-fits-dir", a->new_fits_dir,
                    "write per solved image DIR/<stem>.new.fits: the image as FITS with the WCS "
                    "of --wcs-dir in its header (solve-field's .new)");
  // Pixel correction before extraction (docs/image-and-extraction.md, "Dark, flat and the
  // fixed-pattern map").
  solve->add_option("--dark", a->dark,
                    "dark frame (FITS, PNG, TIFF or PGM; the images' size, and their bit depth "
                    "unless float): subtracted from every image before extraction");
  solve->add_option("--flat", a->flat,
                    "flat field (the images' size, every pixel finite and > 0): every image is "
                    "divided by it, normalised to its median, after the dark");
  solve->add_flag("--learn-fixed-pattern", a->learn_fixed_pattern,
                  "learn a fixed-pattern map over the batch first (pixels bright at the same "
                  "place in most images: hot pixels; the images must point at different skies) "
                  "and replace its pixels by their neighbours' median in every image");
  solve->callback([a] { run_solve(*a); });
}

}  // namespace startrack::cli
