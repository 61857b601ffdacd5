#pragma once
// Background and noise of a star frame, robust to stars and smooth gradients: the frame is cut
// into a mesh of square cells; in each cell a sigma-clipped estimate of the sky level (the
// clipped mean, or the median when the cell is crowded) and of the noise (the clipped standard
// deviation); the mesh is median-filtered 3x3 (so a cell dominated by a bright star takes its
// neighbours' value) and interpolated bilinearly between cell centres.
//
// Bands: given a TileRunner, the cells are estimated one row of cells per piece, on whatever
// threads the runner uses. A cell's estimate reads only its own pixels (its scratch is the
// piece's own), so the mesh, and every value of the map, is the same bit for bit however the
// runner orders or spreads the pieces; the 3x3 filter and the interpolation tables (a few
// hundred cells) then run on the calling thread.

#include <vector>

#include "core/image/image_view.hpp"
#include "core/image/tile_runner.hpp"

namespace startrack::image {

struct BackgroundOptions {
  // Mesh cell side: larger than a star, smaller than a gradient. 0 = automatic: 64 px for
  // frames up to 1536 px on their longer side, 128 px above (a 128-px mesh still follows
  // any sky gradient a star sensor sees, and costs 4x less on 2k and 4k frames).
  int cell_px = 0;
  // Every n-th pixel of a cell in x and y is used (speed). 0 = automatic: cell_px / 16, i.e.
  // 256 samples per cell (level good to sigma / 16, noise to 4 %, before the 3x3 filter).
  int sample_step_px = 0;
  double clip_sigma = 3.0;
};

class BackgroundMap {
 public:
  BackgroundMap() = default;
  BackgroundMap(int width_px, int height_px, int cell_px, int cells_x, int cells_y,
                std::vector<float> level, std::vector<float> noise);

  // Interpolated level and noise (ADU) for every pixel of row y (0 <= y < height), written to
  // arrays of width_px values.
  void fill_row(int y, float* level_adu, float* noise_adu) const;
  float level_at(double x_px, double y_px) const;
  float noise_at(double x_px, double y_px) const;

  // Medians over the mesh, the frame-wide figures the CLI reports.
  float median_level() const { return median_level_; }
  float median_noise() const { return median_noise_; }
  int cells_x() const { return cells_x_; }
  int cells_y() const { return cells_y_; }
  // Number of cells with no usable pixel (all NaN), filled from their neighbours.
  int empty_cells() const { return empty_cells_; }

 private:
  friend BackgroundMap estimate_background(const ImageView&, const BackgroundOptions&,
                                           const TileRunner&);
  float interpolate(const std::vector<float>& mesh, double x_px, double y_px) const;

  int width_px_ = 0, height_px_ = 0, cell_px_ = 1, cells_x_ = 0, cells_y_ = 0;
  std::vector<float> level_, noise_;  // cells_y_ rows of cells_x_ values
  std::vector<int> col_cell_;         // per column: left mesh column of the interpolation
  std::vector<float> col_weight_;     // per column: weight of the right mesh column
  // Where col_cell_ changes (it never decreases): [run_begin_[r], run_begin_[r + 1]) are the
  // columns of one interpolation interval, so fill_row's inner loop has no gather.
  std::vector<int> run_begin_;
  float median_level_ = 0.0f, median_noise_ = 0.0f;
  int empty_cells_ = 0;
};

// Throws InputError for an empty view or bad options.
BackgroundMap estimate_background(const ImageView& image, const BackgroundOptions& options = {});
// The same, its rows of cells run by `runner` (identical map; an empty runner is the call
// above).
BackgroundMap estimate_background(const ImageView& image, const BackgroundOptions& options,
                                  const TileRunner& runner);

}  // namespace startrack::image
