#pragma once
// A sequence of simulated frames along a motion profile: the frame generator behind the
// daemon's `sim` frame source and the fake GigE camera. Pure and thread-free: render() is
// const and deterministic (same inputs and seed, same frame), so any caller may pace, queue
// or parallelise it as it likes (the star source must then be safe to call concurrently:
// the catalog and the synthetic sky are).
//
// Motion profiles (t = seconds since the sequence epoch, at mid-exposure):
//   static   fixed ICRS attitude (boresight ra/dec, roll). Without a site: the stars'
//            geocentric apparent places. With a site: the same inertial attitude seen from
//            the site (observed places, and the base's yaw/pitch/roll to NED in the truth).
//   leading  a leveled, north-aligned base at the site: ned_from_base = identity, boresight
//            at the zenith (the seed paper's leading-building calibration set-up).
//   ship     a ship at sea at the (fixed) site: yaw = heading + heading_rate t
//            + yaw_amplitude sin(2 pi t / yaw_period) + the turns, pitch = pitch_amplitude
//            sin(2 pi t / pitch_period), roll = roll_amplitude sin(2 pi t / roll_period).
//            A turn {start_s, duration_s, heading_change_rad} adds to the heading
//            change (u - sin(2 pi u) / (2 pi)) with u = (t - start) / duration in [0, 1]: a
//            smooth turn whose rate rises and falls as 1 - cos(2 pi u) (peak rate 2 change /
//            duration), 0 before it and the whole change after it.
// Site profiles image the stars' observed places (diurnal aberration, Earth rotation, polar
// motion, refraction from the weather when its pressure > 0; default 0 = vacuum).
//
// The motion WITHIN an exposure is ignored by default (smear_steps = 1): every frame is
// rendered at its mid-exposure attitude, and the truth attitude is exact for the whole frame.
// With smear_steps = n > 1 the exposure is split into n equal parts and each star is rendered
// n times with 1/n of its flux, at the attitude of the middle of each part (a trail sampled at
// n points); the truth stays the mid-exposure attitude and the mid-exposure star positions.
//
// The truth attitude base_from_icrs is the rotation of the base from ICRS (GCRS) axes, in the
// sense the solver reports it: against geocentric apparent star directions, i.e. with annual
// aberration removed (for site profiles it is base_from_ned * ned_from_icrs, the frame
// rotation itself; diurnal aberration and refraction move the stars, not the frame).

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/astro/earth_orientation.hpp"
#include "core/astro/site.hpp"
#include "core/astro/time_scales.hpp"
#include "core/attitude/frames.hpp"
#include "core/image/image.hpp"
#include "core/sim/sensor_description.hpp"
#include "core/sim/sky_scene.hpp"
#include "core/sim/truth.hpp"

namespace startrack::catalog {
class StarCatalog;
}

namespace startrack::sim {

enum class MotionProfile { kStatic, kLeading, kShip };

// One turn of the ship profile (above).
struct ShipTurn {
  double start_s = 0.0;             // seconds since the sequence epoch
  double duration_s = 0.0;          // > 0
  double heading_change_rad = 0.0;  // + = to starboard (heading increases)
};
const char* to_string(MotionProfile profile);  // "static", "leading", "ship"
// Throws InputError naming `text` and `source` when it is none of the names above.
MotionProfile motion_profile_from_string(std::string_view text, std::string_view source);

struct MotionSpec {
  MotionProfile profile = MotionProfile::kStatic;
  // static: ICRS boresight (base -z) and roll (position angle of base +x, N through E).
  double ra_rad = 0.0;
  double dec_rad = 0.0;
  double roll_rad = 0.0;
  // ship: heading of base +x at t = 0 (N through E) and its rate, and the oscillations.
  // A period is only used when its amplitude is not 0 (then it must be > 0).
  double heading_rad = 0.0;
  double heading_rate_rad_per_s = 0.0;
  double roll_amplitude_rad = 0.0;
  double roll_period_s = 10.0;
  double pitch_amplitude_rad = 0.0;
  double pitch_period_s = 8.0;
  double yaw_amplitude_rad = 0.0;
  double yaw_period_s = 60.0;
  std::vector<ShipTurn> turns;  // ship: in any order, may overlap (their changes add)
};

struct SequenceSpec {
  MotionSpec motion;
  std::optional<astro::Site> site;            // required by leading and ship
  astro::Weather weather;                     // refraction; pressure 0 (default) = vacuum
  astro::EarthOrientation earth_orientation;  // DUT1 and polar motion
  std::int64_t epoch_utc_ns = 0;              // t = 0 of the motion, UTC as POSIX nanoseconds
  std::uint64_t seed = 1;  // frame i uses seed + i (noise, missing stars, extras)
  FalseObjectSpec extras;  // false objects per frame (none by default)
  int smear_steps = 1;     // samples of the motion within an exposure, [1, 64] (1 = none)
};

// One rendered frame and its exact truth.
struct SequenceFrame {
  std::uint64_t frame_index = 0;
  image::Image pixels;  // 16-bit (bit depths 12 and 16) or 8-bit pixels (8-bit sensors)
  int bit_depth = 16;
  std::int64_t utc_mid_exposure_ns = 0;
  double exposure_s = 0.0;
  double gain_factor = 1.0;
  Eigen::Matrix3d base_from_icrs = Eigen::Matrix3d::Identity();  // the true attitude
  frames::SkyPointing pointing;                   // frames::sky_pointing_of(base_from_icrs)
  std::optional<frames::BaseAngles> base_angles;  // to local NED, when a site is given
  int stars_rendered = 0;  // catalog stars with their centre on the detector, rendered
  SceneTruth scene;        // everything else: per-star truth, model, site, weather
};

class SkySequence {
 public:
  // `sensor` is the TRUE sensor (its true model images the sky). Throws InputError for an
  // invalid sensor, a site profile without a site, an impossible site or weather, a
  // non-positive period with a non-zero amplitude, or non-finite angles.
  SkySequence(SensorDescription sensor, StarSource stars, SequenceSpec spec);

  // The scene (truth only, no pixels) of frame `frame_index` at mid-exposure
  // `utc_mid_exposure_ns`. exposure_s must be > 0.
  SceneTruth scene(std::uint64_t frame_index, std::int64_t utc_mid_exposure_ns,
                   double exposure_s) const;

  // The frame and its truth. gain_factor > 0 is the analog gain relative to the sensor's:
  // ADU per electron times gain_factor (bias unchanged, in ADU).
  SequenceFrame render(std::uint64_t frame_index, std::int64_t utc_mid_exposure_ns,
                       double exposure_s, double gain_factor = 1.0) const;

  // The base attitude to local NED at mid-exposure (site profiles and static with a site);
  // nullopt without a site.
  std::optional<frames::BaseAngles> base_angles_at(std::int64_t utc_mid_exposure_ns) const;

  const SensorDescription& sensor() const { return sensor_; }
  const SequenceSpec& spec() const { return spec_; }

 private:
  SensorDescription sensor_;
  StarSource stars_;
  SequenceSpec spec_;
};

// A star source on an open catalog (cone queries of core/catalog); the catalog stays open as
// long as the returned function lives.
StarSource catalog_star_source(std::shared_ptr<const catalog::StarCatalog> catalog);
// Opens `path` (throws InputError naming it when missing or invalid) and wraps it.
StarSource catalog_star_source(const std::filesystem::path& path);

}  // namespace startrack::sim
