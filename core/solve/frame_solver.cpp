#include "core/solve/frame_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include "core/astro/places.hpp"
#include "core/attitude/apparent_directions.hpp"
#include "core/attitude/base_comparison.hpp"
#include "core/attitude/local_level.hpp"
#include "core/attitude/wahba.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::solve {

const char* to_string(SolveStatus status) {
  switch (status) {
    case SolveStatus::kValid:
      return "valid";
    case SolveStatus::kNoStars:
      return "no_stars";
    case SolveStatus::kNotIdentified:
      return "not_identified";
    case SolveStatus::kDegraded:
      return "degraded";
  }
  return "unknown";
}

namespace {

using Clock = std::chrono::steady_clock;

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// 1-sigma of yaw, pitch, roll from the attitude covariance (base frame): the Euler-angle
// projection of core/attitude/base_comparison.hpp (the one Jacobian of the angles).
Eigen::Vector3d base_angles_sigma(const Eigen::Matrix3d& base_from_ned,
                                  const Eigen::Matrix3d& covariance_rad2) {
  const Eigen::Matrix3d c = attitude::base_angles_covariance_rad2(base_from_ned, covariance_rad2);
  return Eigen::Vector3d(std::sqrt(std::max(0.0, c(0, 0))), std::sqrt(std::max(0.0, c(1, 1))),
                         std::sqrt(std::max(0.0, c(2, 2))));
}

// North-east-down unit vector of an observed place.
Eigen::Vector3d ned_of(const astro::ObservedPlace& place) {
  const Eigen::Vector3d enu = astro::east_north_up(place);
  return {enu.y(), enu.x(), -enu.z()};
}

// A detection in the pixels identification works on, and where it came from.
struct IdealDetections {
  std::vector<ident::Detection> detections;  // ideal pinhole (calibrated) or measured pixels
  std::vector<int> extracted_index;          // index into the extraction of each detection
};

// Stage: the extracted stars as detections for identification. Calibrated: corrected
// through the model to the ideal pinhole of the nominal geometry (detector x = base y (mu),
// detector y = base x (nu)); detections outside the model's domain are dropped.
IdealDetections ideal_detections(const image::ExtractionResult& extracted,
                                 const calib::SensorModel* model) {
  IdealDetections out;
  out.detections.reserve(extracted.stars.size());
  out.extracted_index.reserve(extracted.stars.size());
  for (std::size_t i = 0; i < extracted.stars.size(); ++i) {
    const image::Star& s = extracted.stars[i];
    // The detection's significance (background noise alone) for the point-source cut: the
    // same stars pass it whether or not the gain (and so the stars' photon noise) is known.
    ident::Detection d{s.x_px,          s.y_px,    s.flux_adu,
                       s.detection_snr, s.fwhm_px, s.psf_over_pixel_chi2};
    if (model != nullptr) {
      const calib::NominalGeometry& g = model->geometry();
      const auto tangent = model->pixel_to_tangent({s.x_px, s.y_px});
      if (!tangent) continue;
      d.x_px = g.centre_x_px() + g.focal_length_px * tangent->mu;
      d.y_px = g.centre_y_px() + g.focal_length_px * tangent->nu;
    }
    out.detections.push_back(d);
    out.extracted_index.push_back(static_cast<int>(i));
  }
  return out;
}

// Centroid noise: given, or the median extractor error of the matched stars (0.3 px when
// the extractor gave none), never below the floor.
double centroid_sigma_of(const SolverOptions& options, const image::ExtractionResult& extracted,
                         const std::vector<int>& matched_extracted) {
  double sigma_px = options.centroid_sigma_px;
  if (!(sigma_px > 0.0)) {
    std::vector<double> errors_px;
    for (int i : matched_extracted) {
      const image::Star& s = extracted.stars[static_cast<std::size_t>(i)];
      if (s.x_err_px > 0.0 && s.y_err_px > 0.0) {
        errors_px.push_back(std::sqrt(0.5 * (s.x_err_px * s.x_err_px + s.y_err_px * s.y_err_px)));
      }
    }
    std::sort(errors_px.begin(), errors_px.end());
    sigma_px = errors_px.empty() ? 0.3 : errors_px[errors_px.size() / 2];
  }
  return std::max(sigma_px, options.min_centroid_sigma_px);
}

// The model's camera when the frame is calibrated: the ideal pinhole of its nominal geometry.
ident::PinholeCamera nominal_camera(const calib::SensorModel& model) {
  const calib::NominalGeometry& g = model.geometry();
  return {g.width_px, g.height_px, g.focal_length_px, g.centre_x_px(), g.centre_y_px()};
}

}  // namespace

std::optional<TrackingPrior> tracking_prior_of(const FrameSolution& solution) {
  if (!solution.identification.solved) return std::nullopt;
  return TrackingPrior{solution.identification.camera, solution.identification.sensor_from_icrs};
}

bool has_attitude(const FrameSolution& solution) {
  return solution.status == SolveStatus::kValid || solution.status == SolveStatus::kDegraded;
}

Eigen::Matrix3d catalog_base_from_icrs(const FrameSolution& s) {
  if (!s.true_attitude) return s.base_from_icrs;
  std::vector<attitude::VectorObservation> observations;
  observations.reserve(s.matched.size());
  const double sigma_rad =
      std::max(s.centroid_sigma_px, 0.01) / (s.focal_px > 0.0 ? s.focal_px : 1.0);
  for (const SolvedStar& star : s.matched) {
    observations.push_back({star.measured_unit, star.catalog_unit, sigma_rad});
  }
  if (observations.size() < 2) {
    throw InputError("catalog-frame attitude: " + std::to_string(observations.size()) +
                     " matched stars (need 2)");
  }
  return attitude::solve_wahba(observations).sensor_from_reference;
}

FrameSolver::FrameSolver(const ident::PatternDatabase& db, SolverOptions options)
    : db_(db), options_(std::move(options)) {
  if (!(options_.degraded_residual_ratio > 1.0)) {
    throw_bad_value("degraded residual ratio", options_.degraded_residual_ratio, "solver options",
                    "must be > 1");
  }
  if (!(options_.centroid_sigma_px >= 0.0) || !(options_.min_centroid_sigma_px > 0.0)) {
    throw InputError("solver options: centroid sigmas must be >= 0 (and the minimum > 0)");
  }
}

FrameSolution FrameSolver::solve(const image::ImageView& pixels, int bit_depth,
                                 const calib::SensorModel& model, const FrameConditions& conditions,
                                 const FrameSolution* previous) const {
  const std::optional<TrackingPrior> prior =
      previous != nullptr ? tracking_prior_of(*previous) : std::nullopt;
  return solve(pixels, bit_depth, &model, conditions, prior ? &*prior : nullptr);
}

FrameSolution FrameSolver::solve(const image::ImageView& pixels, int bit_depth,
                                 const calib::SensorModel* model, const FrameConditions& conditions,
                                 const TrackingPrior* prior, const image::TileRunner& tiles) const {
  check_frame(pixels.width_px, pixels.height_px, model);
  const auto t0 = Clock::now();
  image::ExtractOptions extract_options = options_.extract;
  extract_options.bit_depth = bit_depth;
  extract_options.max_stars = std::max(4 * options_.points.max_stars, 300);
  const image::ExtractionResult extracted = image::extract_stars(pixels, extract_options, tiles);
  const double t_extract_ms = ms_between(t0, Clock::now());
  FrameSolution out = solve_extracted(extracted, model, conditions, prior);
  out.t_extract_ms = t_extract_ms;
  return out;
}

FrameSolution FrameSolver::solve_centroids(const std::vector<Centroid>& centroids, int width_px,
                                           int height_px, const calib::SensorModel* model,
                                           const FrameConditions& conditions,
                                           const TrackingPrior* prior) const {
  check_frame(width_px, height_px, model);
  image::ExtractionResult extracted;
  extracted.width_px = width_px;
  extracted.height_px = height_px;
  extracted.stars.reserve(centroids.size());
  bool all_have_flux = !centroids.empty();
  for (std::size_t i = 0; i < centroids.size(); ++i) {
    const Centroid& c = centroids[i];
    if (!std::isfinite(c.x_px) || !std::isfinite(c.y_px) || !std::isfinite(c.flux) ||
        !std::isfinite(c.snr) || !std::isfinite(c.fwhm_px) || !std::isfinite(c.sigma_px)) {
      throw InputError("centroid " + std::to_string(i) + ": a value is not finite");
    }
    all_have_flux = all_have_flux && c.flux > 0.0;
    image::Star s;
    s.x_px = c.x_px;
    s.y_px = c.y_px;
    s.flux_adu = c.flux;
    // Unknown SNR passes the point-source cut; unknown width passes the width cut (0 = kept).
    s.snr = c.snr > 0.0 ? c.snr : std::numeric_limits<double>::max();
    s.detection_snr = s.snr;
    s.fwhm_px = std::max(c.fwhm_px, 0.0);
    s.x_err_px = s.y_err_px = std::max(c.sigma_px, 0.0);
    extracted.stars.push_back(s);
  }
  if (all_have_flux) {
    std::stable_sort(
        extracted.stars.begin(), extracted.stars.end(),
        [](const image::Star& a, const image::Star& b) { return a.flux_adu > b.flux_adu; });
  }
  if (extracted.stars.empty()) extracted.reason = "no centroids given";
  return solve_extracted(extracted, model, conditions, prior);
}

FrameSolution FrameSolver::solve_extracted(const image::ExtractionResult& extracted,
                                           const calib::SensorModel* model,
                                           const FrameConditions& conditions,
                                           const TrackingPrior* prior) const {
  FrameSolution out;
  out.calibrated = model != nullptr;
  out.width_px = extracted.width_px;
  out.height_px = extracted.height_px;
  const auto t1 = Clock::now();
  const IdealDetections ideal = ideal_detections(extracted, model);
  ident::PointSources points;
  ident::Identification id = identify(ideal.detections, extracted.width_px, extracted.height_px,
                                      model, prior, points, out);
  const auto t2 = Clock::now();
  out.t_identify_ms = ms_between(t1, t2);
  out.mode = id.mode;
  out.false_match_probability = id.false_match_probability;
  out.stars_extracted = static_cast<int>(points.stars.size());
  out.rejected_wide = points.rejected_wide;
  if (!id.solved) {
    if (points.stars.size() < 4) {
      out.status = SolveStatus::kNoStars;
      out.reason = extracted.reason.empty()
                       ? std::to_string(points.stars.size()) + " usable stars extracted (need 4)"
                       : "no stars: " + extracted.reason;
    } else {
      out.status = SolveStatus::kNotIdentified;
      out.reason = id.reason.empty() ? "not identified" : id.reason;
    }
    out.identification = std::move(id);
    return out;
  }
  // Index into the extraction of each point source.
  std::vector<int> extracted_of(points.stars.size());
  for (std::size_t i = 0; i < points.stars.size(); ++i) {
    extracted_of[i] = ideal.extracted_index[static_cast<std::size_t>(points.detection_index[i])];
  }
  attitude_of(extracted, extracted_of, points.stars, model, id, conditions, out);
  out.t_attitude_ms = ms_between(t2, Clock::now());
  out.identification = std::move(id);
  return out;
}

void FrameSolver::check_frame(int width_px, int height_px, const calib::SensorModel* model) const {
  if (width_px <= 0 || height_px <= 0) {
    throw InputError("frame: size " + std::to_string(width_px) + " x " + std::to_string(height_px) +
                     " px (empty image)");
  }
  if (model == nullptr) return;
  const calib::NominalGeometry& geometry = model->geometry();
  if (width_px != geometry.width_px || height_px != geometry.height_px) {
    throw InputError("frame: image is " + std::to_string(width_px) + " x " +
                     std::to_string(height_px) + " px but the sensor model (" + model->name() +
                     ") is for " + std::to_string(geometry.width_px) + " x " +
                     std::to_string(geometry.height_px) + " px");
  }
}

ident::Identification FrameSolver::identify(const std::vector<ident::Detection>& detections,
                                            int width_px, int height_px,
                                            const calib::SensorModel* model,
                                            const TrackingPrior* prior, ident::PointSources& points,
                                            FrameSolution& out) const {
  const int width = width_px, height = height_px;
  points = ident::select_point_sources(detections, options_.points);
  ident::Identification id;
  if (options_.tracking && prior != nullptr && points.stars.size() >= 4 &&
      prior->camera.width_px == width && prior->camera.height_px == height) {
    id = ident::track(db_, points.stars, prior->camera, prior->sensor_from_icrs, options_.track,
                      points.faint);
    if (id.solved) return id;
  }
  ident::IdentifyOptions identify = options_.identify;
  if (model != nullptr && !(identify.fov_estimate_rad > 0.0)) {
    identify.fov_estimate_rad = nominal_camera(*model).fov_rad();
  }
  // Lost-in-space, and the compact second attempt when it fails (a lit tree can own the
  // median width of the detections).
  ident::PointSourceIdentification found =
      ident::identify_point_sources(db_, detections, width, height, options_.points, identify);
  id = std::move(found.identification);
  if (found.compact_retry) {
    points = std::move(found.points);
    out.compact_retry = true;
  }
  out.compact_fwhm_px = found.compact_fwhm_px;
  if (id.solved && model != nullptr) id = confirmed_through_model(points, *model, std::move(id));
  return id;
}

ident::Identification FrameSolver::confirmed_through_model(const ident::PointSources& points,
                                                           const calib::SensorModel& model,
                                                           ident::Identification id) const {
  // Lost-in-space fits its own focal length to the matched pattern; a pattern in one corner
  // of a wide field can pull it by a percent, enough to pair a predicted star with its
  // neighbour 600 px away (a Pleiades star named as its neighbour, 1 frame in 1000 at 20 deg).
  // Confirm the match with the calibrated camera: predict every catalog star through the
  // model's focal length from the lost-in-space attitude, re-associate and re-test the
  // significance, as tracking does.
  ident::Identification confirmed = ident::track(db_, points.stars, nominal_camera(model),
                                                 id.sensor_from_icrs, options_.track, points.faint);
  if (!confirmed.solved) {
    id.solved = false;
    id.reason = "lost-in-space match not confirmed through the sensor model's focal length (" +
                confirmed.reason + ")";
    return id;
  }
  confirmed.mode = SolveMode::kLostInSpace;
  confirmed.false_match_probability =
      std::max(confirmed.false_match_probability, id.false_match_probability);
  confirmed.patterns_tried = id.patterns_tried;
  confirmed.candidates_verified = id.candidates_verified;
  confirmed.full_verifications = id.full_verifications;
  return confirmed;
}

void FrameSolver::attitude_of(const image::ExtractionResult& extracted,
                              const std::vector<int>& extracted_of,
                              const std::vector<ident::ImageStar>& stars,
                              const calib::SensorModel* model, const ident::Identification& id,
                              const FrameConditions& conditions, FrameSolution& out) const {
  std::vector<int> matched_extracted;
  matched_extracted.reserve(id.matches.size());
  for (const ident::StarMatch& m : id.matches) {
    matched_extracted.push_back(extracted_of[static_cast<std::size_t>(m.image_index)]);
  }
  const double sigma_px = centroid_sigma_of(options_, extracted, matched_extracted);
  const double focal = model != nullptr ? model->geometry().focal_length_px : id.camera.focal_px;
  out.centroid_sigma_px = sigma_px;
  out.focal_px = focal;

  std::unique_ptr<attitude::ApparentDirections> apparent;
  if (conditions.time) apparent = std::make_unique<attitude::ApparentDirections>(*conditions.time);
  out.true_attitude = apparent != nullptr;

  const Eigen::Matrix3d base_from_detector = frames::nominal_base_from_detector();
  std::vector<attitude::VectorObservation> observations;
  std::vector<std::size_t> matched_match;  // index into id.matches of each observation
  observations.reserve(id.matches.size());
  const double sigma_rad = sigma_px / focal;
  for (std::size_t k = 0; k < id.matches.size(); ++k) {
    const ident::StarMatch& m = id.matches[k];
    const image::Star& s = extracted.stars[static_cast<std::size_t>(matched_extracted[k])];
    std::optional<Eigen::Vector3d> body;
    if (model != nullptr) {
      body = model->pixel_to_base_direction({s.x_px, s.y_px});
    } else {
      const ident::ImageStar& ideal = stars[static_cast<std::size_t>(m.image_index)];
      body = base_from_detector * id.camera.direction(ideal.x_px, ideal.y_px);
    }
    if (!body) continue;
    body = options_.base_from_head * *body;  // head -> base (the mounting)
    matched_match.push_back(k);
    const astro::CatalogAstrometry astrometry = db_.star_astrometry(m.db_star);
    const Eigen::Vector3d reference =
        apparent ? apparent->apparent(astrometry) : db_.star_unit(m.db_star);
    observations.push_back({*body, reference, sigma_rad});
    const auto& db_star = db_.stars()[m.db_star];
    SolvedStar star;
    star.catalog_id = db_star.catalog_id;
    star.vmag = static_cast<double>(db_star.vmag);
    star.x_px = s.x_px;
    star.y_px = s.y_px;
    star.sigma_px = sigma_px;
    star.flux_adu = s.flux_adu;
    star.ra_rad = astrometry.ra_rad;
    star.dec_rad = astrometry.dec_rad;
    star.pm_ra_rad_per_yr = astrometry.pm_ra_rad_per_yr;
    star.pm_dec_rad_per_yr = astrometry.pm_dec_rad_per_yr;
    star.parallax_arcsec = astrometry.parallax_arcsec;
    star.reference_unit = reference;
    star.catalog_unit = db_.star_unit(m.db_star);
    star.measured_unit = *body;
    out.matched.push_back(star);
  }
  if (observations.size() < 3) {
    out.status = SolveStatus::kNotIdentified;
    out.reason = "identified stars fall outside the sensor model's domain";
    return;
  }
  const attitude::AttitudeSolution solution = attitude::solve_wahba(observations);
  for (std::size_t i = 0; i < out.matched.size(); ++i) {
    out.matched[i].residual_arcsec = solution.residual_arcsec[i];
  }
  // A-posteriori variance factor: residuals above the stated noise (a wrong or stale
  // calibration, the distortion of an uncalibrated lens) scale the covariance up to match
  // them, and mark the solution DEGRADED when the RMS ratio exceeds the configured bound.
  const double dof = 2.0 * static_cast<double>(observations.size()) - 3.0;
  const double variance_factor = dof > 0 ? solution.chi_square / dof : 1.0;
  out.covariance_rad2 = solution.covariance_rad2 * std::max(1.0, variance_factor);
  out.base_from_icrs = solution.sensor_from_reference;
  out.residual_rms_arcsec = solution.residual_rms_arcsec;
  out.pointing = frames::sky_pointing_of(out.base_from_icrs);
  out.sigma_cross_boresight_rad =
      std::sqrt(0.5 * (out.covariance_rad2(0, 0) + out.covariance_rad2(1, 1)));
  out.sigma_roll_rad = std::sqrt(out.covariance_rad2(2, 2));
  if (conditions.time && conditions.site) {
    std::vector<std::uint32_t> db_stars;
    db_stars.reserve(matched_match.size());
    for (std::size_t k : matched_match) db_stars.push_back(id.matches[k].db_star);
    local_level_of(observations, db_stars, conditions, out);
  }
  const double rms_ratio = std::sqrt(std::max(0.0, variance_factor));
  if (rms_ratio > options_.degraded_residual_ratio) {
    out.status = SolveStatus::kDegraded;
    char text[160];
    std::snprintf(text, sizeof text,
                  "residuals %.1f x the centroid noise (%.2f\" RMS): sensor model off?", rms_ratio,
                  solution.residual_rms_arcsec);
    out.reason = text;
  } else {
    out.status = SolveStatus::kValid;
  }
}

void FrameSolver::local_level_of(const std::vector<attitude::VectorObservation>& observations,
                                 const std::vector<std::uint32_t>& db_stars,
                                 const FrameConditions& conditions, FrameSolution& out) const {
  // The same measured directions against the observed places: base_from_ned directly.
  const astro::Weather weather = conditions.weather.value_or(astro::Weather{});
  const astro::ObservedPlaces places(*conditions.time, *conditions.site, weather, conditions.eop,
                                     "frame conditions");
  std::vector<attitude::VectorObservation> local = observations;
  for (std::size_t i = 0; i < local.size(); ++i) {
    local[i].reference = ned_of(places.observe(db_.star_astrometry(db_stars[i])));
  }
  const attitude::AttitudeSolution level = attitude::solve_wahba(local);
  const double level_dof = 2.0 * static_cast<double>(local.size()) - 3.0;
  const double level_factor = level_dof > 0 ? level.chi_square / level_dof : 1.0;
  out.local_level.base_from_ned = level.sensor_from_reference;
  out.local_level.covariance_rad2 = level.covariance_rad2 * std::max(1.0, level_factor);
  out.base_angles = frames::base_angles_of(level.sensor_from_reference.transpose());
  out.base_angles_sigma_rad =
      base_angles_sigma(out.local_level.base_from_ned, out.local_level.covariance_rad2);
  out.refraction_applied = weather.pressure_hpa > 0.0;
}

}  // namespace startrack::solve
