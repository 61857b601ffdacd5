#pragma once
// The fixed-pattern map learned from the frames themselves: a pixel that is bright at the
// same place while the sky moves is not a star (a hot pixel, a warm column segment). Pure:
// no I/O, no threads (the daemon keeps the map in its state directory,
// daemon/service/fixed_pattern_file.hpp; the solve session decides which frames feed it,
// core/solve/solve_session.hpp).
//
// Per pixel, one statistic updated slowly: the score s in [0, 1], an exponential average
// of the indicator "the pixel exceeds the mean of its 4 neighbours by more than
// max(threshold_sigma * noise, min_excess_adu)":
//
//   s <- s + (indicator - s) / time_constant_frames
//
// (the noise is the frame's own: 1.4826 MAD of horizontally adjacent differences / sqrt 2 on
// a sparse grid of rows). A pixel is flagged while s >= flag_score. A hot pixel above the
// threshold in every frame reaches flag_score 0.5 after ln 0.5 / ln(1 - 1/tau) frames
// (11 for tau = 16); a star that moves by more than its width between fed frames sets the
// indicator of one pixel in 1-2 consecutive frames (s <= 1 - (1 - 1/tau)^2 = 0.12). A star
// that stays on the same pixels for more than ~tau fed frames WOULD be flagged: the caller
// feeds only frames after the sky moved (SolveSession: min_motion_px). Pixels of the
// outermost row and column are never flagged (no 4 neighbours).
//
// Scores are kept as uint16 (s * 65535), so the map of a 2048^2 frame is 8 MB.

#include <cstdint>
#include <vector>

#include "core/image/image_view.hpp"
#include "core/image/pixel_correction.hpp"

namespace startrack::image {

struct FixedPatternOptions {
  double threshold_sigma = 4.0;   // excess over the 4-neighbour mean, in the frame's noise
  double min_excess_adu = 2.0;    // and at least this (quantised frames with ~1 ADU noise)
  int time_constant_frames = 16;  // tau, fed frames, >= 2
  double flag_score = 0.5;        // flagged while the score is at least this, (0, 1)
};

// Throws InputError naming the option for values outside the ranges above.
void validate(const FixedPatternOptions& options);

class FixedPatternMap {
 public:
  FixedPatternMap() = default;
  // An empty map (every score 0) for frames of this size; throws InputError for a size < 3.
  FixedPatternMap(int width_px, int height_px, FixedPatternOptions options = {});
  // A map restored from its scores (row-major, width x height) after `frames_fed` frames;
  // throws InputError for a count that does not match the size.
  static FixedPatternMap from_scores(int width_px, int height_px, std::uint64_t frames_fed,
                                     std::vector<std::uint16_t> scores,
                                     FixedPatternOptions options = {});

  // Feeds one frame (any pixel type) of the map's size; throws InputError for another size.
  void update(const ImageView& frame);

  int width_px() const { return width_px_; }
  int height_px() const { return height_px_; }
  std::uint64_t frames_fed() const { return frames_fed_; }
  const std::vector<std::uint16_t>& scores() const { return scores_; }
  double score(int x, int y) const;  // [0, 1]
  bool flagged(int x, int y) const;
  int flagged_count() const;
  // The flagged pixels as a mask for apply_mask.
  PixelMask mask() const;
  const FixedPatternOptions& options() const { return options_; }
  // The noise of the last frame fed (ADU), 0 before the first.
  double last_noise_adu() const { return last_noise_adu_; }

 private:
  int width_px_ = 0;
  int height_px_ = 0;
  FixedPatternOptions options_;
  std::uint64_t frames_fed_ = 0;
  std::vector<std::uint16_t> scores_;
  double last_noise_adu_ = 0.0;
};

// The frame's pixel noise (ADU) as the learner estimates it (see above).
double adjacent_difference_noise_adu(const ImageView& frame);

}  // namespace startrack::image
