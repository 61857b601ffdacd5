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
//   uncalibrated, wcs_sip {order (or "tan"), terms, reason, stars, tan_rms_arcsec, rms_arcsec,
//   held_out_rms_arcsec, orders [...]}: SIP fitted to the matched stars, or refused.
// Conventions (docs/attitude.md): boresight = direction of the principal point (the image
// centre for the nominal pinhole); roll = position angle on the sky of the detector's +y axis
// (towards increasing row index), from north through east.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "adapters/fits/image_io.hpp"
#include "adapters/fits/observation_keywords.hpp"
#include "adapters/fits/wcs_file.hpp"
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
};

double round_to(double value, double scale) {
  return std::round(value * scale) / scale;
}

double ms_between(std::chrono::steady_clock::time_point a,
                  std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// --wcs-dir: the FITS WCS of a solved image (TAN for a distortion-free model, TAN-SIP
// otherwise; core/solve/sip_wcs.hpp), fitted to the CATALOG-frame attitude, into
// DIR/<image stem>.wcs. A model no SIP polynomial reaches within 0.05 px gives wcs_error
// instead (the solution itself stands).
void add_wcs(nlohmann::json& out, const SolveArgs& a, const std::string& file,
             const std::function<solve::TanSipWcs()>& fit, const std::string& sensor_model) {
  if (a.wcs_dir.empty()) return;
  solve::TanSipWcs wcs;
  try {
    wcs = fit();
  } catch (const InputError& e) {
    out["wcs_error"] = e.what();
    return;
  }
  std::filesystem::create_directories(a.wcs_dir);
  const auto path =
      std::filesystem::path(a.wcs_dir) / (std::filesystem::path(file).stem().string() + ".wcs");
  adapters::write_wcs_file(path, wcs, {file, sensor_model});
  out["wcs"] = path.string();
  out["wcs_type"] = wcs.is_sip() ? "TAN-SIP" : "TAN";
  if (wcs.stars_fitted == 0) out["wcs_max_error_px"] = wcs.max_error_px;  // vs the model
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

struct Context {
  const SolveArgs* args = nullptr;
  adapters::ObservationOverrides overrides;  // from the options; FITS keywords fill the rest
  // --calibration: the calibrated model and its id (else uncalibrated).
  std::optional<calib::CalibrationRecord> calibration;
  std::unique_ptr<solve::SolveSession> session;
  std::uint64_t sequence = 0;  // image index, orders the tracking prior (--track)
};

// Time, site and weather of one image: the options, else its FITS keywords. A site without a
// time is refused (yaw/pitch/roll need both).
adapters::Observation observation_of(const Context& ctx, const adapters::LoadedImage& loaded,
                                     const std::string& file, nlohmann::json& out) {
  adapters::Observation obs = adapters::resolve_observation(
      adapters::read_observation_keywords(loaded, file), ctx.overrides, file);
  if (obs.site && !obs.time) {
    throw InputError(file + ": site known (" + obs.site_source +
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

// One image through the session: calibrated (--calibration: the attitude is the BASE's,
// the mounting in the model, and the model and its id travel with the solution) or
// uncalibrated (the fitted pinhole with the nominal mounting).
nlohmann::json solve_one(Context& ctx, const std::string& file) {
  const SolveArgs& a = *ctx.args;
  nlohmann::json out{{"file", file}};
  const auto t0 = std::chrono::steady_clock::now();
  const adapters::LoadedImage loaded = adapters::read_image(file);
  const auto t1 = std::chrono::steady_clock::now();
  const adapters::Observation obs = observation_of(ctx, loaded, file, out);
  solve::FrameConditions conditions;
  conditions.time = obs.time;
  conditions.site = obs.site;
  conditions.weather = obs.weather;
  // Images carry no POSIX frame time here: the prior is the previous image's attitude,
  // not propagated.
  const solve::SessionResult result = ctx.session->solve(
      image::view_of(loaded.pixels), loaded.bit_depth <= 16 ? loaded.bit_depth : 0, ctx.sequence++,
      std::nullopt, conditions);
  const solve::FrameSolution& s = result.solution;
  if (ctx.calibration) {
    out["calibration_id"] = ctx.calibration->id;
    out["sensor_model"] = ctx.calibration->model.name();
  }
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
  const bool solved = solve::has_attitude(s);
  out["solved"] = solved;
  if (!s.reason.empty()) out["reason"] = s.reason;
  out["t_load_ms"] = round_to(ms_between(t0, t1), 1e3);
  out["t_extract_ms"] = round_to(s.t_extract_ms, 1e3);
  out["t_solve_ms"] = round_to(s.t_identify_ms + s.t_attitude_ms, 1e3);
  if (!solved) return out;
  add_attitude(out, s);
  if (ctx.calibration) {
    add_wcs(
        out, a, file,
        [&] {
          return solve::fit_tan_sip(ctx.calibration->model, solve::catalog_base_from_icrs(s));
        },
        std::string(ctx.calibration->model.name()) + " (calibration " + ctx.calibration->id + ")");
  } else {
    // The fitted pinhole in its own (sensor) axes: base = nominal mounting * sensor.
    const Eigen::Matrix3d sensor_from_icrs =
        frames::nominal_base_from_detector().transpose() * solve::catalog_base_from_icrs(s);
    add_wcs(
        out, a, file,
        [&] {
          return star_fitted_wcs(out, s,
                                 solve::fit_tan_sip(s.identification.camera, sensor_from_icrs));
        },
        "pinhole (the identification's fitted focal length)");
  }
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

void run_solve(const SolveArgs& a) {
  solve::validate(a.solver, [](const solve::SolverSettingSpec& spec) { return spec.flag; });
  Context ctx;
  ctx.args = &a;
  const ident::PatternDatabase db =
      ident::PatternDatabase::open(a.db.empty() ? default_database_path() : a.db);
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
  solve::ModelInUse model;  // uncalibrated unless --calibration
  if (!a.calibration.empty()) {
    ctx.calibration = calib::read_calibration_file(a.calibration);
    model = {std::make_shared<const calib::SensorModel>(ctx.calibration->model),
             ctx.calibration->id};
  }
  ctx.session = std::make_unique<solve::SolveSession>(db, solve::to_options(a.solver, a.track),
                                                      std::move(model));
  int failed = 0;
  for (const std::string& file : a.images) {
    nlohmann::json j;
    try {
      j = solve_one(ctx, file);
    } catch (const InputError& e) {
      ++failed;
      j = {{"file", file}, {"solved", false}, {"error", e.what()}};
      std::fprintf(stderr, "startrack: error: %s\n", e.what());
    } catch (const std::exception& e) {
      // Anything else (a decoder's exception on a strange file): this image fails, the
      // stream of the others goes on.
      ++failed;
      j = {{"file", file}, {"solved", false}, {"error", std::string("internal: ") + e.what()}};
      std::fprintf(stderr, "startrack: internal error on %s: %s\n", file.c_str(), e.what());
    }
    if (a.json) {
      std::printf("%s\n", j.dump().c_str());
    } else {
      print_row(j);
    }
    std::fflush(stdout);
  }
  if (failed > 0) {
    throw InputError(std::to_string(failed) + " of " + std::to_string(a.images.size()) +
                     " images could not be read");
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
      "Exit status 2 when an image cannot be read or the database is corrupt.");
  solve->add_option("images", a->images, "image files")->required();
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
  solve->callback([a] { run_solve(*a); });
}

}  // namespace startrack::cli
