#pragma once
// Star extraction: background and noise mesh -> detection of 3x3-smoothed pixels above a
// threshold in sigma -> 8-connected components (run-length union-find, one pass) -> per
// component: rejection tests (hot pixel / cosmic ray, elongated, saturated), sub-pixel centroid
// (Gaussian PSF fit by default, see centroid.hpp), flux, SNR, FWHM, flags -> brightest first.
//
// Works in place on any ImageView (8-bit, 12/16-bit, float) up to 64 Mpixel: the frame is
// read, never copied (only small windows around each star are).
//
// Tiles: given a TileRunner, the detection pass runs as strips of rows (full-width tiles,
// tile_rows_px each, a multiple of 8 rows so every strip starts on a threshold key row) and
// the per-component measurement as one piece per component, on whatever threads the runner
// uses. A strip reads one row above and below itself for the 3x3 box (the overlap) and owns
// the runs of its own rows; the components are then joined across each seam by the same
// 8-connectivity rule the single pass applies between rows, so a star on a seam is one
// component, found once. The result is identical to the single pass, star for star, bit for
// bit, however the runner orders or spreads the pieces.

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "core/image/background.hpp"
#include "core/image/image_view.hpp"
#include "core/image/tile_runner.hpp"

namespace startrack::image {

// Star flags (bit mask).
enum StarFlag : std::uint32_t {
  kFlagSaturated = 1u << 0,  // a pixel at or above the saturation level (fit uses the wings)
  kFlagEdge = 1u << 1,       // the measurement window reaches outside the frame
  kFlagElongated = 1u << 2,  // second-moment axis ratio above max_elongation (streak, blend)
  kFlagSharp = 1u << 3,      // narrower than any PSF: hot pixel or cosmic ray
  kFlagFitFailed = 1u << 4,  // the PSF fit diverged; the windowed centroid was used instead
};

enum class CentroidMethod { kGaussianFit, kWindowed, kCentreOfGravity };

struct ExtractOptions {
  double threshold_sigma = 5.0;  // detection threshold on the 3x3 mean, in its own sigma
  int min_area_px = 3;           // smallest component (pixels above threshold) kept
  int max_stars = 0;             // keep the brightest N (0 = all)
  double psf_sigma_px = 0.0;     // expected PSF sigma (0 = unknown: start at 1 px, fit it)
  double gain_e_per_adu = 0.0;   // detector gain for photon-noise weights (0 = unknown)
  double saturation_adu = 0.0;   // saturation level (0 = 2^bit_depth - 1)
  int bit_depth = 0;             // 0 = 8 for 8-bit views, 16 for 16-bit views
  double max_elongation = 2.0;   // axis ratio above which a bright blob is flagged elongated
  bool keep_rejected = false;    // keep sharp and elongated blobs (flagged) in the list
  CentroidMethod method = CentroidMethod::kGaussianFit;
  BackgroundOptions background;
  // Rows per detection strip when a TileRunner is given (a multiple of 8, >= 8); 0 =
  // automatic: 256 rows (8 strips on a 2048-row frame). Ignored without a runner.
  int tile_rows_px = 0;
};

// TileRunner (core/image/tile_runner.hpp) runs the pieces: the background mesh's rows of
// cells (background.hpp), the detection strips and the star measurements. An empty runner
// runs nothing itself: extract_stars then takes the single pass on the calling thread.

struct Star {
  double x_px = 0.0;  // sub-pixel centroid, project pixel convention
  double y_px = 0.0;
  double x_err_px = 0.0;  // 1-sigma from the fit (0 for the non-fit methods)
  double y_err_px = 0.0;
  double flux_adu = 0.0;  // background-subtracted total flux
  double flux_err_adu = 0.0;
  double snr = 0.0;             // flux / flux_err
  double fwhm_px = 0.0;         // 2 sqrt(2 ln 2) sigma of the fitted Gaussian
  double peak_adu = 0.0;        // highest background-subtracted pixel
  double background_adu = 0.0;  // local background under the star
  int area_px = 0;              // pixels of the detection component
  double elongation = 1.0;      // second-moment axis ratio (>= 1)
  // Shape test (core/image/sharpness.hpp): chi-square advantage of the PSF over a single
  // bright pixel; > 0 for a star, < 0 for a hot pixel or spike; +inf when not testable
  // (saturated core). The point-source selection cuts on it (solver min_psf_chi2).
  double psf_over_pixel_chi2 = std::numeric_limits<double>::infinity();
  std::uint32_t flags = 0;
  // flux / its error from the background noise alone: the detection's significance against
  // "no star here" (a null with no star photons in it), what the point-source cut uses; =
  // snr when the gain is unknown, above it for bright stars when the gain is known.
  double detection_snr = 0.0;
};

struct ExtractionResult {
  int width_px = 0;
  int height_px = 0;
  double background_adu = 0.0;  // median of the background mesh
  double noise_adu = 0.0;       // median of the noise mesh
  std::vector<Star> stars;      // brightest first
  int components = 0;           // detection components found
  int rejected_small = 0;       // below min_area_px
  int rejected_sharp = 0;       // hot pixels and cosmic rays
  int rejected_elongated = 0;
  int rejected_unmeasurable = 0;  // no centroid (e.g. negative flux after subtraction)
  std::string reason;  // why there are no stars, when there are none for a frame-level cause
  // With no gain given: the gain the stars' fits imply (their chi-square beyond the
  // background noise, extract.cpp "photon noise without the gain"), which their centroid
  // errors then include; 0 when a gain was given or no star tells it.
  double gain_estimate_e_per_adu = 0.0;
};

// Throws InputError for an empty view, more than 64 Mpixel, or bad options. A frame without a
// usable background (flat, all NaN) gives an empty star list and a reason.
ExtractionResult extract_stars(const ImageView& image, const ExtractOptions& options = {});
// The same, its detection strips and component measurements run by `runner` (identical
// result; an empty runner is the call above).
ExtractionResult extract_stars(const ImageView& image, const ExtractOptions& options,
                               const TileRunner& runner);

// "saturated|edge|..." for a flag mask ("" for 0).
std::string describe_flags(std::uint32_t flags);

}  // namespace startrack::image
