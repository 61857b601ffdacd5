#pragma once
// The sky simulator: which stars fall where on the detector, exactly, for a pointing; and the
// frame rendered from it with the detector renderer (core/sim/detector.hpp).
//
//   compute_scene(sensor, spec, stars)  -> SceneTruth (positions, fluxes, false objects)
//   render_scene(sensor, truth)         -> image::Image raw frame (8 or 16 bit)
//
// Deterministic: the same inputs and seed give the same truth and the same frame.

#include <cstdint>
#include <functional>
#include <optional>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "core/astro/earth_orientation.hpp"
#include "core/astro/places.hpp"
#include "core/astro/site.hpp"
#include "core/astro/time_scales.hpp"
#include "core/attitude/frames.hpp"
#include "core/image/image.hpp"
#include "core/sim/sensor_description.hpp"
#include "core/sim/truth.hpp"

namespace startrack::sim {

// A catalog star as the simulator needs it.
struct SkyStar {
  std::uint32_t id = 0;
  double vmag = 0.0;
  astro::CatalogAstrometry astrometry;  // ERFA conventions (core/astro/places.hpp)
};

// The star source: every star with V <= mag_limit within radius_rad of the ICRS J2000 unit
// vector centre_icrs (more is fine; the simulator filters). The CLI wraps StarCatalog::cone;
// tests pass a synthetic list.
using StarSource = std::function<std::vector<SkyStar>(const Eigen::Vector3d& centre_icrs,
                                                      double radius_rad, double mag_limit)>;

// Pointing by an ICRS attitude. With a time, the stars' apparent places (aberration) are
// imaged; without, their catalog positions.
struct IcrsPointing {
  frames::SkyPointing sky;
  std::optional<astro::TwoPartJd> utc;
  double dut1_s = 0.0;
};

// Pointing by a site, a time and the base attitude relative to local NED: the stars' observed
// places (refraction from the weather; pressure 0 = none).
struct SitePointing {
  astro::Site site;
  astro::TwoPartJd utc;
  double dut1_s = 0.0;
  astro::Weather weather;
  astro::EarthOrientation polar_motion;
  frames::BaseAngles base;  // (0, 0, 0) = leveled, north-aligned: boresight at the zenith
};

struct FalseObjectSpec {
  int false_stars = 0;            // star-like spots at random positions (V in [lim-4, lim-0.5])
  bool planet = false;            // one planet-bright spot (V = -2, saturated)
  int streaks = 0;                // satellite streaks, 100-400 px long
  int cosmic_rays = 0;            // cosmic-ray hits
  double missing_fraction = 0.0;  // probability that a star is not rendered, [0, 1]
};

struct SceneSpec {
  std::variant<IcrsPointing, SitePointing> pointing;
  std::optional<double> exposure_s;  // default: the sensor's
  FalseObjectSpec extras;
  std::uint64_t seed = 1;
};

// Computes the truth of one frame. Throws InputError on bad input (missing fraction outside
// [0, 1], negative counts, invalid sensor).
SceneTruth compute_scene(const SensorDescription& sensor, const SceneSpec& spec,
                         const StarSource& stars);

// The point sources (stars and false point objects) and exposure of `truth`, for the
// detector renderer.
std::vector<PointSource> point_sources(const SceneTruth& truth);
ExposureSpec exposure_spec(const SceneTruth& truth);

// The true attitude of the CAMERA frame (x along pixel +x, y along pixel +y, z the optical
// axis: the sensor frame of core/attitude/boresight.hpp) in ICRS: the base attitude, the
// nominal mounting and, for the physical model, its installation rotation (rx, ry, rz). The
// optical axis images at the principal point (cx_px, cy_px). For affine6 and poly14 (no
// rotation parameters) it is the nominal mounting alone. Compare an attitude solved with a
// pinhole model (no distortion) against this, not against base_from_icrs.
Eigen::Matrix3d camera_from_icrs(const SceneTruth& truth);

// Renders the frame of `truth`: 8- or 16-bit pixels according to sensor.detector.bit_depth.
image::Image render_scene(const SensorDescription& sensor, const SceneTruth& truth);

}  // namespace startrack::sim
