#include "core/sim/sky_scene.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "core/astro/gnomonic.hpp"
#include "core/attitude/apparent_directions.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::sim {
namespace {

// SplitMix64 step: decorrelates the renderer's seed from the scene's.
std::uint64_t mix_seed(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

double flux_e_of(const SensorDescription& sensor, double vmag, double exposure_s) {
  return sensor.optics.zero_point_e_per_s * std::pow(10.0, -0.4 * vmag) * exposure_s;
}

void check_extras(const FalseObjectSpec& extras) {
  if (extras.false_stars < 0)
    throw_bad_value("false star count", extras.false_stars, "", "must be >= 0");
  if (extras.streaks < 0) throw_bad_value("streak count", extras.streaks, "", "must be >= 0");
  if (extras.cosmic_rays < 0) {
    throw_bad_value("cosmic-ray count", extras.cosmic_rays, "", "must be >= 0");
  }
  if (!(extras.missing_fraction >= 0.0 && extras.missing_fraction <= 1.0)) {
    throw_bad_value("missing-star fraction", extras.missing_fraction, "", "must be in [0, 1]");
  }
}

// Largest angle between the boresight (base -z) and a detector corner, radians.
double half_diagonal_rad(const calib::SensorModel& model) {
  const auto& g = model.geometry();
  const double x1 = g.width_px - 0.5, y1 = g.height_px - 0.5;
  double largest = 0.0;
  for (const calib::PixelPoint corner : {calib::PixelPoint{-0.5, -0.5}, calib::PixelPoint{x1, -0.5},
                                         calib::PixelPoint{-0.5, y1}, calib::PixelPoint{x1, y1}}) {
    const auto d = model.pixel_to_base_direction(corner);
    if (!d) throw InputError("the true sensor model does not map detector corners to the sky");
    largest = std::max(largest, frames::angle_between_rad(*d, Eigen::Vector3d(0.0, 0.0, -1.0)));
  }
  return largest;
}

// The WCS of the head whose attitude is head_from_icrs (the model maps pixels into the head).
LinearWcs linear_wcs(const calib::SensorModel& model, const Eigen::Matrix3d& head_from_icrs) {
  const auto& g = model.geometry();
  const double cx = g.centre_x_px(), cy = g.centre_y_px();
  const auto icrs_of = [&](double x, double y) {
    const auto d = model.pixel_to_base_direction({x, y});
    if (!d) throw InputError("the true sensor model does not map the detector centre to the sky");
    return astro::ra_dec_of(head_from_icrs.transpose() * *d);
  };
  const astro::RaDec centre = icrs_of(cx, cy);
  const auto standard = [&](double x, double y) {
    return astro::gnomonic_project(icrs_of(x, y), centre).value();
  };
  const auto xp = standard(cx + 1.0, cy), xm = standard(cx - 1.0, cy);
  const auto yp = standard(cx, cy + 1.0), ym = standard(cx, cy - 1.0);
  LinearWcs wcs;
  wcs.crpix1 = cx + 1.0;  // FITS pixel coordinates are 1-based
  wcs.crpix2 = cy + 1.0;
  wcs.crval1_deg = rad_to_deg(centre.ra_rad);
  wcs.crval2_deg = rad_to_deg(centre.dec_rad);
  wcs.cd1_1 = rad_to_deg(0.5 * (xp.xi - xm.xi));
  wcs.cd2_1 = rad_to_deg(0.5 * (xp.eta - xm.eta));
  wcs.cd1_2 = rad_to_deg(0.5 * (yp.xi - ym.xi));
  wcs.cd2_2 = rad_to_deg(0.5 * (yp.eta - ym.eta));
  return wcs;
}

}  // namespace

const char* to_string(PlaceKind kind) {
  switch (kind) {
    case PlaceKind::kCatalog:
      return "catalog";
    case PlaceKind::kApparent:
      return "apparent";
    case PlaceKind::kObserved:
      break;
  }
  return "observed";
}

SceneTruth compute_scene(const SensorDescription& sensor, const SceneSpec& spec,
                         const StarSource& stars) {
  sensor.validate(sensor.name.empty() ? "sensor description" : sensor.name);
  check_extras(spec.extras);
  const calib::SensorModel model = sensor.true_model();

  SceneTruth truth;
  truth.seed = spec.seed;
  truth.model_type = model.type();
  truth.model_geometry = model.geometry();
  truth.model_params.assign(model.params().begin(), model.params().end());
  truth.base_from_head = sensor.base_from_head;
  const Eigen::Matrix3d head_from_base = sensor.base_from_head.transpose();
  truth.exposure_s = spec.exposure_s.value_or(sensor.exposure_s);
  if (!(truth.exposure_s > 0.0) || !std::isfinite(truth.exposure_s)) {
    throw_bad_value("exposure", truth.exposure_s, "", "must be positive (seconds)");
  }

  // The attitude and the place of each star, as a base-frame direction.
  std::function<Eigen::Vector3d(const SkyStar&, TruthStar&)> place_in_base;
  std::optional<attitude::ApparentDirections> apparent;
  std::optional<astro::ObservedPlaces> observed;
  Eigen::Matrix3d base_from_ned = Eigen::Matrix3d::Identity();
  double refraction_margin_rad = 0.0;
  if (const auto* icrs = std::get_if<IcrsPointing>(&spec.pointing)) {
    truth.base_from_icrs = frames::base_from_icrs_of(icrs->sky);
    truth.utc = icrs->utc;
    truth.dut1_s = icrs->dut1_s;
    if (icrs->utc) {
      truth.place = PlaceKind::kApparent;
      apparent.emplace(astro::time_scales_from_utc(*icrs->utc, icrs->dut1_s, "DUT1"));
      place_in_base = [&](const SkyStar& s, TruthStar& t) {
        const Eigen::Vector3d d = apparent->apparent(s.astrometry);
        const astro::RaDec rd = astro::ra_dec_of(d);
        t.ra_rad = rd.ra_rad;
        t.dec_rad = rd.dec_rad;
        return Eigen::Vector3d(truth.base_from_icrs * d);
      };
    } else {
      truth.place = PlaceKind::kCatalog;
      place_in_base = [&](const SkyStar& s, TruthStar& t) {
        t.ra_rad = s.astrometry.ra_rad;
        t.dec_rad = s.astrometry.dec_rad;
        const astro::RaDec rd{s.astrometry.ra_rad, s.astrometry.dec_rad};
        return Eigen::Vector3d(truth.base_from_icrs * astro::unit_vector(rd));
      };
    }
  } else {
    const auto& site = std::get<SitePointing>(spec.pointing);
    astro::validate_weather(site.weather, "weather");
    const auto scales = astro::time_scales_from_utc(site.utc, site.dut1_s, "DUT1");
    truth.place = PlaceKind::kObserved;
    truth.utc = site.utc;
    truth.dut1_s = site.dut1_s;
    truth.site = site.site;
    truth.weather = site.weather;
    truth.base_angles = site.base;
    observed.emplace(scales, site.site, site.weather, site.polar_motion);
    base_from_ned = frames::ned_from_base_of(site.base).transpose();
    truth.base_from_icrs =
        base_from_ned * frames::ned_from_icrs(scales, site.site, site.polar_motion);
    place_in_base = [&](const SkyStar& s, TruthStar& t) {
      const astro::ObservedPlace place = observed->observe(s.astrometry);
      t.azimuth_rad = place.azimuth_rad;
      t.zenith_distance_rad = place.zenith_distance_rad;
      return Eigen::Vector3d(base_from_ned * frames::ned_from_enu(astro::east_north_up(place)));
    };
    // Refraction lifts stars towards the zenith by up to ~60" tan z (35' at the horizon).
    refraction_margin_rad = site.weather.pressure_hpa > 0.0 ? deg_to_rad(0.6) : 0.0;
  }
  truth.pointing = frames::sky_pointing_of(truth.base_from_icrs);

  // Candidate stars: a cone about the boresight covering the detector, its PSF margin,
  // aberration (20.5") and refraction.
  const DetectorSpec& det = sensor.detector;
  const double margin_px =
      6.0 * std::max(det.psf_sigma_px, det.psf_halo_fraction > 0.0 ? det.psf_halo_sigma_px : 0.0);
  const double radius_rad = half_diagonal_rad(model) * 1.02 +
                            arcsec_to_rad(margin_px * sensor.plate_scale_arcsec_per_px()) +
                            deg_to_rad(0.1) + refraction_margin_rad;
  const Eigen::Vector3d centre_icrs =
      truth.base_from_icrs.transpose() * sensor.base_from_head * Eigen::Vector3d(0, 0, -1);
  const std::vector<SkyStar> candidates =
      stars(centre_icrs, radius_rad, sensor.optics.magnitude_limit);

  const double x_lo = -0.5 - margin_px, x_hi = det.width_px - 0.5 + margin_px;
  const double y_lo = -0.5 - margin_px, y_hi = det.height_px - 0.5 + margin_px;
  for (const SkyStar& s : candidates) {
    if (s.vmag > sensor.optics.magnitude_limit) continue;
    TruthStar t;
    t.id = s.id;
    t.vmag = s.vmag;
    t.catalog_ra_rad = s.astrometry.ra_rad;
    t.catalog_dec_rad = s.astrometry.dec_rad;
    t.base_direction = place_in_base(s, t);
    const auto pixel = model.base_direction_to_pixel(head_from_base * t.base_direction);
    if (!pixel) continue;
    if (pixel->x_px < x_lo || pixel->x_px >= x_hi || pixel->y_px < y_lo || pixel->y_px >= y_hi) {
      continue;
    }
    t.x_px = pixel->x_px;
    t.y_px = pixel->y_px;
    t.on_detector = model.on_detector(*pixel);
    t.flux_e = flux_e_of(sensor, s.vmag, truth.exposure_s);
    truth.stars.push_back(t);
  }
  std::sort(truth.stars.begin(), truth.stars.end(), [](const TruthStar& a, const TruthStar& b) {
    return a.vmag != b.vmag ? a.vmag < b.vmag : a.id < b.id;
  });

  // Randomness, in a fixed order: missing stars, false stars, planet, streaks.
  std::mt19937_64 rng(spec.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (TruthStar& t : truth.stars) {
    const double u = unit(rng);
    t.rendered = !(u < spec.extras.missing_fraction);
  }
  const auto random_x = [&] { return -0.5 + det.width_px * unit(rng); };
  const auto random_y = [&] { return -0.5 + det.height_px * unit(rng); };
  const double lim = sensor.optics.magnitude_limit;
  for (int i = 0; i < spec.extras.false_stars; ++i) {
    FalseObject f;
    f.kind = "false_star";
    f.x_px = f.x1_px = random_x();
    f.y_px = f.y1_px = random_y();
    f.flux_e = flux_e_of(sensor, lim - 4.0 + 3.5 * unit(rng), truth.exposure_s);
    truth.false_objects.push_back(f);
  }
  if (spec.extras.planet) {
    FalseObject f;
    f.kind = "planet";
    f.x_px = f.x1_px = random_x();
    f.y_px = f.y1_px = random_y();
    f.flux_e = flux_e_of(sensor, -2.0, truth.exposure_s);
    truth.false_objects.push_back(f);
  }
  for (int i = 0; i < spec.extras.streaks; ++i) {
    FalseObject f;
    f.kind = "streak";
    f.x_px = random_x();
    f.y_px = random_y();
    const double angle = kTwoPi * unit(rng);
    const double length_px = 100.0 + 300.0 * unit(rng);
    f.x1_px = f.x_px + length_px * std::cos(angle);
    f.y1_px = f.y_px + length_px * std::sin(angle);
    f.flux_e = flux_e_of(sensor, 3.0 + 3.0 * unit(rng), truth.exposure_s);
    truth.false_objects.push_back(f);
  }
  truth.cosmic_ray_count = spec.extras.cosmic_rays;

  // Sky background: surface brightness times the pixel's solid angle (nominal scale).
  const double pixel_arcsec = sensor.plate_scale_arcsec_per_px();
  truth.sky_e_per_px =
      flux_e_of(sensor, sensor.sky_mag_per_arcsec2, truth.exposure_s) * pixel_arcsec * pixel_arcsec;
  truth.wcs = linear_wcs(model, head_from_base * truth.base_from_icrs);
  return truth;
}

std::vector<PointSource> point_sources(const SceneTruth& truth) {
  std::vector<PointSource> sources;
  sources.reserve(truth.stars.size() + truth.false_objects.size());
  for (const TruthStar& t : truth.stars) {
    if (t.rendered) sources.push_back({t.x_px, t.y_px, t.flux_e});
  }
  for (const FalseObject& f : truth.false_objects) {
    if (f.kind != "streak") sources.push_back({f.x_px, f.y_px, f.flux_e});
  }
  return sources;
}

ExposureSpec exposure_spec(const SceneTruth& truth) {
  ExposureSpec e;
  e.exposure_s = truth.exposure_s;
  e.sky_e_per_px = truth.sky_e_per_px;
  for (const FalseObject& f : truth.false_objects) {
    if (f.kind == "streak") e.streaks.push_back({f.x_px, f.y_px, f.x1_px, f.y1_px, f.flux_e});
  }
  e.cosmic_ray_count = truth.cosmic_ray_count;
  e.seed = mix_seed(truth.seed);
  return e;
}

Eigen::Matrix3d camera_from_icrs(const SceneTruth& truth) {
  // The detector's nominal axes in the head frame, then the head on the base.
  const Eigen::Matrix3d nominal_from_base =
      frames::nominal_base_from_detector().transpose() * truth.base_from_head.transpose();
  Eigen::Matrix3d camera_from_nominal = Eigen::Matrix3d::Identity();
  if (truth.model_type == calib::SensorModelType::kPhysical && truth.model_params.size() == 12) {
    const Eigen::Vector3d r(truth.model_params[9], truth.model_params[10], truth.model_params[11]);
    // v_nominal = R(r) v_camera (sensor_models.hpp), so camera_from_nominal = R(r)^T.
    if (r.norm() > 0.0) {
      camera_from_nominal =
          Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix().transpose();
    }
  }
  return camera_from_nominal * nominal_from_base * truth.base_from_icrs;
}

image::Image render_scene(const SensorDescription& sensor, const SceneTruth& truth) {
  const std::vector<PointSource> sources = point_sources(truth);
  return render_frame(sensor.detector, sources, exposure_spec(truth));
}

}  // namespace startrack::sim
