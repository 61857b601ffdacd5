#pragma once
// One frame in, one attitude out: star extraction, point-source selection, identification
// (every attempt: tracking from the prior, else lost-in-space confirmed through the sensor
// model's focal length, else the compact second attempt of ident::identify_point_sources)
// and the attitude of the BASE. The same code serves `startrack solve`, the daemon's workers
// (through core/solve/solve_session.hpp) and the calibration manager (which consumes the
// matched stars). Pure: no threads, no I/O.
//
// Two ways to map pixels to directions:
// - calibrated (a calib::SensorModel): the model maps pixels to HEAD-frame directions
//   (its "base" directions, with the nominal detector mounting and the small installation
//   error inside the model), turned into the base frame by SolverOptions::base_from_head
//   (the head's mounting, identity = nominal), so the attitude solved here is base_from_icrs.
//   Identification runs on pixel positions corrected through the model to an ideal pinhole with the
//   model's nominal geometry, so a distorted (but modelled) lens identifies as well as a perfect
//   one.
// - uncalibrated (no model: `startrack solve` without --calibration): identification on the
//   measured pixels, directions through the pinhole camera the identification fitted (focal
//   length from the matched pattern, principal point at the centre), turned into the base
//   head frame by the nominal detector mounting (frames::nominal_base_from_detector), then
//   into the base frame by base_from_head.
//
// Reference directions: with the time known, the stars' geocentric apparent directions (the
// true attitude, aberration removed); without it, the catalog (J2000 astrometric) ones.
// Yaw/pitch/roll to local level (time and site known) come from a second Wahba solution
// against the stars' OBSERVED places at the site (diurnal aberration, polar motion and, with
// the weather, refraction), the frame the leading calibration fits the installation in: off
// the zenith, refraction (33" at 30 deg zenith distance) would otherwise tilt the base.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/astro/earth_orientation.hpp"
#include "core/astro/site.hpp"
#include "core/astro/time_scales.hpp"
#include "core/attitude/base_attitude_series.hpp"
#include "core/attitude/frames.hpp"
#include "core/attitude/wahba.hpp"
#include "core/calib/sensor_model.hpp"
#include "core/ident/identifier.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/ident/point_sources.hpp"
#include "core/image/extract.hpp"
#include "core/image/image_view.hpp"

namespace startrack::solve {

struct SolverOptions {
  image::ExtractOptions extract;     // bit_depth is taken from the frame
  ident::PointSourceOptions points;  // which detections count as stars
  ident::IdentifyOptions identify;   // lost-in-space (fov_estimate_rad 0 = the model's)
  ident::TrackOptions track;
  bool tracking = true;            // try tracking from `previous` first
  double centroid_sigma_px = 0.0;  // per axis; 0 = the extractor's median estimate
  double min_centroid_sigma_px = 0.05;
  // DEGRADED when the residuals exceed the stated noise by this factor (RMS ratio), e.g. a
  // stale or wrong calibration. The covariance is then scaled up to match the residuals.
  double degraded_residual_ratio = 3.0;
  // The head's mounting on the base (core/attitude/mounting.hpp): the model (or, without
  // one, the nominal detector mounting) gives HEAD directions, turned into the base frame
  // by it, so base_from_icrs = base_from_head * head_from_icrs. Identity = the nominal
  // mounting (boresight at the base's zenith). Checked to be a rotation by whoever sets it
  // (frames::base_from_head_of, frames::checked_rotation, config::read_mounting).
  Eigen::Matrix3d base_from_head = Eigen::Matrix3d::Identity();
};

enum class SolveStatus { kValid, kNoStars, kNotIdentified, kDegraded };
const char* to_string(SolveStatus status);  // "valid", "no_stars", "not_identified", "degraded"

// How the frame was identified: "lost-in-space" or "tracking" (ident::to_string).
using SolveMode = ident::IdentificationMode;

// What is known about the frame besides its pixels (computed once per frame:
// core/solve/frame_conditions.hpp).
struct FrameConditions {
  std::optional<astro::TimeScales> time;  // mid-exposure
  std::optional<astro::Site> site;        // gives yaw/pitch/roll to local level
  astro::EarthOrientation eop;            // polar motion (zero by default)
  // Refraction for yaw/pitch/roll; nullopt or pressure 0 = none (vacuum).
  std::optional<astro::Weather> weather;
  // Why `site` is missing when one was expected (e.g. a stale ship's position), for the
  // attitude's reason; empty otherwise. The solver does not read it.
  std::string site_missing_reason;
  // The base's attitude relative to NED at mid-exposure from an external source (an INS),
  // interpolated by attitude::BaseAttitudeSeries (ned_from_base, covariance of dtheta in the
  // base frame, rate, source); nullopt when none is configured or the samples could not give
  // one, then `base_reference_missing_reason` says why (empty when no source is configured).
  // Filled by the daemon; the solver does not read it yet.
  std::optional<attitude::BaseReference> base_reference;
  std::string base_reference_missing_reason;
};

// What tracking needs of an earlier frame: the camera and the catalog-frame attitude its
// identification found (ident's own frame: ideal pinhole, sensor axes). Nothing else.
struct TrackingPrior {
  ident::PinholeCamera camera;
  Eigen::Matrix3d sensor_from_icrs = Eigen::Matrix3d::Identity();
};

// One identified star of a solved frame.
struct SolvedStar {
  std::uint32_t catalog_id = 0;  // HIP number or the catalog's own id
  double vmag = 0.0;
  double x_px = 0.0;  // measured centroid (pixel convention of core/calib/sensor_models.hpp)
  double y_px = 0.0;
  double sigma_px = 0.0;  // 1-sigma centroid noise per axis used in the solution
  double flux_adu = 0.0;
  // The star's catalog astrometry (ICRS J2000 position, proper motion, parallax), so a
  // consumer (the calibration) can compute its own reference place (observed, apparent).
  double ra_rad = 0.0, dec_rad = 0.0;  // ICRS at the catalog epoch J2000
  double pm_ra_rad_per_yr = 0.0;       // ERFA convention: d(RA)/dt, not times cos Dec
  double pm_dec_rad_per_yr = 0.0;
  double parallax_arcsec = 0.0;
  Eigen::Vector3d reference_unit = Eigen::Vector3d::UnitZ();  // ICRS axes, as used in the fit
  Eigen::Vector3d catalog_unit = Eigen::Vector3d::UnitZ();    // the database's catalog direction
  Eigen::Vector3d measured_unit = Eigen::Vector3d::UnitZ();   // base frame, as used in the fit
  double residual_arcsec = 0.0;                               // measured vs predicted direction
};

struct FrameSolution {
  SolveStatus status = SolveStatus::kNotIdentified;
  std::string reason;  // why not valid (also for DEGRADED)
  SolveMode mode = SolveMode::kLostInSpace;
  bool calibrated = false;     // through a sensor model; false = the fitted pinhole (above)
  bool true_attitude = false;  // reference = apparent directions (time known)
  Eigen::Matrix3d base_from_icrs = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d covariance_rad2 = Eigen::Matrix3d::Zero();  // dtheta, base frame
  frames::SkyPointing pointing;  // boresight = base -z, roll = PA of base +x
  double sigma_cross_boresight_rad = 0.0;
  double sigma_roll_rad = 0.0;
  // With the site and time: the base relative to local north-east-down, solved against the
  // observed places (refraction applied when the weather is given: refraction_applied).
  std::optional<frames::BaseAngles> base_angles;
  bool refraction_applied = false;
  Eigen::Vector3d base_angles_sigma_rad = Eigen::Vector3d::Zero();  // yaw, pitch, roll
  // The same local-level solution as a rotation with its full covariance (dtheta, base
  // frame, scaled up by the residuals as the sigmas above); set with base_angles.
  frames::LocalLevelAttitude local_level;
  int width_px = 0, height_px = 0;  // of the frame
  // Point sources the identification used (after the compact retry when it was made), and
  // the detections dropped as wider than the point-source cut.
  int stars_extracted = 0;
  int rejected_wide = 0;
  // Solved on the compact second attempt: only detections within kCompactFwhmRatio x
  // compact_fwhm_px (core/ident/point_sources.hpp).
  bool compact_retry = false;
  double compact_fwhm_px = 0.0;
  // The focal length the directions went through: the model's nominal one (calibrated) or
  // the identification's fitted one (uncalibrated), px; 0 when not identified.
  double focal_px = 0.0;
  double centroid_sigma_px = 0.0;  // per axis, used in the solution (given or estimated)
  std::vector<SolvedStar> matched;
  double residual_rms_arcsec = 0.0;
  double false_match_probability = 1.0;
  double t_extract_ms = 0.0, t_identify_ms = 0.0, t_attitude_ms = 0.0;
  // For tracking the next frame (ident's own ideal-pinhole frame).
  ident::Identification identification;
};

// The prior a solved frame gives the next one; nullopt when it was not identified.
std::optional<TrackingPrior> tracking_prior_of(const FrameSolution& solution);

// True for VALID and DEGRADED: the frame has an attitude.
bool has_attitude(const FrameSolution& solution);

// The catalog-frame (J2000 astrometric, as plate solvers report) base attitude of a solved
// frame: the solution's own when it had no time, else Wahba's solution of the same measured
// directions against the stars' catalog directions (the solution is then the true attitude,
// aberration removed). Throws InputError for a solution with fewer than 2 matched stars.
Eigen::Matrix3d catalog_base_from_icrs(const FrameSolution& solution);

// One measured star position for FrameSolver::solve_centroids: what a plate solver's
// star list (solve-field's .xyls, tetra3's centroids, `startrack extract`'s JSON lines)
// carries. Pixel convention of core/calib/sensor_models.hpp (docs/conventions.md): x =
// column, y = row, (0, 0) the CENTRE of the first stored pixel; a FITS table's 1-based
// positions are converted at the file edge (x = X_fits - 1).
struct Centroid {
  double x_px = 0.0;
  double y_px = 0.0;
  double flux = 0.0;      // any linear unit; <= 0 on every centroid = unknown: input order
                          // is then taken as brightest first
  double snr = 0.0;       // <= 0 = unknown: passes the point-source SNR cut
  double fwhm_px = 0.0;   // <= 0 = unknown: passes the width cut
  double sigma_px = 0.0;  // 1-sigma centroid noise per axis; <= 0 = unknown (the solver's
                          // centroid_sigma_px, else 0.3 px)
};

class FrameSolver {
 public:
  // Keeps a reference to `db`, which must outlive the solver.
  FrameSolver(const ident::PatternDatabase& db, SolverOptions options);

  // `model` nullptr = uncalibrated (see above). `prior` (may be null) is tried first when
  // options().tracking and its camera has the frame's size. Never throws for a frame that
  // has no, few or garbage stars (status says why). Throws InputError for an empty image or
  // a model whose geometry does not match the image size. `tiles` (may be empty) runs the
  // extraction's pieces (image::TileRunner; the result does not depend on it).
  FrameSolution solve(const image::ImageView& pixels, int bit_depth,
                      const calib::SensorModel* model, const FrameConditions& conditions,
                      const TrackingPrior* prior = nullptr,
                      const image::TileRunner& tiles = {}) const;
  // Calibrated, tracking from `previous` (may be null) when it was identified.
  FrameSolution solve(const image::ImageView& pixels, int bit_depth,
                      const calib::SensorModel& model, const FrameConditions& conditions,
                      const FrameSolution* previous = nullptr) const;

  // The same identification and attitude stages on a list of star positions instead of an
  // image (solve() is extraction followed by this path). `width_px` x `height_px` is the
  // frame the centroids were measured on (the model's size when `model` is given);
  // `centroids` in any order when they carry flux, else brightest first. stars_extracted
  // counts the centroids kept as point sources; t_extract_ms is 0. Never throws for too few
  // or garbage centroids (status says why). Throws InputError for a non-positive frame size,
  // a model of another size, or a centroid that is not finite.
  FrameSolution solve_centroids(const std::vector<Centroid>& centroids, int width_px, int height_px,
                                const calib::SensorModel* model, const FrameConditions& conditions,
                                const TrackingPrior* prior = nullptr) const;

  const SolverOptions& options() const { return options_; }

 private:
  // The stages of solve() and solve_centroids().
  void check_frame(int width_px, int height_px, const calib::SensorModel* model) const;
  FrameSolution solve_extracted(const image::ExtractionResult& extracted,
                                const calib::SensorModel* model, const FrameConditions& conditions,
                                const TrackingPrior* prior) const;
  ident::Identification identify(const std::vector<ident::Detection>& detections, int width_px,
                                 int height_px, const calib::SensorModel* model,
                                 const TrackingPrior* prior, ident::PointSources& points,
                                 FrameSolution& out) const;
  ident::Identification confirmed_through_model(const ident::PointSources& points,
                                                const calib::SensorModel& model,
                                                ident::Identification id) const;
  void attitude_of(const image::ExtractionResult& extracted, const std::vector<int>& extracted_of,
                   const std::vector<ident::ImageStar>& stars, const calib::SensorModel* model,
                   const ident::Identification& id, const FrameConditions& conditions,
                   FrameSolution& out) const;
  void local_level_of(const std::vector<attitude::VectorObservation>& observations,
                      const std::vector<std::uint32_t>& db_stars, const FrameConditions& conditions,
                      FrameSolution& out) const;

  const ident::PatternDatabase& db_;
  SolverOptions options_;
};

}  // namespace startrack::solve
