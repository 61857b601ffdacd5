#pragma once
// A FITS celestial WCS (TAN, or TAN-SIP) equivalent to a solved frame: the solved attitude
// and the sensor model in use, as a gnomonic projection plus the SIP polynomial distortion
// convention (Shupe et al. 2005) that astropy, wcslib-based tools and astrometry.net read.
// Pure algorithm, no I/O (the header writer is adapters/fits/wcs_file.hpp).
//
// Which sky: the WCS maps pixels to the directions its attitude refers to. A WCS is compared
// with catalog positions, so callers pass the catalog-frame (ICRS J2000 astrometric, no
// aberration) attitude; docs/attitude.md.
//
// Conventions:
//   pixel (x_px, y_px) = (column, row), (0, 0) = centre of the first stored pixel (the
//   project's convention); FITS pixel p1 = x_px + 1, p2 = y_px + 1 (FITS y = 1 is row 0).
//   CRPIX = the detector centre ((width + 1) / 2, (height + 1) / 2), CRVAL = the model's sky
//   direction of that pixel, LONPOLE = 180 (the TAN default), so the intermediate world
//   coordinates are the standard coordinates (xi towards east, eta towards north) in deg.
//   SIP forward: u = p1 - CRPIX1, v = p2 - CRPIX2,
//     (xi, eta) = CD (u + f(u, v), v + g(u, v)),  f = sum A_p_q u^p v^q, g = sum B_p_q ...,
//     2 <= p + q <= sip_order.
//   SIP inverse: (U, V) = CD^-1 (xi, eta),  u = U + F(U, V), v = V + G(U, V),
//     F = sum AP_p_q U^p V^q, G = sum BP_p_q ..., 1 <= p + q <= inverse_order.

#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/calib/sensor_model.hpp"
#include "core/ident/pinhole.hpp"

namespace startrack::solve {

struct SipFitOptions {
  double target_error_px = 0.01;  // the lowest order reaching this (max over the check grid)
  double refuse_error_px = 0.05;  // no WCS (InputError) when the best order cannot reach this
  int max_order = 9;              // highest SIP order tried (forward and inverse)
  int fit_grid_per_axis = 41;     // fit samples per detector axis, edges included
  int check_grid_per_axis = 97;   // error samples per detector axis (offset from the fit grid)
};

struct TanSipWcs {
  int width_px = 0;
  int height_px = 0;
  double crpix1 = 0.0, crpix2 = 0.0;          // FITS 1-based
  double crval1_deg = 0.0, crval2_deg = 0.0;  // RA, Dec of CRPIX
  Eigen::Matrix2d cd_deg_per_px = Eigen::Matrix2d::Zero();
  int sip_order = 0;  // 0 = pure TAN (no distortion terms)
  // a(p, q) = A_p_q, (sip_order + 1)^2, used where 2 <= p + q <= sip_order.
  Eigen::MatrixXd a, b;
  int inverse_order = 0;   // 0 = no AP/BP
  Eigen::MatrixXd ap, bp;  // used where 1 <= p + q <= inverse_order
  // Over the check grid, against the model: the forward map's error (CD^-1 of the
  // intermediate-coordinate error, px) and the inverse map's pixel error.
  double max_error_px = 0.0;
  double rms_error_px = 0.0;
  double inverse_max_error_px = 0.0;
  // Fitted to matched stars (fit_sip_to_stars) instead of a model: how many, and their RMS
  // in-sample and cross-validated, arcsec (0 stars: fitted to a model, the errors above).
  int stars_fitted = 0;
  double star_rms_arcsec = 0.0;
  double star_held_out_rms_arcsec = 0.0;

  bool is_sip() const { return sip_order > 0; }
  // Pixel (project convention) -> ICRS unit direction, through the SIP forward polynomials.
  Eigen::Vector3d pixel_to_direction(double x_px, double y_px) const;
  // ICRS unit direction -> pixel (project convention) through AP/BP (nullopt behind the
  // tangent plane).
  std::optional<Eigen::Vector2d> direction_to_pixel(const Eigen::Vector3d& direction) const;
};

// pixel (project convention) -> ICRS unit direction; nullopt when the pixel has no image.
using PixelToSky = std::function<std::optional<Eigen::Vector3d>(double x_px, double y_px)>;

// The WCS of any pixel-to-sky map over a width x height detector. Throws InputError naming
// `what` when a grid pixel has no direction or no order up to max_order reaches
// refuse_error_px (forward or inverse).
TanSipWcs fit_tan_sip(const PixelToSky& pixel_to_sky, int width_px, int height_px,
                      const SipFitOptions& options, const char* what);

// Through a calibrated sensor model: sky = base_from_icrs^T * model.pixel_to_base_direction.
TanSipWcs fit_tan_sip(const calib::SensorModel& model, const Eigen::Matrix3d& base_from_icrs,
                      const SipFitOptions& options = {});

// Through the identification's pinhole (sensor_from_icrs: body = R * ICRS). With the principal
// point at the detector centre this is pure TAN (sip_order 0, error ~1e-9 px).
TanSipWcs fit_tan_sip(const ident::PinholeCamera& camera, const Eigen::Matrix3d& sensor_from_icrs,
                      const SipFitOptions& options = {});

// ---- SIP fitted to matched stars (an uncalibrated image: the lens distortion is unknown) ----
//
// The WCS above reproduces a KNOWN model. Without a calibration the only model is the
// identification's pinhole (pure TAN), and a real lens's distortion stays in the residuals
// (pleiades.jpg: 24"). fit_sip_to_stars fits TAN-SIP to the matched stars themselves: per
// order n, CD, A_p_q and B_p_q (2 <= p + q <= n) by linear least squares on the stars'
// standard coordinates (the same monomial fit as above), CRVAL moved to the fitted sky of
// CRPIX (two passes with a constant term, then the final fit without), AP/BP fitted to the
// forward polynomial over the detector grid as for a model.
//
// Candidates: the radial-only form (SIP order 3 with A_3_0 = A_1_2 = B_2_1 = B_0_3 = k, one
// k for both axes: the barrel or pincushion of a real lens, 4 coefficients per axis counting
// k, k found by a 1-D search with the linear fit inside), and SIP orders 2..5 with all terms.
// The form is chosen by the data: K-fold cross-validation (star i in fold i mod K) gives
// each candidate's held-out RMS (the angle between a held-out star's catalog direction and the
// WCS direction of its pixel, fitted without it); an order is a candidate only with at least
// stars_per_coefficient stars per coefficient and axis ((n + 1)(n + 2) / 2 with the CRVAL
// term). The lowest held-out RMS wins, and SIP is refused ("tan") unless that held-out RMS is
// below the TAN WCS's own RMS on all the stars (in-sample for TAN, since the pinhole was
// fitted to them: the comparison leans towards TAN) by the factor min_improvement.

// One matched star: its measured pixel (project convention) and catalog direction (ICRS).
struct SkyStar {
  double x_px = 0.0, y_px = 0.0;
  Eigen::Vector3d icrs_unit = Eigen::Vector3d::UnitZ();
};

struct StarSipOptions {
  int min_order = 2;
  int max_order = 5;
  int stars_per_coefficient = 3;  // per coefficient and axis (k)
  int folds = 10;                 // K of the K-fold cross-validation
  double min_improvement = 0.95;  // held-out SIP RMS must be below this x the TAN RMS
  bool radial = true;             // also score the radial-only form (below)
  SipFitOptions inverse;          // AP/BP over the detector (target_error_px, refuse_error_px)
};

struct SipOrderScore {
  int order = 0;
  int coefficients = 0;  // per axis, the CRVAL term included
  double in_sample_rms_arcsec = 0.0;
  double held_out_rms_arcsec = 0.0;
  bool radial = false;  // the radial-only form (order 3, one k)
};

struct StarSipFit {
  TanSipWcs wcs;        // the chosen WCS: TAN-SIP, or the TAN given when refused
  bool sip = false;     // false: "tan" (refused or not enough stars)
  int order = 0;        // the chosen SIP order (0 for "tan")
  bool radial = false;  // the chosen form is the radial-only one
  std::string reason;   // why this order (or why TAN), with the figures
  int stars = 0;
  double tan_rms_arcsec = 0.0;        // the TAN WCS on all the stars (before)
  double rms_arcsec = 0.0;            // the chosen WCS on all the stars (after; = tan when refused)
  double held_out_rms_arcsec = 0.0;   // the chosen order's cross-validated RMS (tan: 0)
  std::vector<SipOrderScore> orders;  // every order scored
};

// RMS, arcsec, of the angle between each star's catalog direction and wcs's direction of its
// pixel.
double wcs_rms_arcsec(const TanSipWcs& wcs, std::span<const SkyStar> stars);

// Chooses and fits (above). `tan` is the TAN WCS of the solution (its CRPIX, CRVAL start and
// detector size); returned unchanged in `wcs` when SIP is refused. Never throws for too few
// or degenerate stars (reason says so); throws InputError for options out of range.
StarSipFit fit_sip_to_stars(const TanSipWcs& tan, std::span<const SkyStar> stars,
                            const StarSipOptions& options = {});

}  // namespace startrack::solve
