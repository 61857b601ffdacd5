#include "core/sim/sky_sequence.hpp"

#include <cmath>
#include <utility>
#include <vector>

#include "core/astro/posix_time.hpp"
#include "core/catalog/star_catalog.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::sim {
namespace {

void check_finite(double value, std::string_view what) {
  if (!std::isfinite(value)) throw_bad_value(what, value, "sky sequence", "must be finite");
}

void check_oscillation(double amplitude_rad, double period_s, std::string_view what) {
  check_finite(amplitude_rad, what);
  if (amplitude_rad != 0.0 && !(period_s > 0.0 && std::isfinite(period_s))) {
    throw_bad_value(std::string(what) + " period (s)", period_s, "sky sequence",
                    "must be > 0 when the amplitude is not 0");
  }
}

double oscillation(double amplitude_rad, double period_s, double t_s) {
  return amplitude_rad == 0.0 ? 0.0 : amplitude_rad * std::sin(kTwoPi * t_s / period_s);
}

// The heading change of the turns at t_s (the header's raised-cosine turn).
double turns_heading_rad(const std::vector<ShipTurn>& turns, double t_s) {
  double change = 0.0;
  for (const ShipTurn& turn : turns) {
    const double u = (t_s - turn.start_s) / turn.duration_s;
    if (u <= 0.0) continue;
    change += u >= 1.0 ? turn.heading_change_rad
                       : turn.heading_change_rad * (u - std::sin(kTwoPi * u) / kTwoPi);
  }
  return change;
}

}  // namespace

const char* to_string(MotionProfile profile) {
  switch (profile) {
    case MotionProfile::kStatic:
      return "static";
    case MotionProfile::kLeading:
      return "leading";
    case MotionProfile::kShip:
      break;
  }
  return "ship";
}

MotionProfile motion_profile_from_string(std::string_view text, std::string_view source) {
  for (const MotionProfile p :
       {MotionProfile::kStatic, MotionProfile::kLeading, MotionProfile::kShip}) {
    if (text == to_string(p)) return p;
  }
  throw_bad_value("motion profile", "'" + std::string(text) + "'", source,
                  "is not one of static, leading, ship");
}

SkySequence::SkySequence(SensorDescription sensor, StarSource stars, SequenceSpec spec)
    : sensor_(std::move(sensor)), stars_(std::move(stars)), spec_(std::move(spec)) {
  sensor_.validate(sensor_.name.empty() ? "sensor description" : sensor_.name);
  if (!stars_) throw InputError("sky sequence: no star source given");
  const MotionSpec& m = spec_.motion;
  check_finite(m.ra_rad, "boresight right ascension (rad)");
  check_finite(m.dec_rad, "boresight declination (rad)");
  check_finite(m.roll_rad, "roll (rad)");
  if (std::abs(m.dec_rad) > kPi / 2.0) {
    throw_bad_value("boresight declination (rad)", m.dec_rad, "sky sequence",
                    "is outside [-pi/2, pi/2]");
  }
  check_finite(m.heading_rad, "heading (rad)");
  check_finite(m.heading_rate_rad_per_s, "heading rate (rad/s)");
  check_oscillation(m.roll_amplitude_rad, m.roll_period_s, "roll oscillation");
  check_oscillation(m.pitch_amplitude_rad, m.pitch_period_s, "pitch oscillation");
  check_oscillation(m.yaw_amplitude_rad, m.yaw_period_s, "yaw oscillation");
  for (const ShipTurn& turn : m.turns) {
    check_finite(turn.start_s, "turn start (s)");
    check_finite(turn.heading_change_rad, "turn heading change (rad)");
    if (!(turn.duration_s > 0.0 && std::isfinite(turn.duration_s))) {
      throw_bad_value("turn duration (s)", turn.duration_s, "sky sequence", "must be > 0");
    }
  }
  if (m.profile != MotionProfile::kStatic && !spec_.site) {
    throw InputError(std::string("sky sequence: the ") + to_string(m.profile) +
                     " motion profile needs a site");
  }
  if (spec_.site) astro::validate_site(*spec_.site, "sky sequence site");
  astro::validate_weather(spec_.weather, "sky sequence weather");
  if (spec_.smear_steps < 1 || spec_.smear_steps > 64) {
    throw_bad_value("smear steps", spec_.smear_steps, "sky sequence", "must be in [1, 64]");
  }
  if (!(std::abs(spec_.earth_orientation.dut1_s) <= astro::kMaxAbsDut1_s)) {
    throw_bad_value("DUT1 (s)", spec_.earth_orientation.dut1_s, "sky sequence",
                    "is outside [-0.9, 0.9] s");
  }
}

std::optional<frames::BaseAngles> SkySequence::base_angles_at(
    std::int64_t utc_mid_exposure_ns) const {
  if (!spec_.site) return std::nullopt;
  const MotionSpec& m = spec_.motion;
  switch (m.profile) {
    case MotionProfile::kLeading:
      return frames::BaseAngles{};
    case MotionProfile::kShip: {
      const double t_s = static_cast<double>(utc_mid_exposure_ns - spec_.epoch_utc_ns) * 1e-9;
      double yaw = m.heading_rad + m.heading_rate_rad_per_s * t_s +
                   oscillation(m.yaw_amplitude_rad, m.yaw_period_s, t_s) +
                   turns_heading_rad(m.turns, t_s);
      yaw = std::fmod(yaw, kTwoPi);
      if (yaw < 0.0) yaw += kTwoPi;
      return frames::BaseAngles{yaw, oscillation(m.pitch_amplitude_rad, m.pitch_period_s, t_s),
                                oscillation(m.roll_amplitude_rad, m.roll_period_s, t_s)};
    }
    case MotionProfile::kStatic:
      break;
  }
  // A fixed inertial attitude seen from the site: its angles to the NED frame of the instant.
  const auto scales = astro::time_scales_from_utc(astro::utc_from_posix_ns(utc_mid_exposure_ns),
                                                  spec_.earth_orientation.dut1_s, "DUT1");
  const Eigen::Matrix3d ned_from_icrs =
      frames::ned_from_icrs(scales, *spec_.site, spec_.earth_orientation);
  const Eigen::Matrix3d base_from_icrs =
      frames::base_from_icrs_of({m.ra_rad, m.dec_rad, m.roll_rad});
  return frames::base_angles_of(ned_from_icrs * base_from_icrs.transpose());
}

SceneTruth SkySequence::scene(std::uint64_t frame_index, std::int64_t utc_mid_exposure_ns,
                              double exposure_s) const {
  if (!(exposure_s > 0.0) || !std::isfinite(exposure_s)) {
    throw_bad_value("exposure (s)", exposure_s, "sky sequence", "must be > 0");
  }
  SceneSpec scene_spec;
  scene_spec.exposure_s = exposure_s;
  scene_spec.extras = spec_.extras;
  scene_spec.seed = spec_.seed + frame_index;
  const astro::TwoPartJd utc = astro::utc_from_posix_ns(utc_mid_exposure_ns);
  if (spec_.site) {
    SitePointing p;
    p.site = *spec_.site;
    p.utc = utc;
    p.dut1_s = spec_.earth_orientation.dut1_s;
    p.weather = spec_.weather;
    p.polar_motion = spec_.earth_orientation;
    p.base = *base_angles_at(utc_mid_exposure_ns);
    scene_spec.pointing = p;
  } else {
    IcrsPointing p;
    p.sky = {spec_.motion.ra_rad, spec_.motion.dec_rad, spec_.motion.roll_rad};
    p.utc = utc;
    p.dut1_s = spec_.earth_orientation.dut1_s;
    scene_spec.pointing = p;
  }
  SceneTruth truth = compute_scene(sensor_, scene_spec, stars_);
  if (spec_.site && spec_.motion.profile == MotionProfile::kStatic) {
    // The yaw/pitch/roll round trip leaves ~1e-16 rad; keep the attitude exactly as asked.
    truth.base_from_icrs = frames::base_from_icrs_of(
        {spec_.motion.ra_rad, spec_.motion.dec_rad, spec_.motion.roll_rad});
    truth.pointing = frames::sky_pointing_of(truth.base_from_icrs);
  }
  return truth;
}

SequenceFrame SkySequence::render(std::uint64_t frame_index, std::int64_t utc_mid_exposure_ns,
                                  double exposure_s, double gain_factor) const {
  if (!(gain_factor > 0.0) || !std::isfinite(gain_factor)) {
    throw_bad_value("gain factor", gain_factor, "sky sequence", "must be > 0");
  }
  SequenceFrame frame;
  frame.frame_index = frame_index;
  frame.utc_mid_exposure_ns = utc_mid_exposure_ns;
  frame.exposure_s = exposure_s;
  frame.gain_factor = gain_factor;
  frame.scene = scene(frame_index, utc_mid_exposure_ns, exposure_s);
  frame.base_from_icrs = frame.scene.base_from_icrs;
  frame.pointing = frame.scene.pointing;
  frame.base_angles = frame.scene.base_angles;
  for (const TruthStar& t : frame.scene.stars) {
    frame.stars_rendered += (t.on_detector && t.rendered) ? 1 : 0;
  }
  DetectorSpec detector = sensor_.detector;
  detector.gain_e_per_adu /= gain_factor;
  std::vector<PointSource> sources;
  if (spec_.smear_steps == 1) {
    sources = point_sources(frame.scene);
  } else {
    // The stars along their trail: n sub-exposure scenes with 1/n of the flux each. False
    // objects (random per frame) are taken from the mid-exposure scene, unsmeared.
    const int n = spec_.smear_steps;
    for (int k = 0; k < n; ++k) {
      const double offset_s = ((k + 0.5) / n - 0.5) * exposure_s;
      const std::int64_t t_ns =
          utc_mid_exposure_ns + static_cast<std::int64_t>(std::llround(offset_s * 1e9));
      SceneTruth part = scene(frame_index, t_ns, exposure_s);
      part.false_objects.clear();
      for (PointSource p : point_sources(part)) {
        p.flux_e /= n;
        sources.push_back(p);
      }
    }
    SceneTruth extras_only = frame.scene;
    extras_only.stars.clear();
    for (const PointSource& p : point_sources(extras_only)) sources.push_back(p);
  }
  frame.pixels = render_frame(detector, sources, exposure_spec(frame.scene));
  frame.bit_depth = detector.bit_depth;
  return frame;
}

StarSource catalog_star_source(std::shared_ptr<const catalog::StarCatalog> catalog) {
  if (!catalog) throw InputError("catalog star source: no catalog given");
  return [catalog](const Eigen::Vector3d& centre, double radius_rad, double mag_limit) {
    std::vector<std::uint32_t> indices;
    catalog->cone(centre, radius_rad, mag_limit, indices);
    std::vector<SkyStar> stars;
    stars.reserve(indices.size());
    for (const std::uint32_t i : indices) {
      const catalog::CatalogStar& s = (*catalog)[i];
      stars.push_back({s.id, static_cast<double>(s.vmag), catalog::to_astrometry(s)});
    }
    return stars;
  };
}

StarSource catalog_star_source(const std::filesystem::path& path) {
  return catalog_star_source(
      std::make_shared<const catalog::StarCatalog>(catalog::StarCatalog::open(path)));
}

}  // namespace startrack::sim
