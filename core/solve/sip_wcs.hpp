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

}  // namespace startrack::solve
