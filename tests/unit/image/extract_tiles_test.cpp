// Tiled extraction (core/image/extract.hpp, TileRunner): the strips and the per-component
// pieces, however run, give exactly the single pass's result, star for star and bit for bit;
// a star on a seam is one star. Frames rendered by core/sim/detector.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <thread>
#include <vector>

#include "core/common/input_error.hpp"
#include "core/image/extract.hpp"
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
  d.gain_e_per_adu = bits == 8 ? 8.0 : 2.0;
  d.read_noise_e = 5.0;
  d.full_well_e = 40000.0;
  d.bias_adu = bits == 8 ? 10.0 : 100.0;
  d.psf_sigma_px = 1.0;
  d.hot_pixel_fraction = 3e-4;
  // Below the 8-bit ceiling (255 ADU at 8 e-/ADU): a saturated hot pixel is not tested for
  // sharpness, and the sharp-peak rejection is to be in play.
  d.hot_pixel_current_e_per_s = bits == 8 ? 1200.0 : 3000.0;
  return d;
}

// Random stars plus stars centred on and next to every 8-row boundary (each possible seam
// of any tile height), a saturated one and a blend straddling a boundary.
std::vector<PointSource> stars_for(const DetectorSpec& d, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> x(3.0, d.width_px - 4.0), y(3.0, d.height_px - 4.0);
  std::uniform_real_distribution<double> log_flux(std::log(600.0), std::log(3e5));
  std::vector<PointSource> out;
  for (int k = 0; k < 120; ++k) out.push_back({x(rng), y(rng), std::exp(log_flux(rng))});
  for (int seam = 8; seam < d.height_px; seam += 8) {
    const double offsets[] = {-0.5, -1.0, 0.0, 0.49};
    out.push_back({x(rng), seam + offsets[(seam / 8) % 4], std::exp(log_flux(rng))});
  }
  out.push_back({0.5 * d.width_px, 64.0 - 0.5, 4e6});           // saturated, on a seam
  out.push_back({0.3 * d.width_px, 128.0 - 1.5, 2e4});          // a blend across
  out.push_back({0.3 * d.width_px + 1.8, 128.0 + 0.5, 1.5e4});  // the seam at 128
  return out;
}

Image render(const DetectorSpec& d, std::uint64_t seed) {
  ExposureSpec exposure;
  exposure.sky_e_per_px = 50.0;
  exposure.cosmic_ray_count = 6;
  exposure.cosmic_ray_energy_e = 8000.0;
  exposure.seed = seed;
  return sim::render_frame(d, stars_for(d, seed), exposure);
}

bool same(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

// Every field of every star, and every count, bit for bit.
void expect_identical(const ExtractionResult& tiled, const ExtractionResult& single) {
  EXPECT_EQ(tiled.components, single.components);
  EXPECT_EQ(tiled.rejected_small, single.rejected_small);
  EXPECT_EQ(tiled.rejected_sharp, single.rejected_sharp);
  EXPECT_EQ(tiled.rejected_elongated, single.rejected_elongated);
  EXPECT_EQ(tiled.rejected_unmeasurable, single.rejected_unmeasurable);
  EXPECT_EQ(tiled.reason, single.reason);
  EXPECT_TRUE(same(tiled.background_adu, single.background_adu));
  EXPECT_TRUE(same(tiled.noise_adu, single.noise_adu));
  ASSERT_EQ(tiled.stars.size(), single.stars.size());
  for (std::size_t i = 0; i < single.stars.size(); ++i) {
    const Star& a = tiled.stars[i];
    const Star& b = single.stars[i];
    SCOPED_TRACE("star " + std::to_string(i) + " at " + std::to_string(b.x_px) + ", " +
                 std::to_string(b.y_px));
    EXPECT_TRUE(same(a.x_px, b.x_px) && same(a.y_px, b.y_px));
    EXPECT_TRUE(same(a.x_err_px, b.x_err_px) && same(a.y_err_px, b.y_err_px));
    EXPECT_TRUE(same(a.flux_adu, b.flux_adu) && same(a.flux_err_adu, b.flux_err_adu));
    EXPECT_TRUE(same(a.snr, b.snr) && same(a.fwhm_px, b.fwhm_px));
    EXPECT_TRUE(same(a.peak_adu, b.peak_adu) && same(a.background_adu, b.background_adu));
    EXPECT_TRUE(same(a.elongation, b.elongation));
    EXPECT_TRUE(same(a.psf_over_pixel_chi2, b.psf_over_pixel_chi2));
    EXPECT_EQ(a.area_px, b.area_px);
    EXPECT_EQ(a.flags, b.flags);
  }
}

// Runners: in order, backwards, shuffled (one thread), and on real threads.
TileRunner in_order() {
  return [](int count, const std::function<void(int)>& job) {
    for (int i = 0; i < count; ++i) job(i);
  };
}
TileRunner backwards() {
  return [](int count, const std::function<void(int)>& job) {
    for (int i = count - 1; i >= 0; --i) job(i);
  };
}
TileRunner shuffled(std::uint64_t seed) {
  return [seed](int count, const std::function<void(int)>& job) {
    std::vector<int> order(static_cast<std::size_t>(count));
    for (int i = 0; i < count; ++i) order[static_cast<std::size_t>(i)] = i;
    std::mt19937_64 rng(seed);
    std::shuffle(order.begin(), order.end(), rng);
    for (const int i : order) job(i);
  };
}
TileRunner on_threads(int threads) {
  return [threads](int count, const std::function<void(int)>& job) {
    std::atomic<int> next{0};
    const auto work = [&] {
      for (int i = next++; i < count; i = next++) job(i);
    };
    std::vector<std::thread> helpers;
    for (int t = 1; t < threads; ++t) helpers.emplace_back(work);
    work();
    for (std::thread& t : helpers) t.join();
  };
}

TEST(ExtractTiles, EveryRunnerAndTileHeightGivesTheSinglePassResult) {
  for (const int bits : {8, 16}) {
    const DetectorSpec d = detector(301, 517, bits);  // odd sizes: a short last strip
    const Image frame = render(d, 40 + static_cast<std::uint64_t>(bits));
    ExtractOptions options;
    options.bit_depth = bits;
    const ExtractionResult single = extract_stars(view_of(frame), options);
    ASSERT_GT(single.stars.size(), 100u);
    SCOPED_TRACE(std::to_string(bits) + "-bit");
    ASSERT_GT(single.rejected_sharp, 5);  // the hot pixels and cosmic rays are in play
    for (const int rows : {8, 16, 64, 136, 512}) {
      options.tile_rows_px = rows;
      const TileRunner runners[] = {in_order(), backwards(), shuffled(7), on_threads(3)};
      for (const TileRunner& runner : runners) {
        SCOPED_TRACE(std::to_string(bits) + "-bit, " + std::to_string(rows) + " rows a strip");
        expect_identical(extract_stars(view_of(frame), options, runner), single);
      }
    }
  }
}

TEST(ExtractTiles, FloatFrameWithNanHolesIsIdentical) {
  const DetectorSpec d = detector(200, 260, 16);
  const Image u16 = render(d, 9);
  Image frame(u16.width_px(), u16.height_px(), PixelType::kF32);
  for (int y = 0; y < frame.height_px(); ++y) {
    for (int x = 0; x < frame.width_px(); ++x) {
      frame.at<float>(y, x) = static_cast<float>(u16.at<std::uint16_t>(y, x)) * 0.37f;
    }
  }
  for (int y = 0; y < frame.height_px(); ++y) frame.at<float>(y, 77) = std::nanf("");
  ExtractOptions options;
  const ExtractionResult single = extract_stars(view_of(frame), options);
  ASSERT_GT(single.stars.size(), 50u);
  options.tile_rows_px = 8;
  expect_identical(extract_stars(view_of(frame), options, on_threads(2)), single);
}

// A star centred on the seam spreads over both strips: the 8-connected join makes it one
// component, measured once, where the rendered star is.
TEST(ExtractTiles, StarOnASeamIsFoundOnce) {
  DetectorSpec d = detector(96, 128, 16);
  d.hot_pixel_fraction = 0.0;
  for (const double y_star : {63.5, 64.0, 63.0, 64.5}) {
    const std::vector<PointSource> stars = {{40.3, y_star, 3e4}};
    ExposureSpec exposure;
    exposure.sky_e_per_px = 50.0;
    exposure.seed = 5;
    const Image frame = sim::render_frame(d, stars, exposure);
    ExtractOptions options;
    options.tile_rows_px = 64;  // the seam between rows 63 and 64
    const ExtractionResult tiled = extract_stars(view_of(frame), options, on_threads(2));
    SCOPED_TRACE("star at y = " + std::to_string(y_star));
    ASSERT_EQ(tiled.stars.size(), 1u);
    // A 3e4 e- star at 50 e- sky: centroid error ~0.01 px; 0.05 px is 5 sigma.
    EXPECT_NEAR(tiled.stars[0].x_px, 40.3, 0.05);
    EXPECT_NEAR(tiled.stars[0].y_px, y_star, 0.05);
    expect_identical(tiled, extract_stars(view_of(frame), options));
  }
}

// 1-pixel-wide and 1-pixel-tall frames: every strip of the column is 8 rows of one pixel;
// the row is one strip.
TEST(ExtractTiles, OnePixelWideAndTallFrames) {
  Image row(4000, 1, PixelType::kU16);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(100.0, 3.0);
  for (int x = 0; x < row.width_px(); ++x) {
    row.at<std::uint16_t>(0, x) = static_cast<std::uint16_t>(std::lround(noise(rng)));
  }
  for (const int centre : {1000, 2003, 2400}) {  // 2400: on a seam once transposed
    for (int dx = -3; dx <= 3; ++dx) {
      row.at<std::uint16_t>(0, centre + dx) +=
          static_cast<std::uint16_t>(std::lround(2000.0 * std::exp(-0.5 * dx * dx)));
    }
  }
  Image column(1, row.width_px(), PixelType::kU16);
  for (int x = 0; x < row.width_px(); ++x)
    column.at<std::uint16_t>(x, 0) = row.at<std::uint16_t>(0, x);
  ExtractOptions options;
  options.tile_rows_px = 8;
  for (const Image* frame : {&row, &column}) {
    const ExtractionResult single = extract_stars(view_of(*frame), options);
    ASSERT_EQ(single.stars.size(), 3u);
    expect_identical(extract_stars(view_of(*frame), options, on_threads(3)), single);
    expect_identical(extract_stars(view_of(*frame), options, backwards()), single);
  }
}

// More than 20 % of the pixels above the threshold: the same refusal, however tiled (the
// strips' counts add up to the single pass's).
TEST(ExtractTiles, OverflowIsTheSameRefusal) {
  Image frame(128, 128, PixelType::kU16);
  std::mt19937_64 rng(2);
  std::normal_distribution<double> noise(100.0, 3.0);
  for (int y = 0; y < 128; ++y) {
    for (int x = 0; x < 128; ++x) {
      // A bright disc over 30 % of the frame, spread over every strip.
      const bool bright = std::hypot(x - 64.0, y - 64.0) < 40.0;
      frame.at<std::uint16_t>(y, x) =
          static_cast<std::uint16_t>(std::lround(noise(rng) + (bright ? 3000.0 : 0.0)));
    }
  }
  ExtractOptions options;
  options.background.cell_px = 256;  // one cell: the disc does not become the background
  options.background.sample_step_px = 1;
  const ExtractionResult single = extract_stars(view_of(frame), options);
  ASSERT_TRUE(single.stars.empty());
  ASSERT_NE(single.reason.find("20 %"), std::string::npos) << single.reason;
  options.tile_rows_px = 8;
  expect_identical(extract_stars(view_of(frame), options, on_threads(2)), single);
}

TEST(ExtractTiles, ARunnersExceptionReachesTheCaller) {
  const Image frame = render(detector(64, 64, 16), 3);
  ExtractOptions options;
  options.tile_rows_px = 8;
  const TileRunner failing = [](int, const std::function<void(int)>&) {
    throw std::runtime_error("helper lost");
  };
  EXPECT_THROW(extract_stars(view_of(frame), options, failing), std::runtime_error);
}

TEST(ExtractTiles, BadTileHeightIsRefusedByName) {
  const Image frame = render(detector(64, 64, 16), 3);
  for (const int rows : {-8, 5, 12}) {
    ExtractOptions options;
    options.tile_rows_px = rows;
    try {
      extract_stars(view_of(frame), options, in_order());
      ADD_FAILURE() << "tile_rows_px " << rows << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("tile_rows_px"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace startrack::image
