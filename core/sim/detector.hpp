#pragma once
// The pixel-level detector renderer: point sources (stars, planets), line sources (satellite
// streaks) and cosmic-ray hits become a raw 8- or 16-bit frame, with the PSF integrated over
// each pixel, sky background, dark current, hot pixels, photon (Poisson) noise, read noise,
// gain and ADC quantisation, and saturation at the full well and at the ADC maximum.
//
// Pixel convention (everywhere in startrack, see docs/image-and-extraction.md):
//   x = column index, y = row index of the stored image (FITS's first stored row is y = 0);
//   (0, 0) is the CENTRE of the first stored pixel. Pixel (i, j) covers
//   x in [i - 0.5, i + 0.5), y in [j - 0.5, j + 0.5). FITS 1-based pixel coordinates are
//   converted at the file edge (x_fits = x + 1).
//
// Everything random comes from an explicit seed: the same inputs and seed give the same frame
// bit for bit (on one standard library; the engine is std::mt19937_64).

#include <cstdint>
#include <limits>
#include <span>
#include <string_view>
#include <vector>

#include "core/image/image.hpp"

namespace startrack::sim {

// A detector (sensor chip + ADC + optics PSF). Required values default to NaN / 0 so that a
// description with a value missing fails validate() with a message naming it.
struct DetectorSpec {
  int width_px = 0;                                                  // columns
  int height_px = 0;                                                 // rows
  double pixel_pitch_um = std::numeric_limits<double>::quiet_NaN();  // pixel size, micrometres
  int bit_depth = 0;  // ADC bits: 8, 12 or 16 (12-bit values are stored in 16-bit words)
  double gain_e_per_adu = std::numeric_limits<double>::quiet_NaN();  // electrons per ADU
  double read_noise_e = std::numeric_limits<double>::quiet_NaN();    // RMS, electrons
  double dark_current_e_per_s = 0.0;                                 // electrons/s/pixel
  double full_well_e = std::numeric_limits<double>::quiet_NaN();     // pixel capacity, e-
  double bias_adu = 0.0;                                             // offset added by the ADC
  // PSF: a circular Gaussian core of standard deviation psf_sigma_px, plus optionally a wider
  // Gaussian halo carrying the fraction psf_halo_fraction of the flux (0 = no halo).
  double psf_sigma_px = std::numeric_limits<double>::quiet_NaN();
  double psf_halo_sigma_px = 0.0;
  double psf_halo_fraction = 0.0;
  // Hot pixels: a fixed pattern (seeded by hot_pixel_seed, not by the frame seed, because a
  // real chip's hot pixels do not move) of hot_pixel_fraction of all pixels, each with the
  // extra dark current hot_pixel_current_e_per_s.
  double hot_pixel_fraction = 0.0;
  double hot_pixel_current_e_per_s = 2000.0;
  std::uint64_t hot_pixel_seed = 1;
  // When above hot_pixel_current_e_per_s: each hot pixel's current is drawn (fixed, from
  // hot_pixel_seed) log-uniform between the two (real chips have a spread of hot pixels, most
  // of them weak). 0 = every hot pixel has hot_pixel_current_e_per_s.
  double hot_pixel_current_max_e_per_s = 0.0;
  // Impulse noise (random telegraph signal, charge spikes): in every frame, this fraction of
  // the pixels, at random places (the frame seed), gets an extra charge log-uniform in
  // [spike_min_e, spike_max_e]. Single pixels, not blurred by the PSF.
  double spike_pixel_fraction = 0.0;
  double spike_min_e = 0.0;
  double spike_max_e = 0.0;

  // Throws InputError naming the first missing, negative or impossible value; `source` says
  // where the description came from (a file name, "--sensor", ...).
  void validate(std::string_view source) const;

  // Largest ADC output, 2^bit_depth - 1.
  int adc_max_adu() const { return (1 << bit_depth) - 1; }
};

// A point source: position in the pixel convention above, total flux in electrons collected
// during the exposure (before saturation).
struct PointSource {
  double x_px = 0.0;
  double y_px = 0.0;
  double flux_e = 0.0;
};

// A uniform line source from (x0, y0) to (x1, y1) (a satellite streak), total flux in
// electrons spread evenly along the line and blurred by the PSF.
struct LineSource {
  double x0_px = 0.0;
  double y0_px = 0.0;
  double x1_px = 0.0;
  double y1_px = 0.0;
  double flux_e = 0.0;
};

// One exposure's conditions and extras.
struct ExposureSpec {
  double exposure_s = 1.0;    // integration time (scales dark current and hot pixels)
  double sky_e_per_px = 0.0;  // sky background per pixel over the exposure, electrons
  std::vector<LineSource> streaks;
  int cosmic_ray_count = 0;             // cosmic-ray hits (short sharp tracks, not PSF-blurred)
  double cosmic_ray_energy_e = 5000.0;  // mean deposit per hit, electrons
  std::uint64_t seed = 0;               // seed of all per-frame randomness
};

// Flux fraction of a 1-D Gaussian (centre c_px, standard deviation sigma_px) falling into the
// pixel centred on integer coordinate i: 0.5 * (erf((i + 0.5 - c)/(sqrt2 sigma)) -
// erf((i - 0.5 - c)/(sqrt2 sigma))).
double gaussian_pixel_fraction(int i, double c_px, double sigma_px);

// Adds the PSF image of `source` (integrated over each pixel, out to 6 sigma of each PSF
// component) to `electrons` (detector-sized).
void add_point_source(const DetectorSpec& detector, const PointSource& source,
                      image::Raster<double>& electrons);

// The noiseless expected electrons per pixel: sources + streaks + sky + dark
// current + hot pixels, before saturation and quantisation. No cosmic rays (they are random).
// This is the mean of the Poisson process, used for Cramer-Rao bounds and tests.
image::Raster<double> render_expected_electrons(const DetectorSpec& detector,
                                                std::span<const PointSource> sources,
                                                const ExposureSpec& exposure);

// A raw frame: 8-bit pixels when bit_depth == 8, otherwise 16-bit (12-bit values 0..4095).
// Photon noise on the expected electrons, cosmic rays, full-well saturation, read noise,
// ADU = round(e / gain + bias) clamped to [0, adc_max].
image::Image render_frame(const DetectorSpec& detector, std::span<const PointSource> sources,
                          const ExposureSpec& exposure);

// The same from an already computed expected-electrons image (lets a caller reuse it).
image::Image render_frame_from_expected(const DetectorSpec& detector,
                                        const image::Raster<double>& expected_e,
                                        const ExposureSpec& exposure);

// Pixel positions (x, y) of the hot pixels of `detector` (its fixed pattern).
std::vector<image::PixelIndex> hot_pixel_positions(const DetectorSpec& detector);

// The extra dark current (e-/s) of each hot pixel, in the order of hot_pixel_positions.
std::vector<double> hot_pixel_currents_e_per_s(const DetectorSpec& detector);

}  // namespace startrack::sim
