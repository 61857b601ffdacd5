#pragma once
// Sub-pixel centroids of one star on a background-subtracted patch (core/image/patch.hpp).
// All positions are frame coordinates in the project's pixel convention (x = column,
// y = row, (0, 0) = centre of the first stored pixel).
//
//  - centre_of_gravity: intensity-weighted mean position over the whole patch. Unbiased for
//    a symmetric star centred in the patch, but its noise grows with the patch area.
//  - windowed_centroid: the Gaussian-weighted iterative centroid of SExtractor's XWIN_IMAGE:
//    x <- x + 2 sum(w I (x_i - x)) / sum(w I), w = exp(-r^2 / (2 sigma_w^2)).
//  - fit_gaussian_psf: weighted least-squares fit of a pixel-integrated circular Gaussian
//    (x, y, flux, sigma, local background) by Levenberg-Marquardt, with per-pixel variance
//    noise^2 + signal / gain (background + photon noise). With the right variances it is the
//    maximum-likelihood estimate and reaches the Cramer-Rao bound (see
//    docs/image-and-extraction.md).

#include <optional>

#include "core/image/patch.hpp"

namespace startrack::image {

struct Centroid {
  double x_px = 0.0;
  double y_px = 0.0;
  double flux_adu = 0.0;  // sum of the background-subtracted patch (cog) or weighted flux
  int iterations = 0;
};

std::optional<Centroid> centre_of_gravity(const Patch& patch);

// Iterates from (x0, y0) at most max_iterations times, until the step is below 1e-5 px.
// nullopt when the weighted flux is not positive or the centre leaves the patch.
std::optional<Centroid> windowed_centroid(const Patch& patch, double x0_px, double y0_px,
                                          double sigma_window_px, int max_iterations = 20);

struct PsfFit {
  double x_px = 0.0;
  double y_px = 0.0;
  double flux_adu = 0.0;        // total flux of the Gaussian
  double sigma_px = 0.0;        // Gaussian standard deviation (before pixel integration)
  double background_adu = 0.0;  // residual local background (on top of the subtracted one)
  double x_err_px = 0.0;        // 1-sigma uncertainties from the inverse normal matrix
  double y_err_px = 0.0;
  double flux_err_adu = 0.0;
  // The flux error from the background noise alone (= flux_err_adu when the gain is
  // unknown): what the flux's significance against "no star here" is measured by.
  double flux_err_background_adu = 0.0;
  double chi2_per_dof = 0.0;
  int iterations = 0;
  // With the gain unknown (gain_e_per_adu = 0) the weights leave the star's photon noise out,
  // and x_err_px, y_err_px with them. What that noise adds, for a gain g, is exactly known but
  // for g: the fit's own covariance (the sandwich A^-1 J^T W V W J A^-1 of its background-only
  // weights W against the pixels' variance V = noise^2 + model / g) is x_err_px^2 +
  // x_photon_var_px2_e_per_adu / g, and its chi-square exceeds its degrees of freedom by
  // photon_chi2_e_per_adu / g on average. So a frame's stars can give g (the extractor:
  // core/image/extract.cpp, "photon noise without the gain"). 0 when the gain was given.
  double x_photon_var_px2_e_per_adu = 0.0;
  double y_photon_var_px2_e_per_adu = 0.0;
  double photon_chi2_e_per_adu = 0.0;
  // ... and the chi-square's variance is about 2 dof + 4 photon_chi2_raw / g + 2 this / g^2
  // (each pixel's term varies as 2 (1 + model / (g noise^2))^2): a bright star measures g
  // no better than its few photon-limited pixels allow.
  double photon_chi2_raw_e_per_adu = 0.0;    // sum model / noise^2
  double photon_chi2_var_e2_per_adu2 = 0.0;  // sum (model / noise^2)^2
  double chi2 = 0.0;                         // at the solution
  int dof = 0;                               // pixels used - 5
};

struct PsfFitStart {
  double x_px = 0.0;
  double y_px = 0.0;
  double flux_adu = 0.0;
  double sigma_px = 1.0;
};

// noise_adu: background noise per pixel (ADU); gain_e_per_adu: detector gain, or 0 when
// unknown (then the photon noise of the star is left out of the weights: exact for faint,
// background-limited stars, slightly sub-optimal for bright ones). nullopt when the fit
// diverges (sigma leaves [0.25, patch half-width], flux <= 0, centre leaves the patch).
std::optional<PsfFit> fit_gaussian_psf(const Patch& patch, const PsfFitStart& start,
                                       double noise_adu, double gain_e_per_adu,
                                       int max_iterations = 30);

}  // namespace startrack::image
