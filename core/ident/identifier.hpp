#pragma once
// Star identification: lost-in-space (4-star pattern hash + verification) and tracking
// (prediction from a prior attitude + local matching), docs/identification.md.
//
// Input: the extracted stars of one frame (pixel positions, flux; any order) and the detector
// size. Output: which catalog star each matched image star is, the catalog-frame attitude
// sensor_from_icrs (body = R * ICRS J2000 direction; frames in core/attitude/boresight.hpp),
// the fitted focal length, and the false-match probability of the accepted match.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/attitude/wahba.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/ident/pinhole.hpp"

namespace startrack::attitude {
class ApparentDirections;
}

namespace startrack::ident {

struct ImageStar {
  double x_px = 0.0;  // column, (0,0) = centre of the first stored pixel
  double y_px = 0.0;  // row
  double flux = 0.0;  // any unit; only the order matters (brighter = larger)
};

struct IdentifyOptions {
  double fov_estimate_rad = 0.0;  // across the larger detector dimension; 0 = unknown
  double fov_tolerance = 0.05;    // relative, used when the estimate is given
  double match_radius_px = 3.0;   // final star-to-prediction match radius
  double false_match_bound = 1e-9;
  int pattern_image_stars = 12;  // brightest image stars combined into patterns
  int verify_image_stars = 40;   // brightest image stars tested in verification
  double ratio_tolerance = 0.0;  // edge-ratio tolerance; 0 = the database's design value
  int max_candidates = 20000;    // bound on candidate patterns screened per frame
  int max_verifications = 300;   // bound on full verifications per frame (bounded time)
};

struct TrackOptions {
  double search_radius_px = 25.0;  // radius of the first association around predictions
  double match_radius_px = 3.0;
  double false_match_bound = 1e-9;
  int verify_image_stars = 40;
  int min_matches = 5;
};

// How a frame was identified. One name table: to_string() ("lost-in-space", "tracking"), the
// names `startrack solve --json` prints; the DDS names are adapters/dds/enum_names.hpp's.
enum class IdentificationMode { kLostInSpace, kTracking };
const char* to_string(IdentificationMode mode);

struct StarMatch {
  int image_index = 0;        // index into the input star list
  std::uint32_t db_star = 0;  // index into PatternDatabase::stars()
};

struct Identification {
  bool solved = false;
  std::string reason;  // why not, when not solved
  IdentificationMode mode = IdentificationMode::kLostInSpace;
  Eigen::Matrix3d sensor_from_icrs = Eigen::Matrix3d::Identity();  // catalog-frame attitude
  PinholeCamera camera;                                            // with the fitted focal length
  std::vector<StarMatch> matches;
  double false_match_probability = 1.0;
  int patterns_tried = 0;       // image 4-star patterns looked up
  int candidates_verified = 0;  // database patterns screened (shape, FOV, other stars)
  int full_verifications = 0;   // candidates that reached the full verification
  // Of the accepted match: catalog stars looked up among the faint detections, and found.
  int faint_predicted = 0;
  int faint_matched = 0;
};

// Lost-in-space. Never throws for star lists that are empty, tiny or garbage: returns
// solved = false with a reason. Throws InputError for a non-positive detector size.
// `faint`: detections too faint to be pattern or tested stars (below the point-source SNR
// cut), used only as evidence: the catalog stars a candidate attitude predicts that the
// bright verification did not match are looked up among them, and the chance of what is
// found, from their density and the match radius, joins the false-match probability
// (docs/identification.md, "Faint verification"). Never matched stars: the attitude and
// `matches` come from `stars` alone. Empty = the bright test alone.
Identification identify_lost_in_space(const PatternDatabase& db, std::span<const ImageStar> stars,
                                      int width_px, int height_px,
                                      const IdentifyOptions& options = {},
                                      std::span<const ImageStar> faint = {});

// Tracking from a predicted attitude (catalog frame) and a known camera. solved = false when
// too few stars match the prediction; the caller then falls back to lost-in-space. `faint`
// as for lost-in-space.
Identification track(const PatternDatabase& db, std::span<const ImageStar> stars,
                     const PinholeCamera& camera, const Eigen::Matrix3d& predicted_sensor_from_icrs,
                     const TrackOptions& options = {}, std::span<const ImageStar> faint = {});

// The attitude dt_s later for a constant body rate (rad/s, sensor frame):
// R(t + dt) = exp(-[omega dt x]) R(t).
Eigen::Matrix3d propagate_attitude(const Eigen::Matrix3d& sensor_from_icrs,
                                   const Eigen::Vector3d& body_rate_rad_s, double dt_s);

// The weighted attitude of an identification: body directions through the identification's
// camera, sigma = centroid_sigma_px / focal (rad); reference directions = the catalog
// J2000 directions, or their apparent GCRS directions when `apparent` is given (the true
// attitude, core/attitude/apparent_directions.hpp).
attitude::AttitudeSolution solve_identified_attitude(const PatternDatabase& db,
                                                     std::span<const ImageStar> stars,
                                                     const Identification& identification,
                                                     double centroid_sigma_px,
                                                     const attitude::ApparentDirections* apparent);

}  // namespace startrack::ident
