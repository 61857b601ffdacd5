#pragma once
// The extracted detections that identification should use: point sources only. Blobs much
// wider than the typical star (foreground objects, lit branches, cloud edges) and faint ones
// are dropped; the typical width is the median FWHM of all detections (stars are the majority
// of detections even in cluttered frames). Independent of the extractor's types.

#include <limits>
#include <vector>

#include "core/ident/identifier.hpp"

namespace startrack::ident {

struct Detection {
  double x_px = 0.0;
  double y_px = 0.0;
  double flux = 0.0;
  double snr = 0.0;
  double fwhm_px = 0.0;  // 0 when unknown (kept)
  // The extractor's shape test (core/image/sharpness.hpp): chi-square advantage of the PSF
  // over a single bright pixel; +inf when unknown (kept).
  double psf_over_pixel_chi2 = std::numeric_limits<double>::infinity();
};

struct PointSourceOptions {
  double max_fwhm_ratio = 2.5;     // drop FWHM > ratio * max(1 px, reference FWHM)
  double reference_fwhm_px = 0.0;  // the stars' width; 0 = the median FWHM of the detections
  double min_snr = 5.0;
  // Drop detections whose pixels the PSF fits better than a single hot pixel by less than
  // this chi-square (hot pixels, impulse noise, cosmic-ray hits: < 0; stars ~ SNR^2 / 2).
  // -infinity = no shape test.
  double min_psf_chi2 = 0.0;
  int max_stars = 60;  // keep the brightest N (input order = brightest first)
};

// Candidate order under many false detections: a detection whose shape test favours the PSF
// by less than this chi-square (3 sigma; a star of reported SNR 4 scores ~30, a surviving hot
// pixel or spike 0-9) is "doubtful" and ranks after every confident one (brightest first
// within each group), in the max_stars cut and in the flux order lost-in-space and tracking
// take their pattern and verification stars from. Only with the shape test on.
inline constexpr double kConfidentPsfChi2 = 9.0;
// The doubtful stars' ImageStar::flux is their flux times this (only the order of fluxes
// matters to identification), so the order survives identification's own sort.
inline constexpr double kDoubtfulFluxWeight = 1e-9;

struct PointSources {
  std::vector<ImageStar> stars;
  std::vector<int> detection_index;  // index of each kept star in the input
  int rejected_wide = 0;
  int rejected_faint = 0;
  int rejected_sharp = 0;  // failed the shape test (a single bright pixel)
  // The detections below min_snr that pass the width and shape tests: not stars to build on,
  // but the evidence of the faint verification (identify_lost_in_space's `faint`); brightest
  // first, with their index in the input.
  std::vector<ImageStar> faint;
  std::vector<int> faint_detection_index;
};

// The width of the compact population: the SNR-weighted mode of ln FWHM over the detections
// with SNR >= min_snr (weights capped at SNR 100; bins of 0.1, about 10 %, smoothed over
// three bins). Stars share one PSF and pile
// up in a few bins; extended light (lit foliage, cloud edges) spreads over a decade. 0 when
// fewer than 10 detections have a width.
double compact_fwhm_px(const std::vector<Detection>& detections, double min_snr);

// `detections` brightest first. Output: the confident stars, then the doubtful ones
// (kConfidentPsfChi2), each group brightest first; and the faint ones (PointSources::faint).
PointSources select_point_sources(const std::vector<Detection>& detections,
                                  const PointSourceOptions& options = {});

// Lost-in-space on the point sources, with one more attempt when it fails: extended light (a
// lit tree, cloud edges) can own the median width and pass the first cut; the second attempt
// keeps only detections within kCompactFwhmRatio x compact_fwhm_px, with half the search
// budget (so an unsolvable frame stays within 1.5 x the one-pass time bound).
inline constexpr double kCompactFwhmRatio = 1.3;
struct PointSourceIdentification {
  Identification identification;
  PointSources points;         // the star list the identification indexes into
  bool compact_retry = false;  // solved on the second attempt
  double compact_fwhm_px = 0.0;
};
PointSourceIdentification identify_point_sources(const PatternDatabase& db,
                                                 const std::vector<Detection>& detections,
                                                 int width_px, int height_px,
                                                 const PointSourceOptions& points,
                                                 const IdentifyOptions& identify);

}  // namespace startrack::ident
