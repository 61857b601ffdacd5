// `startrack solve IMAGE...`: star extraction, lost-in-space identification (or tracking
// through a sequence), attitude with covariance, per image.
//
// Output: a table per image, or with --json one JSON object per image per line (JSON lines):
//   file, solved, reason (when not), mode, frame, ra_deg, dec_deg, roll_deg, fov_deg,
//   focal_px, matched, stars, residual_rms_arcsec, false_match_probability,
//   attitude_sigma_arcsec {cross_boresight, roll}, quaternion_base_from_icrs [w, x, y, z],
//   t_load_ms, t_extract_ms, t_solve_ms, and with --time: ra_catalog_deg, dec_catalog_deg;
//   with --time and the site: yaw_deg, pitch_deg, roll_base_deg (against the stars' observed
//   places: diurnal aberration, and refraction when the pressure is known), refraction;
//   time_source, site_source, weather_source say where each came from (option or FITS
//   keyword, adapters/fits/observation_keywords.hpp); with --wcs-dir: wcs,
//   wcs_type, wcs_max_error_px (or wcs_error when no SIP polynomial reaches the model).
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
#include "core/astro/places.hpp"
#include "core/astro/site.hpp"
#include "core/astro/time_scales.hpp"
#include "core/attitude/apparent_directions.hpp"
#include "core/attitude/boresight.hpp"
#include "core/attitude/frames.hpp"
#include "core/attitude/local_level.hpp"
#include "core/attitude/wahba.hpp"
#include "core/calib/calibration_file.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/ident/identifier.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/ident/point_sources.hpp"
#include "core/image/extract.hpp"
#include "core/solve/frame_solver.hpp"
#include "core/solve/sip_wcs.hpp"
#include "tools/startrack/commands.hpp"

namespace startrack::cli {

std::string default_database_path();  // cmd_db.cpp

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
  double centroid_sigma_px = 0.0;
  double gain_e_per_adu = 0.0;
  double match_radius_px = 3.0;
  double false_match_bound = 1e-9;
  int max_stars = 60;
  double max_fwhm_ratio = 2.5;
  double min_snr = 5.0;
  int pattern_stars = 12;
  int max_verifications = 300;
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
  out["wcs_max_error_px"] = wcs.max_error_px;
}

// The catalog-frame (J2000 astrometric) base attitude of a calibrated solution: the solver's
// own when it had no time, else Wahba's solution of the same stars against their catalog
// directions (the solver's is then the true attitude, aberration removed).
Eigen::Matrix3d catalog_base_from_icrs(const solve::FrameSolution& s,
                                       const calib::SensorModel& model) {
  if (!s.true_attitude) return s.base_from_icrs;
  std::vector<attitude::VectorObservation> observations;
  for (const solve::SolvedStar& star : s.matched) {
    const auto body = model.pixel_to_base_direction({star.x_px, star.y_px});
    if (!body) continue;
    const Eigen::Vector3d reference(std::cos(star.dec_rad) * std::cos(star.ra_rad),
                                    std::cos(star.dec_rad) * std::sin(star.ra_rad),
                                    std::sin(star.dec_rad));
    observations.push_back(
        {*body, reference, std::max(star.sigma_px, 0.01) / model.geometry().focal_length_px});
  }
  return attitude::solve_wahba(observations).sensor_from_reference;
}

// Yaw, pitch, roll of the base relative to local NED: Wahba's solution of the measured
// directions (base frame) against the stars' observed places at the site (diurnal
// aberration, polar motion zero, refraction from the weather), as core/solve does.
frames::BaseAngles base_angles_observed(const std::vector<attitude::VectorObservation>& base,
                                        const std::vector<astro::CatalogAstrometry>& stars,
                                        const adapters::Observation& obs) {
  const astro::ObservedPlaces places(*obs.time, *obs.site, obs.weather, {},
                                     obs.site_source.empty() ? "site" : obs.site_source);
  std::vector<attitude::VectorObservation> local = base;
  for (std::size_t i = 0; i < local.size(); ++i) {
    const Eigen::Vector3d enu = astro::east_north_up(places.observe(stars[i]));
    local[i].reference = Eigen::Vector3d(enu.y(), enu.x(), -enu.z());
  }
  return frames::base_angles_of(attitude::solve_wahba(local).sensor_from_reference.transpose());
}

struct Context {
  const SolveArgs* args = nullptr;
  const ident::PatternDatabase* db = nullptr;
  adapters::ObservationOverrides overrides;  // from the options; FITS keywords fill the rest
  // Tracking state (--track): the previous solution.
  std::optional<ident::Identification> previous;
  // --calibration: the calibrated model, its id, and the solver that uses it.
  std::optional<calib::CalibrationRecord> calibration;
  std::unique_ptr<solve::FrameSolver> solver;
  std::optional<solve::FrameSolution> previous_solution;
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

// With --calibration: the frame through core/solve and the calibrated sensor model, so the
// attitude is the BASE's (the mounting is in the model) and the model and its id travel
// with the solution.
nlohmann::json solve_one_calibrated(Context& ctx, const std::string& file) {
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
  const calib::SensorModel& model = ctx.calibration->model;
  const solve::FrameSolution s = ctx.solver->solve(
      image::view_of(loaded.pixels), loaded.bit_depth <= 16 ? loaded.bit_depth : 16, model,
      conditions, a.track && ctx.previous_solution ? &*ctx.previous_solution : nullptr);
  out["calibration_id"] = ctx.calibration->id;
  out["sensor_model"] = model.name();
  out["status"] = solve::to_string(s.status);
  out["mode"] = s.mode.empty() ? "lost-in-space" : s.mode;
  out["stars"] = s.stars_extracted;
  const bool solved =
      s.status == solve::SolveStatus::kValid || s.status == solve::SolveStatus::kDegraded;
  out["solved"] = solved;
  if (!s.reason.empty()) out["reason"] = s.reason;
  out["t_load_ms"] = round_to(ms_between(t0, t1), 1e3);
  out["t_extract_ms"] = round_to(s.t_extract_ms, 1e3);
  out["t_solve_ms"] = round_to(s.t_identify_ms + s.t_attitude_ms, 1e3);
  if (!solved) {
    ctx.previous_solution.reset();
    return out;
  }
  out["frame"] = s.true_attitude
                     ? "icrs (true attitude: apparent places, aberration removed)"
                     : "icrs catalog (J2000 astrometric; no --time, aberration not removed)";
  out["ra_deg"] = round_to(rad_to_deg(s.pointing.ra_rad), 1e7);
  out["dec_deg"] = round_to(rad_to_deg(s.pointing.dec_rad), 1e7);
  out["roll_deg"] = round_to(rad_to_deg(s.pointing.roll_rad), 1e6);
  out["fov_deg"] = round_to(
      rad_to_deg(2.0 *
                 std::atan(0.5 * std::max(model.geometry().width_px, model.geometry().height_px) /
                           model.geometry().focal_length_px)),
      1e5);
  out["matched"] = s.matched.size();
  out["residual_rms_arcsec"] = round_to(s.residual_rms_arcsec, 1e3);
  out["false_match_probability"] = s.false_match_probability;
  out["attitude_sigma_arcsec"] = {
      {"cross_boresight", round_to(rad_to_arcsec(s.sigma_cross_boresight_rad), 1e4)},
      {"roll", round_to(rad_to_arcsec(s.sigma_roll_rad), 1e4)}};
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
  add_wcs(
      out, a, file, [&] { return solve::fit_tan_sip(model, catalog_base_from_icrs(s, model)); },
      std::string(model.name()) + " (calibration " + ctx.calibration->id + ")");
  ctx.previous_solution = s;
  return out;
}

nlohmann::json solve_one(Context& ctx, const std::string& file) {
  const SolveArgs& a = *ctx.args;
  nlohmann::json out{{"file", file}};
  const auto t0 = std::chrono::steady_clock::now();
  const adapters::LoadedImage loaded = adapters::read_image(file);
  const auto t1 = std::chrono::steady_clock::now();
  const adapters::Observation obs = observation_of(ctx, loaded, file, out);
  const std::unique_ptr<attitude::ApparentDirections> apparent =
      obs.time ? std::make_unique<attitude::ApparentDirections>(*obs.time) : nullptr;
  image::ExtractOptions extract_options;
  if (loaded.bit_depth <= 16) extract_options.bit_depth = loaded.bit_depth;
  extract_options.gain_e_per_adu = a.gain_e_per_adu;
  extract_options.max_stars = std::max(4 * a.max_stars, 300);
  const image::ExtractionResult extracted =
      image::extract_stars(image::view_of(loaded.pixels), extract_options);
  const auto t2 = std::chrono::steady_clock::now();
  std::vector<ident::Detection> detections;
  for (const auto& s : extracted.stars) {
    detections.push_back({s.x_px, s.y_px, s.flux_adu, s.snr, s.fwhm_px});
  }
  ident::PointSourceOptions point_options;
  point_options.max_fwhm_ratio = a.max_fwhm_ratio;
  point_options.min_snr = a.min_snr;
  point_options.max_stars = a.max_stars;
  ident::PointSources points = ident::select_point_sources(detections, point_options);
  const std::vector<ident::ImageStar>& stars = points.stars;  // follows `points`
  const int rejected_wide = points.rejected_wide;
  const int width = extracted.width_px, height = extracted.height_px;
  out["width"] = width;
  out["height"] = height;
  out["stars"] = stars.size();
  out["rejected_wide"] = rejected_wide;

  ident::Identification id;
  if (a.track && ctx.previous && ctx.previous->solved && ctx.previous->camera.width_px == width &&
      ctx.previous->camera.height_px == height) {
    ident::TrackOptions track_options;
    track_options.match_radius_px = a.match_radius_px;
    track_options.false_match_bound = a.false_match_bound;
    id = ident::track(*ctx.db, stars, ctx.previous->camera, ctx.previous->sensor_from_icrs,
                      track_options);
  }
  if (!id.solved) {
    ident::IdentifyOptions options;
    options.fov_estimate_rad = deg_to_rad(a.fov_deg);
    options.fov_tolerance = a.fov_tolerance;
    options.match_radius_px = a.match_radius_px;
    options.false_match_bound = a.false_match_bound;
    options.pattern_image_stars = a.pattern_stars;
    options.max_verifications = a.max_verifications;
    if (stars.empty()) {
      id.reason = extracted.reason.empty() ? "no stars extracted" : "no stars: " + extracted.reason;
    } else {
      // With a second attempt on the compact detections when the first fails
      // (ident::identify_point_sources: a lit tree can own the median width).
      ident::PointSourceIdentification found =
          ident::identify_point_sources(*ctx.db, detections, width, height, point_options, options);
      id = std::move(found.identification);
      if (found.compact_retry) {
        points = std::move(found.points);
        out["stars"] = stars.size();
        out["point_sources"] = "compact retry: FWHM <= " +
                               std::to_string(ident::kCompactFwhmRatio * found.compact_fwhm_px) +
                               " px";
      }
    }
  }
  std::vector<double> errors_px;
  for (int i : points.detection_index) {
    const auto& s = extracted.stars[static_cast<std::size_t>(i)];
    if (s.x_err_px > 0.0 && s.y_err_px > 0.0) {
      errors_px.push_back(std::sqrt(0.5 * (s.x_err_px * s.x_err_px + s.y_err_px * s.y_err_px)));
    }
  }
  out["mode"] = id.mode.empty() ? "lost-in-space" : id.mode;
  out["solved"] = id.solved;
  if (!id.solved) {
    const auto t3 = std::chrono::steady_clock::now();
    out["reason"] = id.reason;
    out["t_load_ms"] = round_to(ms_between(t0, t1), 1e3);
    out["t_extract_ms"] = round_to(ms_between(t1, t2), 1e3);
    out["t_solve_ms"] = round_to(ms_between(t2, t3), 1e3);
    ctx.previous.reset();
    return out;
  }
  // Centroid noise: the extractor's median error, never below 0.05 px, unless given.
  double sigma_px = a.centroid_sigma_px;
  if (!(sigma_px > 0.0)) {
    std::sort(errors_px.begin(), errors_px.end());
    sigma_px = errors_px.empty() ? 0.3 : std::max(0.05, errors_px[errors_px.size() / 2]);
  }
  attitude::AttitudeSolution catalog_frame =
      ident::solve_identified_attitude(*ctx.db, stars, id, sigma_px, nullptr);
  attitude::AttitudeSolution solution =
      apparent ? ident::solve_identified_attitude(*ctx.db, stars, id, sigma_px, apparent.get())
               : catalog_frame;
  // A-posteriori variance factor: when the residuals exceed the stated noise (lens
  // distortion of an uncalibrated sensor, say), the covariance grows to match them.
  const double dof = 2.0 * static_cast<double>(id.matches.size()) - 3.0;
  const double variance_factor = dof > 0 ? std::max(1.0, solution.chi_square / dof) : 1.0;
  const Eigen::Matrix3d covariance = solution.covariance_rad2 * variance_factor;
  const auto t3 = std::chrono::steady_clock::now();

  const attitude::Boresight b = attitude::boresight_of(solution.sensor_from_reference);
  const attitude::AttitudeSigma sigma = attitude::attitude_sigma(covariance);
  out["frame"] = apparent ? "icrs (true attitude: apparent places, aberration removed)"
                          : "icrs catalog (J2000 astrometric; no --time, aberration not removed)";
  out["ra_deg"] = round_to(rad_to_deg(b.ra_rad), 1e7);
  out["dec_deg"] = round_to(rad_to_deg(b.dec_rad), 1e7);
  out["roll_deg"] = round_to(rad_to_deg(b.roll_rad), 1e6);
  if (apparent) {
    const attitude::Boresight c = attitude::boresight_of(catalog_frame.sensor_from_reference);
    out["ra_catalog_deg"] = round_to(rad_to_deg(c.ra_rad), 1e7);
    out["dec_catalog_deg"] = round_to(rad_to_deg(c.dec_rad), 1e7);
  }
  out["fov_deg"] = round_to(rad_to_deg(id.camera.fov_rad()), 1e5);
  out["focal_px"] = round_to(id.camera.focal_px, 1e3);
  out["matched"] = id.matches.size();
  out["residual_rms_arcsec"] = round_to(solution.residual_rms_arcsec, 1e3);
  out["false_match_probability"] = id.false_match_probability;
  out["centroid_sigma_px"] = round_to(sigma_px, 1e4);
  out["attitude_sigma_arcsec"] = {
      {"cross_boresight", round_to(rad_to_arcsec(sigma.cross_boresight_rad), 1e4)},
      {"roll", round_to(rad_to_arcsec(sigma.roll_rad), 1e4)}};
  // The base attitude quaternion (docs/conventions.md: base_from_icrs, scalar first, w >= 0),
  // with the nominal detector mounting.
  const auto q = frames::scalar_first(frames::attitude_quaternion(
      frames::nominal_base_from_detector() * solution.sensor_from_reference));
  out["quaternion_base_from_icrs"] = {round_to(q[0], 1e12), round_to(q[1], 1e12),
                                      round_to(q[2], 1e12), round_to(q[3], 1e12)};
  if (obs.time && obs.site) {
    // The identification's pinhole directions, turned into the base frame by the nominal
    // mounting, against the observed places.
    const Eigen::Matrix3d base_from_sensor = attitude::nominal_base_from_sensor();
    std::vector<attitude::VectorObservation> base;
    std::vector<astro::CatalogAstrometry> astrometry;
    for (const auto& m : id.matches) {
      const ident::ImageStar& star = stars[static_cast<std::size_t>(m.image_index)];
      base.push_back({base_from_sensor * id.camera.direction(star.x_px, star.y_px),
                      Eigen::Vector3d::UnitZ(), sigma_px / id.camera.focal_px});
      astrometry.push_back(ctx.db->star_astrometry(m.db_star));
    }
    const frames::BaseAngles angles = base_angles_observed(base, astrometry, obs);
    out["yaw_deg"] = round_to(rad_to_deg(angles.yaw_rad), 1e6);
    out["pitch_deg"] = round_to(rad_to_deg(angles.pitch_rad), 1e6);
    out["roll_base_deg"] = round_to(rad_to_deg(angles.roll_rad), 1e6);
    out["refraction"] = obs.weather.pressure_hpa > 0.0;
  }
  add_wcs(
      out, a, file,
      [&] { return solve::fit_tan_sip(id.camera, catalog_frame.sensor_from_reference); },
      "pinhole (the identification's fitted focal length)");
  out["t_load_ms"] = round_to(ms_between(t0, t1), 1e3);
  out["t_extract_ms"] = round_to(ms_between(t1, t2), 1e3);
  out["t_solve_ms"] = round_to(ms_between(t2, t3), 1e3);
  ctx.previous = id;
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
  if (!(a.fov_deg >= 0.0 && a.fov_deg <= 90.0)) {
    throw_bad_value("field of view", a.fov_deg, "--fov", "must lie in [0, 90] deg (0 = unknown)");
  }
  if (!(a.fov_tolerance > 0.0 && a.fov_tolerance < 1.0)) {
    throw_bad_value("field-of-view tolerance", a.fov_tolerance, "--fov-tolerance",
                    "must lie in (0, 1)");
  }
  if (!(a.match_radius_px > 0.0 && a.match_radius_px <= 50.0)) {
    throw_bad_value("match radius", a.match_radius_px, "--match-radius", "must lie in (0, 50] px");
  }
  if (!(a.false_match_bound > 0.0 && a.false_match_bound < 1.0)) {
    throw_bad_value("false-match bound", a.false_match_bound, "--false-match-bound",
                    "must lie in (0, 1)");
  }
  if (a.pattern_stars < 4 || a.pattern_stars > 40) {
    throw_bad_value("pattern stars", a.pattern_stars, "--pattern-stars", "must lie in 4..40");
  }
  if (!(a.gain_e_per_adu >= 0.0 && a.gain_e_per_adu <= 1000.0)) {
    throw_bad_value("gain", a.gain_e_per_adu, "--gain",
                    "must lie in [0, 1000] e-/ADU (0 = unknown)");
  }
  if (a.max_verifications < 1) {
    throw_bad_value("max verifications", a.max_verifications, "--max-verifications",
                    "must be >= 1");
  }
  Context ctx;
  ctx.args = &a;
  const ident::PatternDatabase db =
      ident::PatternDatabase::open(a.db.empty() ? default_database_path() : a.db);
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
  if (!a.calibration.empty()) {
    ctx.calibration = calib::read_calibration_file(a.calibration);
    solve::SolverOptions options;
    options.identify.fov_estimate_rad = deg_to_rad(a.fov_deg);
    options.identify.fov_tolerance = a.fov_tolerance;
    options.identify.match_radius_px = a.match_radius_px;
    options.identify.false_match_bound = a.false_match_bound;
    options.identify.pattern_image_stars = a.pattern_stars;
    options.identify.max_verifications = a.max_verifications;
    options.track.match_radius_px = a.match_radius_px;
    options.track.false_match_bound = a.false_match_bound;
    options.points.max_stars = a.max_stars;
    options.points.min_snr = a.min_snr;
    options.points.max_fwhm_ratio = a.max_fwhm_ratio;
    options.centroid_sigma_px = a.centroid_sigma_px;
    options.extract.gain_e_per_adu = a.gain_e_per_adu;
    options.tracking = a.track;
    ctx.solver = std::make_unique<solve::FrameSolver>(db, options);
  }
  int failed = 0;
  for (const std::string& file : a.images) {
    nlohmann::json j;
    try {
      j = ctx.solver ? solve_one_calibrated(ctx, file) : solve_one(ctx, file);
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
  solve
      ->add_option("--fov", a->fov_deg,
                   "field-of-view estimate across the larger image dimension, deg (0 = unknown)")
      ->capture_default_str();
  solve->add_option("--fov-tolerance", a->fov_tolerance, "relative tolerance of --fov")
      ->capture_default_str();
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
  solve
      ->add_option("--centroid-sigma", a->centroid_sigma_px,
                   "centroid noise per axis, px (0 = the extractor's estimate)")
      ->capture_default_str();
  solve
      ->add_option("--gain", a->gain_e_per_adu,
                   "detector gain, e-/ADU: centroid errors with the stars' photon noise "
                   "(0 = unknown)")
      ->capture_default_str();
  solve->add_option("--match-radius", a->match_radius_px, "largest star-to-prediction distance, px")
      ->capture_default_str();
  solve
      ->add_option("--false-match-bound", a->false_match_bound,
                   "accept an identification only below this false-match probability")
      ->capture_default_str();
  solve->add_option("--max-stars", a->max_stars, "brightest extracted stars used")
      ->capture_default_str();
  solve
      ->add_option("--max-fwhm-ratio", a->max_fwhm_ratio,
                   "drop detections wider than this times the median FWHM (not point sources)")
      ->capture_default_str();
  solve->add_option("--min-snr", a->min_snr, "drop detections below this signal-to-noise ratio")
      ->capture_default_str();
  solve
      ->add_option("--pattern-stars", a->pattern_stars,
                   "brightest image stars combined into 4-star patterns (4..40)")
      ->capture_default_str();
  solve
      ->add_option("--max-verifications", a->max_verifications,
                   "bound on full verifications per image (bounds the time of unsolvable frames)")
      ->capture_default_str();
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
                    "with the distortion of the --calibration model, within 0.01 px) mapping "
                    "pixels to ICRS catalog places (J2000 astrometric, as plate solvers fit)");
  solve->callback([a] { run_solve(*a); });
}

}  // namespace startrack::cli
