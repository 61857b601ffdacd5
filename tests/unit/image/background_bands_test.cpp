// The background mesh in bands (core/image/background.hpp, TileRunner): its rows of cells,
// however run, give exactly the single pass's map, every pixel's level and noise bit for bit,
// on frames with stars (one saturated), a sky gradient, hot pixels and cosmic rays, for each
// of the three estimators (8-bit quantised fit, 16-bit histogram, float selection). Frames
// rendered by core/sim/detector.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/image/background.hpp"
#include "core/image/image.hpp"
#include "core/sim/detector.hpp"

namespace startrack::image {
namespace {

using sim::DetectorSpec;
using sim::ExposureSpec;
using sim::PointSource;

DetectorSpec detector(int width, int height, int bits) {
  DetectorSpec d;
  d.width_px = width;
  d.height_px = height;
  d.pixel_pitch_um = 5.5;
  d.bit_depth = bits;
  // 8 bits at 8 e-/ADU: ~1 ADU of noise, the quantised-normal fit's regime; 16 bits at
  // 2 e-/ADU: ~4 ADU, the clipped moments of the histogram.
  d.gain_e_per_adu = bits == 8 ? 8.0 : 2.0;
  d.read_noise_e = 5.0;
  d.full_well_e = 40000.0;
  d.bias_adu = bits == 8 ? 2.0 : 100.0;
  d.psf_sigma_px = 1.0;
  d.hot_pixel_fraction = 1e-3;
  d.hot_pixel_current_e_per_s = 3000.0;
  return d;
}

// Stars, a saturated one, a sky (40 e-) rising 4x from left to right and 2x from top to bottom,
// hot pixels and cosmic rays.
Image render(const DetectorSpec& d, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> x(3.0, d.width_px - 4.0), y(3.0, d.height_px - 4.0);
  std::uniform_real_distribution<double> log_flux(std::log(600.0), std::log(3e5));
  std::vector<PointSource> stars;
  for (int k = 0; k < 150; ++k) stars.push_back({x(rng), y(rng), std::exp(log_flux(rng))});
  stars.push_back({0.5 * d.width_px, 0.5 * d.height_px, 4e6});
  ExposureSpec exposure;
  exposure.cosmic_ray_count = 8;
  exposure.cosmic_ray_energy_e = 8000.0;
  exposure.seed = seed;
  Raster<double> expected = sim::render_expected_electrons(d, stars, exposure);
  for (int row = 0; row < d.height_px; ++row) {
    for (int col = 0; col < d.width_px; ++col) {
      expected.at(row, col) +=
          40.0 * (1.0 + 3.0 * col / (d.width_px - 1.0)) * (1.0 + 1.0 * row / (d.height_px - 1.0));
    }
  }
  return sim::render_frame_from_expected(d, expected, exposure);
}

// The same frame as float pixels, with a block of NaN (empty cells) in one corner.
Image as_float_with_nan(const Image& frame) {
  Image out(frame.width_px(), frame.height_px(), PixelType::kF32);
  for (int y = 0; y < frame.height_px(); ++y) {
    for (int x = 0; x < frame.width_px(); ++x) {
      const float v = frame.type() == PixelType::kU8
                          ? static_cast<float>(frame.row<std::uint8_t>(y)[x])
                          : static_cast<float>(frame.row<std::uint16_t>(y)[x]);
      out.row<float>(y)[x] = x < 140 && y < 140 ? std::numeric_limits<float>::quiet_NaN() : v;
    }
  }
  return out;
}

std::uint32_t bits_of(float v) {
  return std::bit_cast<std::uint32_t>(v);
}

// The mesh's counts and every pixel's interpolated level and noise, bit for bit.
void expect_identical(const BackgroundMap& banded, const BackgroundMap& single, int width_px,
                      int height_px) {
  ASSERT_EQ(banded.cells_x(), single.cells_x());
  ASSERT_EQ(banded.cells_y(), single.cells_y());
  EXPECT_EQ(banded.empty_cells(), single.empty_cells());
  EXPECT_EQ(bits_of(banded.median_level()), bits_of(single.median_level()));
  EXPECT_EQ(bits_of(banded.median_noise()), bits_of(single.median_noise()));
  const auto n = static_cast<std::size_t>(width_px);
  std::vector<float> la(n), na(n), lb(n), nb(n);
  int differing_rows = 0;
  for (int y = 0; y < height_px; ++y) {
    banded.fill_row(y, la.data(), na.data());
    single.fill_row(y, lb.data(), nb.data());
    bool same = true;
    for (std::size_t x = 0; x < n; ++x) {
      same = same && bits_of(la[x]) == bits_of(lb[x]) && bits_of(na[x]) == bits_of(nb[x]);
    }
    differing_rows += same ? 0 : 1;
  }
  EXPECT_EQ(differing_rows, 0);
  for (const double y : {0.0, 0.37 * height_px, height_px - 1.0}) {
    for (const double x : {0.0, 0.61 * width_px, width_px - 1.0}) {
      EXPECT_EQ(bits_of(banded.level_at(x, y)), bits_of(single.level_at(x, y)));
      EXPECT_EQ(bits_of(banded.noise_at(x, y)), bits_of(single.noise_at(x, y)));
    }
  }
}

// Runners: in order, backwards, shuffled (one thread), and on real threads; each counts the
// pieces it was given, so a map that ignored the runner would show.
struct CountingRunner {
  std::string name;
  TileRunner runner;
};

std::vector<CountingRunner> runners(std::atomic<int>& pieces) {
  std::vector<CountingRunner> out;
  out.push_back({"in order", [&pieces](int count, const std::function<void(int)>& job) {
                   pieces += count;
                   for (int i = 0; i < count; ++i) job(i);
                 }});
  out.push_back({"backwards", [&pieces](int count, const std::function<void(int)>& job) {
                   pieces += count;
                   for (int i = count - 1; i >= 0; --i) job(i);
                 }});
  out.push_back({"shuffled", [&pieces](int count, const std::function<void(int)>& job) {
                   pieces += count;
                   std::vector<int> order(static_cast<std::size_t>(count));
                   for (int i = 0; i < count; ++i) order[static_cast<std::size_t>(i)] = i;
                   std::mt19937_64 rng(11);
                   std::shuffle(order.begin(), order.end(), rng);
                   for (const int i : order) job(i);
                 }});
  out.push_back({"3 threads", [&pieces](int count, const std::function<void(int)>& job) {
                   pieces += count;
                   std::atomic<int> next{0};
                   const auto work = [&] {
                     for (int i = next++; i < count; i = next++) job(i);
                   };
                   std::vector<std::thread> helpers;
                   for (int t = 1; t < 3; ++t) helpers.emplace_back(work);
                   work();
                   for (std::thread& t : helpers) t.join();
                 }});
  return out;
}

TEST(BackgroundBands, EveryRunnerGivesTheSinglePassMap) {
  // Odd sizes: a short last row and column of cells (sampled densely).
  for (const int bits : {8, 16}) {
    const DetectorSpec d = detector(701, 533, bits);
    const Image frame = render(d, 40 + static_cast<std::uint64_t>(bits));
    const Image as_float = as_float_with_nan(frame);
    for (const Image* image : {&frame, &as_float}) {
      for (const int cell_px : {0, 32, 100}) {
        SCOPED_TRACE(std::string(to_string(image->type())) + " (" + std::to_string(bits) +
                     "-bit data), cell " + std::to_string(cell_px) + " px");
        BackgroundOptions options;
        options.cell_px = cell_px;
        const BackgroundMap single = estimate_background(view_of(*image), options);
        ASSERT_GT(single.cells_y(), 1);
        // The frame is what the test claims: a gradient the mesh follows (the right edge
        // well above the left, by more than 5 noise sigma), and empty cells only where
        // the NaN block is.
        EXPECT_GT(single.level_at(d.width_px - 1.0, 300.0) - single.level_at(150.0, 300.0),
                  5.0f * single.median_noise());
        if (image->type() == PixelType::kF32) {
          EXPECT_GT(single.empty_cells(), 0);
        } else {
          EXPECT_EQ(single.empty_cells(), 0);
        }
        std::atomic<int> pieces{0};
        for (const CountingRunner& r : runners(pieces)) {
          SCOPED_TRACE(r.name);
          pieces = 0;
          const BackgroundMap banded = estimate_background(view_of(*image), options, r.runner);
          EXPECT_EQ(pieces.load(), single.cells_y());  // one piece per row of cells
          expect_identical(banded, single, d.width_px, d.height_px);
        }
      }
    }
  }
}

// A frame of one row of cells is one piece: no runner call.
TEST(BackgroundBands, OneRowOfCellsRunsOnTheCallingThread) {
  const DetectorSpec d = detector(300, 40, 16);
  const Image frame = render(d, 5);
  int calls = 0;
  const TileRunner counting = [&calls](int count, const std::function<void(int)>& job) {
    ++calls;
    for (int i = 0; i < count; ++i) job(i);
  };
  const BackgroundMap banded = estimate_background(view_of(frame), {}, counting);
  EXPECT_EQ(calls, 0);
  expect_identical(banded, estimate_background(view_of(frame)), d.width_px, d.height_px);
}

// A runner's exception reaches the caller (the daemon's pool rethrows a piece's).
TEST(BackgroundBands, RunnerErrorPropagates) {
  const DetectorSpec d = detector(300, 300, 16);
  const Image frame = render(d, 6);
  const TileRunner failing = [](int, const std::function<void(int)>&) {
    throw std::runtime_error("pool stopped");
  };
  EXPECT_THROW((void)estimate_background(view_of(frame), {}, failing), std::runtime_error);
}

}  // namespace
}  // namespace startrack::image
