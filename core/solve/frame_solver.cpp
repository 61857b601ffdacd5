#include "core/solve/frame_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include "core/astro/places.hpp"
#include "core/attitude/apparent_directions.hpp"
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

// Rotation exp(-[v x]) (the attitude-error convention of core/attitude/wahba.hpp).
Eigen::Matrix3d error_rotation(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(-angle, v / angle).toRotationMatrix();
}

double wrap_pi(double angle_rad) {
  return std::remainder(angle_rad, 2.0 * kPi);
}

// 1-sigma of yaw, pitch, roll from the attitude covariance (base frame), by a numerical
// Jacobian of the Euler angles with respect to the attitude error.
Eigen::Vector3d base_angles_sigma(const Eigen::Matrix3d& base_from_ned,
                                  const Eigen::Matrix3d& covariance_rad2) {
  const frames::BaseAngles a0 = frames::base_angles_of(base_from_ned.transpose());
  constexpr double kStep = 1e-6;
  Eigen::Matrix3d jacobian;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Matrix3d perturbed =
        error_rotation(kStep * Eigen::Vector3d::Unit(k)) * base_from_ned;
    const frames::BaseAngles a = frames::base_angles_of(perturbed.transpose());
    jacobian(0, k) = wrap_pi(a.yaw_rad - a0.yaw_rad) / kStep;
    jacobian(1, k) = wrap_pi(a.pitch_rad - a0.pitch_rad) / kStep;
    jacobian(2, k) = wrap_pi(a.roll_rad - a0.roll_rad) / kStep;
  }
  const Eigen::Matrix3d c = jacobian * covariance_rad2 * jacobian.transpose();
  return Eigen::Vector3d(std::sqrt(std::max(0.0, c(0, 0))), std::sqrt(std::max(0.0, c(1, 1))),
                         std::sqrt(std::max(0.0, c(2, 2))));
}

// North-east-down unit vector of an observed place.
Eigen::Vector3d ned_of(const astro::ObservedPlace& place) {
  const Eigen::Vector3d enu = astro::east_north_up(place);
  return {enu.y(), enu.x(), -enu.z()};
}

}  // namespace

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
  const calib::NominalGeometry& geometry = model.geometry();
  if (pixels.width_px <= 0 || pixels.height_px <= 0) throw InputError("frame: empty image");
  if (pixels.width_px != geometry.width_px || pixels.height_px != geometry.height_px) {
    throw InputError("frame: image is " + std::to_string(pixels.width_px) + " x " +
                     std::to_string(pixels.height_px) + " px but the sensor model (" +
                     model.name() + ") is for " + std::to_string(geometry.width_px) + " x " +
                     std::to_string(geometry.height_px) + " px");
  }
  FrameSolution out;
  const auto t0 = Clock::now();
  image::ExtractOptions extract_options = options_.extract;
  extract_options.bit_depth = bit_depth;
  extract_options.max_stars = std::max(4 * options_.points.max_stars, 300);
  const image::ExtractionResult extracted = image::extract_stars(pixels, extract_options);
  const auto t1 = Clock::now();
  out.t_extract_ms = ms_between(t0, t1);

  std::vector<ident::Detection> detections;
  detections.reserve(extracted.stars.size());
  for (const auto& s : extracted.stars) {
    detections.push_back({s.x_px, s.y_px, s.flux_adu, s.snr, s.fwhm_px});
  }
  const ident::PointSources points = ident::select_point_sources(detections, options_.points);
  out.stars_extracted = static_cast<int>(points.stars.size());

  // Identification works on positions corrected through the model to the ideal pinhole of
  // the nominal geometry: detector x = base y (mu), detector y = base x (nu).
  const double focal = geometry.focal_length_px;
  const double cx = geometry.centre_x_px(), cy = geometry.centre_y_px();
  std::vector<ident::ImageStar> ideal;
  std::vector<int> measured_index;  // index into points.stars of each ideal star
  ideal.reserve(points.stars.size());
  for (std::size_t i = 0; i < points.stars.size(); ++i) {
    const ident::ImageStar& s = points.stars[i];
    const auto tangent = model.pixel_to_tangent({s.x_px, s.y_px});
    if (!tangent) continue;
    ideal.push_back({cx + focal * tangent->mu, cy + focal * tangent->nu, s.flux});
    measured_index.push_back(static_cast<int>(i));
  }
  if (ideal.size() < 4) {
    out.status = SolveStatus::kNoStars;
    out.reason = extracted.reason.empty()
                     ? std::to_string(ideal.size()) + " usable stars extracted (need 4)"
                     : "no stars: " + extracted.reason;
    out.t_identify_ms = ms_between(t1, Clock::now());
    return out;
  }

  ident::Identification id;
  if (options_.tracking && previous != nullptr && previous->identification.solved &&
      previous->identification.camera.width_px == geometry.width_px &&
      previous->identification.camera.height_px == geometry.height_px) {
    id = ident::track(db_, ideal, previous->identification.camera,
                      previous->identification.sensor_from_icrs, options_.track);
  }
  if (!id.solved) {
    ident::IdentifyOptions identify = options_.identify;
    if (!(identify.fov_estimate_rad > 0.0)) {
      identify.fov_estimate_rad =
          2.0 * std::atan(0.5 * std::max(geometry.width_px, geometry.height_px) / focal);
    }
    id = ident::identify_lost_in_space(db_, ideal, geometry.width_px, geometry.height_px, identify);
    if (id.solved) {
      // Lost-in-space fits its own focal length to the matched pattern; a pattern in one
      // corner of a wide field can pull it by a percent, enough to pair a predicted star with
      // its neighbour 600 px away (a Pleiades star named as its neighbour, 1 frame in 1000 at
      // 20 deg). Confirm the match with the calibrated camera: predict every catalog star
      // through the model's focal length from the lost-in-space attitude, re-associate and
      // re-test the significance, as tracking does.
      const ident::PinholeCamera calibrated{geometry.width_px, geometry.height_px, focal, cx, cy};
      ident::Identification confirmed =
          ident::track(db_, ideal, calibrated, id.sensor_from_icrs, options_.track);
      if (confirmed.solved) {
        confirmed.mode = "lost-in-space";
        confirmed.false_match_probability =
            std::max(confirmed.false_match_probability, id.false_match_probability);
        confirmed.patterns_tried = id.patterns_tried;
        confirmed.candidates_verified = id.candidates_verified;
        confirmed.full_verifications = id.full_verifications;
        id = std::move(confirmed);
      } else {
        id.solved = false;
        id.reason = "lost-in-space match not confirmed through the sensor model's focal length (" +
                    confirmed.reason + ")";
      }
    }
  }
  const auto t2 = Clock::now();
  out.t_identify_ms = ms_between(t1, t2);
  out.mode = id.mode.empty() ? "lost-in-space" : id.mode;
  out.false_match_probability = id.false_match_probability;
  if (!id.solved) {
    out.status = SolveStatus::kNotIdentified;
    out.reason = id.reason.empty() ? "not identified" : id.reason;
    out.identification = std::move(id);
    return out;
  }

  // Centroid noise: given, or the extractor's median error (never below the floor).
  double sigma_px = options_.centroid_sigma_px;
  if (!(sigma_px > 0.0)) {
    std::vector<double> errors_px;
    for (const auto& m : id.matches) {
      const int detection = points.detection_index[static_cast<std::size_t>(
          measured_index[static_cast<std::size_t>(m.image_index)])];
      const auto& s = extracted.stars[static_cast<std::size_t>(detection)];
      if (s.x_err_px > 0.0 && s.y_err_px > 0.0) {
        errors_px.push_back(std::sqrt(0.5 * (s.x_err_px * s.x_err_px + s.y_err_px * s.y_err_px)));
      }
    }
    std::sort(errors_px.begin(), errors_px.end());
    sigma_px = errors_px.empty() ? 0.3 : errors_px[errors_px.size() / 2];
  }
  sigma_px = std::max(sigma_px, options_.min_centroid_sigma_px);

  std::unique_ptr<attitude::ApparentDirections> apparent;
  if (conditions.time) apparent = std::make_unique<attitude::ApparentDirections>(*conditions.time);
  out.true_attitude = apparent != nullptr;

  std::vector<attitude::VectorObservation> observations;
  std::vector<std::size_t> matched_match;  // index into id.matches of each observation
  observations.reserve(id.matches.size());
  const double sigma_rad = sigma_px / focal;
  for (std::size_t k = 0; k < id.matches.size(); ++k) {
    const ident::StarMatch& m = id.matches[k];
    const ident::ImageStar& s = points.stars[static_cast<std::size_t>(
        measured_index[static_cast<std::size_t>(m.image_index)])];
    const auto body = model.pixel_to_base_direction({s.x_px, s.y_px});
    if (!body) continue;
    matched_match.push_back(k);
    const astro::CatalogAstrometry astrometry = db_.star_astrometry(m.db_star);
    const Eigen::Vector3d reference =
        apparent ? apparent->apparent(astrometry) : db_.star_unit(m.db_star);
    observations.push_back({*body, reference, sigma_rad});
    const auto& db_star = db_.stars()[m.db_star];
    SolvedStar star;
    star.catalog_id = db_star.catalog_id;
    star.vmag = db_star.vmag;
    star.x_px = s.x_px;
    star.y_px = s.y_px;
    star.sigma_px = sigma_px;
    star.flux_adu = s.flux;
    star.ra_rad = astrometry.ra_rad;
    star.dec_rad = astrometry.dec_rad;
    star.pm_ra_rad_per_yr = astrometry.pm_ra_rad_per_yr;
    star.pm_dec_rad_per_yr = astrometry.pm_dec_rad_per_yr;
    star.parallax_arcsec = astrometry.parallax_arcsec;
    star.reference_unit = reference;
    out.matched.push_back(star);
  }
  if (observations.size() < 3) {
    out.status = SolveStatus::kNotIdentified;
    out.reason = "identified stars fall outside the sensor model's domain";
    out.identification = std::move(id);
    return out;
  }
  const attitude::AttitudeSolution solution = attitude::solve_wahba(observations);
  for (std::size_t i = 0; i < out.matched.size(); ++i) {
    out.matched[i].residual_arcsec = solution.residual_arcsec[i];
  }
  // A-posteriori variance factor: residuals above the stated noise (a wrong or stale
  // calibration) scale the covariance up to match them, and mark the solution DEGRADED when
  // the RMS ratio exceeds the configured bound.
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
    // The same measured directions against the observed places: base_from_ned directly.
    const astro::Weather weather = conditions.weather.value_or(astro::Weather{});
    const astro::ObservedPlaces places(*conditions.time, *conditions.site, weather, conditions.eop,
                                       "frame conditions");
    std::vector<attitude::VectorObservation> local = observations;
    for (std::size_t i = 0; i < local.size(); ++i) {
      local[i].reference =
          ned_of(places.observe(db_.star_astrometry(id.matches[matched_match[i]].db_star)));
    }
    const attitude::AttitudeSolution level = attitude::solve_wahba(local);
    const double level_dof = 2.0 * static_cast<double>(local.size()) - 3.0;
    const double level_factor = level_dof > 0 ? level.chi_square / level_dof : 1.0;
    out.base_angles = frames::base_angles_of(level.sensor_from_reference.transpose());
    out.base_angles_sigma_rad = base_angles_sigma(
        level.sensor_from_reference, level.covariance_rad2 * std::max(1.0, level_factor));
    out.refraction_applied = weather.pressure_hpa > 0.0;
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
  out.t_attitude_ms = ms_between(t2, Clock::now());
  out.identification = std::move(id);
  return out;
}

}  // namespace startrack::solve
