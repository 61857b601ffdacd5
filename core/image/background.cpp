// Mesh background and noise estimation. See background.hpp.
#include "core/image/background.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "core/image/quantised_noise.hpp"

namespace startrack::image {
namespace {

// Standard deviation of a unit normal truncated to [-3, 3]: the clipped standard deviation is
// divided by it to estimate the untruncated noise.
constexpr double kClippedStdAt3Sigma = 0.98658770;

struct CellEstimate {
  float level = std::numeric_limits<float>::quiet_NaN();
  float noise = std::numeric_limits<float>::quiet_NaN();
};

CellEstimate estimate_cell(std::vector<float>& samples, std::vector<float>& scratch,
                           double clip_sigma) {
  CellEstimate out;
  const std::size_t n = samples.size();
  if (n < 8) return out;
  const auto mid = static_cast<std::ptrdiff_t>(n / 2);
  std::nth_element(samples.begin(), samples.begin() + mid, samples.end());
  const double median = static_cast<double>(samples[static_cast<std::size_t>(mid)]);
  // First noise guess from the lower half only (stars sit in the upper tail): the 15.87 %
  // quantile is one sigma below the median of a normal distribution. The lower half is
  // already partitioned by the first nth_element, so this costs half a selection.
  const auto low = static_cast<std::ptrdiff_t>(0.15866 * static_cast<double>(n));
  std::nth_element(samples.begin(), samples.begin() + low, samples.begin() + mid);
  double sigma = median - static_cast<double>(samples[static_cast<std::size_t>(low)]);
  (void)scratch;
  double centre = median;
  double mean = median;
  if (sigma <= 0.0) {
    // At least half the cell has exactly one value (a flat, zero-noise or saturated cell, or
    // integer data with noise well below 1 ADU): use the plain standard deviation.
    double sum = 0.0, sum2 = 0.0;
    for (const float f : samples) {
      const auto v = static_cast<double>(f);
      sum += v;
      sum2 += v * v;
    }
    mean = sum / static_cast<double>(n);
    out.level = static_cast<float>(median);
    out.noise =
        static_cast<float>(std::sqrt(std::max(0.0, sum2 / static_cast<double>(n) - mean * mean)));
    return out;
  }
  for (int iteration = 0; iteration < 3; ++iteration) {
    const double lo = centre - clip_sigma * sigma, hi = centre + clip_sigma * sigma;
    double sum = 0.0, sum2 = 0.0;
    std::size_t kept = 0;
    for (const float f : samples) {
      const auto v = static_cast<double>(f);
      if (v < lo || v > hi) continue;
      sum += v;
      sum2 += v * v;
      ++kept;
    }
    if (kept < 4) break;
    mean = sum / static_cast<double>(kept);
    const double var = std::max(0.0, sum2 / static_cast<double>(kept) - mean * mean);
    sigma = std::sqrt(var) / kClippedStdAt3Sigma;
    centre = mean;
    if (sigma <= 0.0) break;
  }
  // A cell where stars still pull the clipped mean well above the median is crowded: the
  // median is then the safer level (the SExtractor rule, without its mode formula, which
  // inherits the median's quantisation on integer data).
  const bool crowded = sigma > 0.0 && (mean - median) / sigma > 0.3;
  out.level = static_cast<float>(crowded ? median : mean);
  out.noise = static_cast<float>(sigma);
  return out;
}

// The same estimate for integer-valued samples from a 1024-bin histogram about a rough
// centre (median of 31 spread samples): no sorting, and the clipping passes run over the
// occupied bins instead of the samples. Identical results to estimate_cell (same order
// statistics, same clipping rule); nullopt when the histogram cannot hold the needed range
// (then estimate_cell is used).
constexpr int kHistogramBins = 1024;
// At or below this first noise guess (median - 15.87 % quantile, whole ADU), or when that
// quantile is at the floor value 0 (the lower tail clipped), integer cells are fitted as a
// quantised normal. Above it the clipped moments are good to 1 % (unit_image_low_noise,
// 3 ADU) and cost less.
constexpr double kQuantisedSigmaMax = 2.0;

std::optional<CellEstimate> estimate_cell_integer(const std::vector<float>& samples,
                                                  std::vector<std::uint32_t>& histogram,
                                                  double clip_sigma) {
  const std::size_t n = samples.size();
  if (n < 64) return std::nullopt;
  std::array<float, 31> probe{};
  for (std::size_t k = 0; k < probe.size(); ++k) probe[k] = samples[k * n / probe.size()];
  std::nth_element(probe.begin(), probe.begin() + 15, probe.end());
  const long base = static_cast<long>(probe[15]) - kHistogramBins / 2;
  // The histogram comes in all zero (the caller's scratch, cleared here on every return):
  // only the bins the cell occupies are touched, not all 1024.
  if (histogram.size() != static_cast<std::size_t>(kHistogramBins)) {
    histogram.assign(kHistogramBins, 0);
  }
  std::size_t under = 0, over = 0;
  long first_bin = kHistogramBins, last_bin = -1;  // occupied bins: [first_bin, last_bin]
  for (const float v : samples) {
    const long i = static_cast<long>(v) - base;
    if (i < 0) {
      ++under;
    } else if (i >= kHistogramBins) {
      ++over;
    } else {
      ++histogram[static_cast<std::size_t>(i)];
      first_bin = std::min(first_bin, i);
      last_bin = std::max(last_bin, i);
    }
  }
  struct Clear {
    std::vector<std::uint32_t>& h;
    long first, last;
    ~Clear() {
      if (last >= first) {
        std::fill(h.begin() + first, h.begin() + last + 1, std::uint32_t{0});
      }
    }
  } clear{histogram, first_bin, last_bin};
  // Order statistic k (0-based) as a bin index, or -1 outside the histogram. The empty bins
  // outside [first_bin, last_bin] add nothing to the count: they are not scanned.
  auto order_statistic = [&](std::size_t k) -> long {
    if (k < under) return -1;
    std::size_t cumulative = under;
    for (long i = first_bin; i <= last_bin; ++i) {
      cumulative += histogram[static_cast<std::size_t>(i)];
      if (cumulative > k) return i;
    }
    return -1;
  };
  const long median_bin = order_statistic(n / 2);
  const long low_bin = order_statistic(static_cast<std::size_t>(0.15866 * static_cast<double>(n)));
  if (median_bin < 0 || low_bin < 0) return std::nullopt;
  const double median = static_cast<double>(base + median_bin);
  double sigma = static_cast<double>(median_bin - low_bin);
  // The fit needs a spread: when the central 68 % of the samples are one value (a flat or
  // saturated cell, noise << 1 ADU) the old path's plain standard deviation is kept (0 for a
  // flat frame, which is then refused with its reason).
  const long high_bin = order_statistic(static_cast<std::size_t>(0.84134 * static_cast<double>(n)));
  const bool spread = high_bin < 0 || high_bin != low_bin;
  if (spread && (sigma <= kQuantisedSigmaMax || base + low_bin <= 0)) {
    // Noise within a few ADU: whole-ADU quantiles and clipping at whole values misread it
    // (and a floor at 0 clips the lower tail): the quantised-normal fit (quantised_noise.hpp).
    // The noise is the pixels' scatter, quantisation included.
    if (const auto q = fit_quantised_normal(histogram, base, 0, median, sigma)) {
      CellEstimate out;
      out.level = static_cast<float>(q->level_adu);
      out.noise = static_cast<float>(q->pixel_noise_adu());
      return out;
    }
  }
  if (median_bin == low_bin) return std::nullopt;
  double centre = median, mean = median;
  for (int iteration = 0; iteration < 3; ++iteration) {
    const double lo = centre - clip_sigma * sigma, hi = centre + clip_sigma * sigma;
    const long first = static_cast<long>(std::ceil(lo)) - base;
    const long last = static_cast<long>(std::floor(hi)) - base;
    if ((first < 0 && under > 0) || (last >= kHistogramBins && over > 0)) return std::nullopt;
    double sum = 0.0, sum2 = 0.0, kept = 0.0;
    // Empty bins add +-0.0 to sums that start at +0.0: skipping them changes no bit.
    for (long i = std::max(first_bin, first); i <= std::min(last_bin, last); ++i) {
      const auto c = static_cast<double>(histogram[static_cast<std::size_t>(i)]);
      const auto v = static_cast<double>(base + i);
      sum += c * v;
      sum2 += c * v * v;
      kept += c;
    }
    if (kept < 4.0) break;
    mean = sum / kept;
    sigma = std::sqrt(std::max(0.0, sum2 / kept - mean * mean)) / kClippedStdAt3Sigma;
    centre = mean;
    if (sigma <= 0.0) break;
  }
  const bool crowded = sigma > 0.0 && (mean - median) / sigma > 0.3;
  CellEstimate out;
  out.level = static_cast<float>(crowded ? median : mean);
  out.noise = static_cast<float>(sigma);
  return out;
}

template <typename T>
void gather_cell(const ImageView& image, int x0, int y0, int x1, int y1, int step,
                 std::vector<float>& samples) {
  samples.clear();
  for (int y = y0; y < y1; y += step) {
    const T* row = image.row<T>(y);
    for (int x = x0; x < x1; x += step) {
      const float v = static_cast<float>(row[x]);
      if (v == v) samples.push_back(v);  // skips NaN (float frames)
    }
  }
}

float median_of(std::vector<float> values) {
  values.erase(std::remove_if(values.begin(), values.end(), [](float v) { return v != v; }),
               values.end());
  if (values.empty()) return std::numeric_limits<float>::quiet_NaN();
  const auto mid = static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  return values[static_cast<std::size_t>(mid)];
}

// median_of for at most 9 values, in place and without allocating: the same non-NaN values in
// the same order, the same selection, hence the same value.
float median_of_window(std::array<float, 9>& window, std::size_t n) {
  std::size_t kept = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (window[k] == window[k]) window[kept++] = window[k];
  }
  if (kept == 0) return std::numeric_limits<float>::quiet_NaN();
  const auto mid = static_cast<std::ptrdiff_t>(kept / 2);
  std::nth_element(window.begin(), window.begin() + mid,
                   window.begin() + static_cast<std::ptrdiff_t>(kept));
  return window[static_cast<std::size_t>(mid)];
}

// 3x3 median filter of a mesh (NaN cells ignored), then NaN cells filled with the median.
std::vector<float> filter_mesh(const std::vector<float>& mesh, int nx, int ny) {
  std::vector<float> out(mesh.size());
  std::array<float, 9> window{};
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      std::size_t n = 0;
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          const int a = i + di, b = j + dj;
          if (a < 0 || b < 0 || a >= nx || b >= ny) continue;
          window[n++] = mesh[static_cast<std::size_t>(b * nx + a)];
        }
      }
      out[static_cast<std::size_t>(j * nx + i)] = median_of_window(window, n);
    }
  }
  const float fill = median_of(out);
  for (float& v : out) {
    if (v != v) v = fill;
  }
  return out;
}

double cell_centre(int k, int cell_px, int size_px) {
  const int start = k * cell_px;
  const int end = std::min(size_px, start + cell_px) - 1;
  return 0.5 * (start + end);
}

// Left mesh index and right weight for coordinate c along an axis of `cells` cells.
void axis_weight(double c, int cell_px, int cells, int size_px, int& index, float& weight) {
  if (cells == 1) {
    index = 0;
    weight = 0.0f;
    return;
  }
  int k = static_cast<int>(std::floor((c - 0.5 * (cell_px - 1)) / cell_px));
  k = std::clamp(k, 0, cells - 2);
  const double c0 = cell_centre(k, cell_px, size_px), c1 = cell_centre(k + 1, cell_px, size_px);
  index = k;
  // Beyond the first and last cell centres (half a cell) the plane is extrapolated linearly,
  // so a gradient is followed to the frame edge.
  weight = static_cast<float>((c - c0) / (c1 - c0));
}

// The mesh's cutting of a frame: cell side, sample step, cells per axis, clipping.
struct MeshGeometry {
  int cell_px = 0;
  int sample_step_px = 0;
  int cells_x = 0;
  int cells_y = 0;
  double clip_sigma = 0.0;
};

// The estimates of the cells of mesh row j (cells_x of them, into level and noise); returns
// how many cells had no usable pixel.
int estimate_mesh_row(const ImageView& image, const MeshGeometry& mesh, int j, float* level,
                      float* noise) {
  const int cell = mesh.cell_px;
  std::vector<float> samples, scratch;
  std::vector<std::uint32_t> histogram;
  samples.reserve(static_cast<std::size_t>(cell * cell));
  int empty = 0;
  for (int i = 0; i < mesh.cells_x; ++i) {
    const int x0 = i * cell, y0 = j * cell;
    const int x1 = std::min(image.width_px, x0 + cell), y1 = std::min(image.height_px, y0 + cell);
    // Thin cells (a frame edge, or a 1-row frame) are sampled densely.
    const int step = (x1 - x0) < cell || (y1 - y0) < cell ? 1 : mesh.sample_step_px;
    switch (image.type) {
      case PixelType::kU8:
        gather_cell<std::uint8_t>(image, x0, y0, x1, y1, step, samples);
        break;
      case PixelType::kU16:
        gather_cell<std::uint16_t>(image, x0, y0, x1, y1, step, samples);
        break;
      case PixelType::kF32:
        gather_cell<float>(image, x0, y0, x1, y1, step, samples);
        break;
    }
    std::optional<CellEstimate> fast;
    if (image.type != PixelType::kF32) {
      fast = estimate_cell_integer(samples, histogram, mesh.clip_sigma);
    }
    const CellEstimate e = fast ? *fast : estimate_cell(samples, scratch, mesh.clip_sigma);
    if (e.level != e.level) ++empty;
    level[i] = e.level;
    noise[i] = e.noise;
  }
  return empty;
}

}  // namespace

BackgroundMap::BackgroundMap(int width_px, int height_px, int cell_px, int cells_x, int cells_y,
                             std::vector<float> level, std::vector<float> noise)
    : width_px_(width_px),
      height_px_(height_px),
      cell_px_(cell_px),
      cells_x_(cells_x),
      cells_y_(cells_y),
      level_(std::move(level)),
      noise_(std::move(noise)) {
  col_cell_.resize(static_cast<std::size_t>(width_px_));
  col_weight_.resize(static_cast<std::size_t>(width_px_));
  for (int x = 0; x < width_px_; ++x) {
    axis_weight(x, cell_px_, cells_x_, width_px_, col_cell_[static_cast<std::size_t>(x)],
                col_weight_[static_cast<std::size_t>(x)]);
  }
  for (int x = 0; x < width_px_; ++x) {
    if (x == 0 ||
        col_cell_[static_cast<std::size_t>(x)] != col_cell_[static_cast<std::size_t>(x - 1)]) {
      run_begin_.push_back(x);
    }
  }
  run_begin_.push_back(width_px_);
  median_level_ = median_of(level_);
  median_noise_ = median_of(noise_);
}

void BackgroundMap::fill_row(int y, float* level_adu, float* noise_adu) const {
  int j = 0;
  float wy = 0.0f;
  axis_weight(y, cell_px_, cells_y_, height_px_, j, wy);
  const int j1 = std::min(j + 1, cells_y_ - 1);
  // Mesh row interpolated in y, then each pixel interpolated in x.
  std::vector<float> level_row(static_cast<std::size_t>(cells_x_) + 1);
  std::vector<float> noise_row(static_cast<std::size_t>(cells_x_) + 1);
  for (int i = 0; i < cells_x_; ++i) {
    const auto a = static_cast<std::size_t>(j * cells_x_ + i);
    const auto b = static_cast<std::size_t>(j1 * cells_x_ + i);
    level_row[static_cast<std::size_t>(i)] = (1.0f - wy) * level_[a] + wy * level_[b];
    noise_row[static_cast<std::size_t>(i)] = (1.0f - wy) * noise_[a] + wy * noise_[b];
  }
  level_row[static_cast<std::size_t>(cells_x_)] = level_row[static_cast<std::size_t>(cells_x_ - 1)];
  noise_row[static_cast<std::size_t>(cells_x_)] = noise_row[static_cast<std::size_t>(cells_x_ - 1)];
  // One interpolation interval at a time: its two mesh values are constants of the loop.
  for (std::size_t r = 0; r + 1 < run_begin_.size(); ++r) {
    const int x0 = run_begin_[r], x1 = run_begin_[r + 1];
    const auto i = static_cast<std::size_t>(col_cell_[static_cast<std::size_t>(x0)]);
    const float l0 = level_row[i], l1 = level_row[i + 1];
    const float n0 = noise_row[i], n1 = noise_row[i + 1];
    const float* weight = col_weight_.data();
    for (int x = x0; x < x1; ++x) {
      const float w = weight[x];
      level_adu[x] = (1.0f - w) * l0 + w * l1;
      noise_adu[x] = (1.0f - w) * n0 + w * n1;
    }
  }
}

float BackgroundMap::interpolate(const std::vector<float>& mesh, double x_px, double y_px) const {
  int i = 0, j = 0;
  float wx = 0.0f, wy = 0.0f;
  axis_weight(x_px, cell_px_, cells_x_, width_px_, i, wx);
  axis_weight(y_px, cell_px_, cells_y_, height_px_, j, wy);
  const int i1 = std::min(i + 1, cells_x_ - 1), j1 = std::min(j + 1, cells_y_ - 1);
  auto at = [&](int a, int b) { return mesh[static_cast<std::size_t>(b * cells_x_ + a)]; };
  return (1.0f - wy) * ((1.0f - wx) * at(i, j) + wx * at(i1, j)) +
         wy * ((1.0f - wx) * at(i, j1) + wx * at(i1, j1));
}

float BackgroundMap::level_at(double x_px, double y_px) const {
  return interpolate(level_, x_px, y_px);
}
float BackgroundMap::noise_at(double x_px, double y_px) const {
  return interpolate(noise_, x_px, y_px);
}

BackgroundMap estimate_background(const ImageView& image, const BackgroundOptions& options) {
  return estimate_background(image, options, TileRunner{});
}

BackgroundMap estimate_background(const ImageView& image, const BackgroundOptions& options,
                                  const TileRunner& runner) {
  if (image.data == nullptr || image.width_px <= 0 || image.height_px <= 0) {
    throw InputError("background: empty image (" + std::to_string(image.width_px) + " x " +
                     std::to_string(image.height_px) + " px)");
  }
  const int cell = options.cell_px > 0
                       ? options.cell_px
                       : (std::max(image.width_px, image.height_px) <= 1536 ? 64 : 128);
  if (cell < 8) {
    throw_bad_value("background cell_px", options.cell_px, "BackgroundOptions", "must be >= 8");
  }
  const int sample_step = options.sample_step_px > 0 ? options.sample_step_px : cell / 16;
  if (sample_step < 1 || sample_step > cell / 4) {
    throw_bad_value("background sample_step_px", options.sample_step_px, "BackgroundOptions",
                    "must be in [1, cell_px / 4]");
  }
  const MeshGeometry mesh{cell, sample_step, (image.width_px + cell - 1) / cell,
                          (image.height_px + cell - 1) / cell, options.clip_sigma};
  const int nx = mesh.cells_x, ny = mesh.cells_y;
  std::vector<float> level(static_cast<std::size_t>(nx * ny)), noise(level.size());
  // One piece per row of cells: each cell's estimate reads only its own pixels, so the
  // pieces are independent and the mesh is the same however they are run.
  std::vector<int> empty_in_row(static_cast<std::size_t>(ny), 0);
  const auto mesh_row = [&](int j) {
    const auto at = static_cast<std::size_t>(j * nx);
    empty_in_row[static_cast<std::size_t>(j)] =
        estimate_mesh_row(image, mesh, j, level.data() + at, noise.data() + at);
  };
  if (runner && ny > 1) {
    runner(ny, mesh_row);
  } else {
    for (int j = 0; j < ny; ++j) mesh_row(j);
  }
  int empty = 0;
  for (const int e : empty_in_row) empty += e;
  BackgroundMap map(image.width_px, image.height_px, cell, nx, ny, filter_mesh(level, nx, ny),
                    filter_mesh(noise, nx, ny));
  map.empty_cells_ = empty;
  return map;
}

}  // namespace startrack::image
