#pragma once
// The exact ground truth of a simulated frame: the true attitude, the true sensor model and,
// per star, its catalog id, magnitude, the place used, its true detector position and its
// flux. Written next to every simulated image as a JSON sidecar
// (adapters/sim_output/truth_json.hpp).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/astro/site.hpp"
#include "core/astro/time_scales.hpp"
#include "core/attitude/frames.hpp"
#include "core/calib/sensor_model.hpp"

namespace startrack::sim {

// Which place of each star the simulator imaged.
enum class PlaceKind {
  kCatalog,   // ICRS J2000 catalog position (no time given): no proper motion, no aberration
  kApparent,  // geocentric apparent direction in GCRS (ICRS-parallel) axes at the time:
              // proper motion, parallax, light deflection, annual aberration
              // (attitude::ApparentDirections)
  kObserved,  // topocentric observed place at the site (core/astro ObservedPlaces):
              // + diurnal aberration, Earth rotation, polar motion, refraction from the weather
};
const char* to_string(PlaceKind kind);  // "catalog", "apparent", "observed"

struct TruthStar {
  std::uint32_t id = 0;         // catalog id (HIP number, or the catalog's synthetic id)
  double vmag = 0.0;            // V magnitude
  double catalog_ra_rad = 0.0;  // ICRS J2000 catalog position, radians
  double catalog_dec_rad = 0.0;
  // The place used: unit direction in the BASE frame (from which x_px, y_px follow exactly,
  // through the head's mounting and the true model).
  Eigen::Vector3d base_direction = Eigen::Vector3d::Zero();
  // The same place as angles: RA/Dec (ICRS axes; catalog or GCRS apparent) for kCatalog and
  // kApparent; azimuth (N through E) and observed zenith distance for kObserved. Radians.
  double ra_rad = 0.0, dec_rad = 0.0;
  double azimuth_rad = 0.0, zenith_distance_rad = 0.0;
  double x_px = 0.0;  // true detector position (pixel convention, docs/conventions.md)
  double y_px = 0.0;
  double flux_e = 0.0;      // electrons collected in the exposure (before saturation)
  bool on_detector = true;  // centre on the detector (false: only its PSF wing reaches it)
  bool rendered = true;     // false when dropped as a "missing star"
};

// Objects in the image that are not catalog stars.
struct FalseObject {
  std::string kind;                 // "false_star", "planet", "streak"
  double x_px = 0.0, y_px = 0.0;    // position (streak: start)
  double x1_px = 0.0, y1_px = 0.0;  // streak end (= start for point objects)
  double flux_e = 0.0;
};

// A linear TAN WCS of the frame (quick look for FITS viewers): the true mapping linearised at
// the detector centre. CRPIX is 1-based (FITS), CD in degrees per pixel.
struct LinearWcs {
  double crpix1 = 0.0, crpix2 = 0.0;
  double crval1_deg = 0.0, crval2_deg = 0.0;  // ICRS RA, Dec of the reference pixel
  double cd1_1 = 0.0, cd1_2 = 0.0, cd2_1 = 0.0, cd2_2 = 0.0;
};

struct SceneTruth {
  PlaceKind place = PlaceKind::kCatalog;
  Eigen::Matrix3d base_from_icrs = Eigen::Matrix3d::Identity();  // the true attitude
  frames::SkyPointing pointing;  // boresight and roll of base_from_icrs
  // The head's true mounting (SensorDescription::base_from_head): the model images
  // head-frame directions base_from_head^T base_direction.
  Eigen::Matrix3d base_from_head = Eigen::Matrix3d::Identity();
  std::optional<astro::TwoPartJd> utc;  // UTC of the exposure (mid-exposure)
  double dut1_s = 0.0;
  // Site mode only:
  std::optional<astro::Site> site;
  std::optional<astro::Weather> weather;
  std::optional<frames::BaseAngles> base_angles;  // relative to local NED
  double exposure_s = 0.0;
  double sky_e_per_px = 0.0;
  std::uint64_t seed = 0;
  calib::SensorModelType model_type = calib::SensorModelType::kPhysical;
  calib::NominalGeometry model_geometry;
  std::vector<double> model_params;
  std::vector<TruthStar> stars;  // bright to faint
  std::vector<FalseObject> false_objects;
  int cosmic_ray_count = 0;  // hits drawn by the renderer from the frame seed
  LinearWcs wcs;

  calib::SensorModel model() const {
    return calib::SensorModel(model_type, model_geometry, model_params, "scene truth");
  }
};

}  // namespace startrack::sim
