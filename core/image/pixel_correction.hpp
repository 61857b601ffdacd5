#pragma once
// Pixel correction before extraction: subtract a dark frame, divide by a normalised flat,
// replace flagged (fixed-pattern) pixels. Pure: the frames come in as views, read by
// adapters/fits/calibration_frame_io.hpp (which adds the file checks); the correction is
// applied in the one solve path (core/solve/solve_session.hpp) so `startrack solve --dark
// --flat` and startrackd's pixel_correction settings share it.
//
//   corrected(x, y) = (raw(x, y) - dark(x, y)) / flat_normalised(x, y) + pedestal
//   flat_normalised = flat / median(flat)
//
// An integer frame stays an integer frame of its type: pedestal = median(dark), the result
// rounded and clamped to [0, 2^bit_depth - 1], a saturated raw pixel kept saturated. The
// extractor then sees the frame it knows (its quantised-noise estimate of integer cells,
// core/image/quantised_noise.hpp, and its saturation level), with the fixed pattern gone.
// A float frame gets pedestal 0 and stays float.
//
// A masked pixel takes the median of its unmasked 8 neighbours (the raw frame's local
// level, so a hot pixel leaves neither a peak nor a hole a detector could mistake for
// structure); with none unmasked it keeps its value.
//
// Every error is an InputError naming the frame's source (the file) and the bad value.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/image/image.hpp"
#include "core/image/image_view.hpp"

namespace startrack::image {

// Dark and flat, checked and ready to apply; either may be absent (empty raster).
struct DarkFlat {
  int width_px = 0;
  int height_px = 0;
  Raster<float> dark_adu;   // empty = no dark; ADU of the frames, >= 0
  Raster<float> flat_gain;  // empty = no flat; the flat divided by its median, > 0
  std::string dark_source;  // e.g. the file, for messages
  std::string flat_source;
  int dark_bit_depth = 0;        // 8 or 16 for an integer dark, 0 for a float one
  double flat_median_adu = 0.0;  // the median the flat was normalised by
  double dark_median_adu = 0.0;  // the pedestal an integer frame keeps (below)

  bool empty() const { return dark_adu.empty() && flat_gain.empty(); }
};

// One frame given to make_dark_flat: its pixels, its bit depth (8, 16; 32 = float) and a
// name for messages.
struct CalibrationFrameInput {
  ImageView pixels;
  int bit_depth = 0;
  std::string source;
};

// Checks and prepares a dark and/or a flat (nullptr = not given). Throws InputError naming
// the source and the value for: an empty frame; a non-finite or negative dark pixel; a
// non-finite, zero or negative flat pixel; a dark and a flat of different sizes.
DarkFlat make_dark_flat(const CalibrationFrameInput* dark, const CalibrationFrameInput* flat);

// Throws InputError when `calibration` cannot correct a frame of this size, pixel type and
// bit depth: another size ("dark frame F is 1392 x 1040 px, the frame 2048 x 2048 px"), an
// integer dark of another bit depth, or a dark value above the frame's range.
void check_frame_matches(const DarkFlat& calibration, int width_px, int height_px, int bit_depth);

// The corrected frame, of the frame's pixel type (above); calls check_frame_matches.
Image apply_dark_flat(const ImageView& frame, int bit_depth, const DarkFlat& calibration);

// The pixels to replace: a bitmap of the frame's size and the same pixels as a list.
struct PixelMask {
  int width_px = 0;
  int height_px = 0;
  std::vector<std::uint8_t> flagged;  // row-major, 1 = masked
  std::vector<PixelIndex> pixels;     // the masked pixels, row-major order

  bool empty() const { return pixels.empty(); }
  bool at(int x, int y) const {
    return flagged[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_px) +
                   static_cast<std::size_t>(x)] != 0;
  }
};

// A mask of width x height px from a row-major bitmap (size checked).
PixelMask mask_from_bitmap(int width_px, int height_px, std::vector<std::uint8_t> flagged);

// Replaces every masked pixel of `frame` (in place, any pixel type) by the median of its
// unmasked 8 neighbours in the frame as it was. Throws InputError for a mask of another size.
void apply_mask(Image& frame, const PixelMask& mask);

}  // namespace startrack::image
