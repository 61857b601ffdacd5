#pragma once
// Point source or single bright pixel: the shape test of a detection (issue 18). A star's
// light is spread by the PSF; a hot pixel, an impulse-noise spike or a short cosmic-ray hit
// sits in one pixel. Both models are fitted to the sky-subtracted 5x5 pixels v about the
// detection by least squares with a free amplitude, and their chi-squares compared:
//   PSF:    v ~ a g   (g = the pixel-integrated Gaussian PSF at the detection's sub-pixel
//                      position): chi2_psf = |v|^2 - (v.g)^2 / |g|^2
//   pixel:  v ~ b e_p (e_p = the brightest pixel of the 3x3 core): chi2_pixel = |v|^2 - v_p^2
//   psf_over_pixel_chi2 = (chi2_pixel - chi2_psf) / noise^2 = ((v.g)^2 / |g|^2 - v_p^2) / noise^2
// It is > 0 when the PSF explains the pixels better. For a star of matched-filter SNR s it is
// about s^2 (1 - g_p^2 / |g|^2) (~35 at SNR 7 for a 0.9 px PSF) with a spread of about 2 s;
// for a single pixel of height h it is -(h / noise)^2 (1 - g_p^2 / |g|^2) < 0. The test keeps
// faint stars (SNR 5-7) and drops single-pixel defects of any height.

#include "core/image/image_view.hpp"

namespace startrack::image {

// Template widths are clamped to this range (a PSF narrower than 0.6 px sigma is itself
// nearly one pixel; wider than 4 px the 5x5 window no longer holds it).
inline constexpr double kShapeMinSigmaPx = 0.6;
inline constexpr double kShapeMaxSigmaPx = 4.0;

// The statistic above at (x_px, y_px) (project pixel convention) with the sky `level_adu`,
// per-pixel `noise_adu` (> 0) and template `psf_sigma_px`. The window is clipped at the
// frame edge; pixels at or above `saturation_adu` (raw) give +infinity (a saturated core has
// no shape to test) as does a NaN pixel in the core.
double psf_over_pixel_chi2(const ImageView& image, double x_px, double y_px, double level_adu,
                           double noise_adu, double psf_sigma_px, double saturation_adu);

}  // namespace startrack::image
