// Tests of the pixel correction (dark, flat, mask: core/image/pixel_correction) and of the
// fixed-pattern map learned from the frames (core/image/fixed_pattern), on frames rendered by
// core/sim/detector with its fixed hot-pixel pattern.
#include "core/image/pixel_correction.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/common/input_error.hpp"
#include "core/image/fixed_pattern.hpp"
#include "core/sim/detector.hpp"

namespace startrack::image {
namespace {

Image constant(int w, int h, PixelType type, float value) {
  Image out(w, h, type);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (type == PixelType::kU8) out.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(value);
      if (type == PixelType::kU16) out.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(value);
      if (type == PixelType::kF32) out.at<float>(y, x) = value;
    }
  }
  return out;
}

// The message of the InputError `f` throws ("" when it does not throw).
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(PixelCorrection, SubtractsTheDarkAndDividesByTheNormalisedFlat) {
  Image frame = constant(8, 6, PixelType::kU16, 1000.0f);
  frame.at<std::uint16_t>(2, 3) = 1300;
  Image dark = constant(8, 6, PixelType::kU16, 100.0f);
  dark.at<std::uint16_t>(2, 3) = 400;  // a hot pixel of the dark
  Image flat = constant(8, 6, PixelType::kF32, 2.0f);
  flat.at<float>(4, 5) = 1.0f;  // half as sensitive as the median (2)
  const CalibrationFrameInput d{view_of(dark), 16, "dark.fits"};
  const CalibrationFrameInput f{view_of(flat), 32, "flat.fits"};
  const DarkFlat c = make_dark_flat(&d, &f);
  EXPECT_DOUBLE_EQ(c.flat_median_adu, 2.0);
  EXPECT_DOUBLE_EQ(c.dark_median_adu, 100.0);
  // An integer frame stays integer with the dark's median as its pedestal.
  frame.at<std::uint16_t>(5, 7) = 65535;  // saturated: stays saturated
  const Image out = apply_dark_flat(view_of(frame), 16, c);
  ASSERT_EQ(out.type(), PixelType::kU16);
  EXPECT_EQ(out.at<std::uint16_t>(0, 0), 1000);  // (1000 - 100) / 1 + 100
  EXPECT_EQ(out.at<std::uint16_t>(2, 3), 1000);  // the hot pixel is gone
  EXPECT_EQ(out.at<std::uint16_t>(4, 5), 1900);  // (1000 - 100) / 0.5 + 100
  EXPECT_EQ(out.at<std::uint16_t>(5, 7), 65535);
  // A float frame: no pedestal.
  const Image fl = constant(8, 6, PixelType::kF32, 1000.0f);
  const Image fdark = constant(8, 6, PixelType::kF32, 100.0f);
  const CalibrationFrameInput fd{view_of(fdark), 32, "dark-float.fits"};
  const Image fout = apply_dark_flat(view_of(fl), 32, make_dark_flat(&fd, &f));
  ASSERT_EQ(fout.type(), PixelType::kF32);
  EXPECT_FLOAT_EQ(fout.at<float>(0, 0), 900.0f);
  EXPECT_FLOAT_EQ(fout.at<float>(4, 5), 1800.0f);
  // Below 0 after the dark: clamped at 0 in an integer frame.
  const Image low = constant(8, 6, PixelType::kU8, 3.0f);
  Image dark8 = constant(8, 6, PixelType::kU8, 2.0f);
  dark8.at<std::uint8_t>(1, 1) = 40;
  const CalibrationFrameInput d8{view_of(dark8), 8, "dark8.pgm"};
  const Image lout = apply_dark_flat(view_of(low), 8, make_dark_flat(&d8, nullptr));
  EXPECT_EQ(lout.at<std::uint8_t>(1, 1), 0);  // 3 - 40 + 2 < 0
  EXPECT_EQ(lout.at<std::uint8_t>(0, 0), 3);  // 3 - 2 + 2
}

TEST(PixelCorrection, BadDarkAndFlatValuesNameTheFileAndThePixel) {
  Image dark = constant(8, 6, PixelType::kF32, 10.0f);
  dark.at<float>(1, 2) = -3.0f;
  const CalibrationFrameInput d{view_of(dark), 32, "night/dark.fits"};
  std::string m = error_of([&] { make_dark_flat(&d, nullptr); });
  EXPECT_NE(m.find("night/dark.fits"), std::string::npos) << m;
  EXPECT_NE(m.find("x 2, y 1"), std::string::npos) << m;
  EXPECT_NE(m.find("-3"), std::string::npos) << m;

  dark.at<float>(1, 2) = std::numeric_limits<float>::quiet_NaN();
  m = error_of([&] { make_dark_flat(&d, nullptr); });
  EXPECT_NE(m.find("nan"), std::string::npos) << m;

  for (const float bad : {0.0f, -1.0f, std::numeric_limits<float>::infinity()}) {
    Image flat = constant(8, 6, PixelType::kF32, 1.0f);
    flat.at<float>(5, 7) = bad;
    const CalibrationFrameInput f{view_of(flat), 32, "flat.tif"};
    m = error_of([&] { make_dark_flat(nullptr, &f); });
    EXPECT_NE(m.find("flat frame flat.tif"), std::string::npos) << m;
    EXPECT_NE(m.find("x 7, y 5"), std::string::npos) << m;
  }

  const Image good_dark = constant(8, 6, PixelType::kU8, 3.0f);
  const Image small_flat = constant(4, 6, PixelType::kF32, 1.0f);
  const CalibrationFrameInput gd{view_of(good_dark), 8, "dark.png"};
  const CalibrationFrameInput sf{view_of(small_flat), 32, "flat.fits"};
  m = error_of([&] { make_dark_flat(&gd, &sf); });
  EXPECT_NE(m.find("4 x 6 px"), std::string::npos) << m;
  EXPECT_NE(m.find("dark.png"), std::string::npos) << m;
}

TEST(PixelCorrection, ADarkOfAnotherSizeOrBitDepthIsRefusedForTheFrame) {
  const Image dark = constant(8, 6, PixelType::kU16, 3.0f);
  const CalibrationFrameInput d{view_of(dark), 16, "dark16.fits"};
  const DarkFlat c = make_dark_flat(&d, nullptr);
  std::string m = error_of([&] { check_frame_matches(c, 1392, 1040, 16); });
  EXPECT_NE(m.find("dark frame dark16.fits is 8 x 6 px, the frame 1392 x 1040 px"),
            std::string::npos)
      << m;
  m = error_of([&] { check_frame_matches(c, 8, 6, 8); });
  EXPECT_NE(m.find("dark16.fits is 16-bit, the frame 8-bit"), std::string::npos) << m;
  EXPECT_EQ(error_of([&] { check_frame_matches(c, 8, 6, 16); }), "");

  // A float (averaged) dark suits any bit depth, within the frame's range.
  Image master = constant(8, 6, PixelType::kF32, 2.5f);
  const CalibrationFrameInput fd{view_of(master), 32, "master.fits"};
  EXPECT_EQ(error_of([&] { check_frame_matches(make_dark_flat(&fd, nullptr), 8, 6, 8); }), "");
  master.at<float>(0, 4) = 300.0f;
  m = error_of([&] { check_frame_matches(make_dark_flat(&fd, nullptr), 8, 6, 8); });
  EXPECT_NE(m.find("above the 8-bit frame's range 0..255"), std::string::npos) << m;
}

TEST(PixelCorrection, AMaskedPixelTakesTheMedianOfItsUnmaskedNeighbours) {
  Image frame = constant(5, 5, PixelType::kU8, 10.0f);
  frame.at<std::uint8_t>(2, 2) = 200;  // hot
  frame.at<std::uint8_t>(2, 3) = 180;  // hot, its neighbour
  frame.at<std::uint8_t>(1, 1) = 12;
  std::vector<std::uint8_t> flags(25, 0);
  flags[2 * 5 + 2] = 1;
  flags[2 * 5 + 3] = 1;
  apply_mask(frame, mask_from_bitmap(5, 5, flags));
  EXPECT_EQ(frame.at<std::uint8_t>(2, 2), 10);  // median of 7 neighbours (one 12), not 180
  EXPECT_EQ(frame.at<std::uint8_t>(2, 3), 10);
  EXPECT_EQ(frame.at<std::uint8_t>(1, 1), 12);  // unmasked: unchanged
  std::vector<std::uint8_t> other(20, 0);
  other[7] = 1;
  const std::string m = error_of([&] { apply_mask(frame, mask_from_bitmap(4, 5, other)); });
  EXPECT_NE(m.find("pixel mask of 4 x 5 px for a frame of 5 x 5 px"), std::string::npos) << m;
}

// An 8-bit sensor of the hard class (the item 4): ~1 ADU quantised noise, a
// background near 0, hot pixels of ~20 ADU. Noise: gain 1 e/ADU, read noise 1 e, so a pixel's
// excess over its 4-neighbour mean has sigma ~1.1 ADU and the learner's threshold
// max(4 sigma, 2 ADU) ~ 4.5 ADU is 3.4 sigma of noise below a 20 ADU hot pixel: each hot pixel
// exceeds it in every frame, a noise pixel with probability ~1e-4.
sim::DetectorSpec hard_detector() {
  sim::DetectorSpec d;
  d.width_px = 160;
  d.height_px = 120;
  d.pixel_pitch_um = 6.45;
  d.bit_depth = 8;
  d.gain_e_per_adu = 1.0;
  d.read_noise_e = 1.0;
  d.full_well_e = 20000.0;
  d.bias_adu = 3.0;
  d.psf_sigma_px = 0.9;
  d.hot_pixel_fraction = 0.002;
  d.hot_pixel_current_e_per_s = 400.0;  // x 50 ms = 20 e = 20 ADU
  d.hot_pixel_seed = 7;
  return d;
}

TEST(FixedPatternMap, HotPixelsAreFlaggedWithinSixteenFramesAndMovingStarsNever) {
  const sim::DetectorSpec d = hard_detector();
  const std::vector<PixelIndex> hot = sim::hot_pixel_positions(d);
  ASSERT_GE(hot.size(), 20u);
  std::set<std::pair<int, int>> hot_set;
  for (const PixelIndex& p : hot) hot_set.insert({p.x, p.y});

  // 30 stars (bright: a peak of ~200 ADU, far above the threshold) drifting 3 px per frame
  // (the sky moving by more than the PSF's width between fed frames).
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ux(5.0, d.width_px - 5.0), uy(5.0, d.height_px - 5.0);
  std::vector<sim::PointSource> stars;
  for (int i = 0; i < 30; ++i) stars.push_back({ux(rng), uy(rng), 1000.0});

  FixedPatternMap map(d.width_px, d.height_px);
  // A hot pixel above the threshold in every frame: score 1 - (15/16)^n >= 0.5 from n = 11;
  // none is flagged before 10 frames. A star crossing a hot pixel's neighbours hides it for a
  // frame (the 4-neighbour mean rises): with up to 2 such frames of 16, even the latest two,
  // the score is still >= (15/16)^2 (1 - (15/16)^14) = 0.52, so every hot pixel is flagged
  // by frame 16 = tau.
  constexpr int kFramesToFlag = 16;
  std::set<std::pair<int, int>> star_pixels;  // every pixel a star centre crossed
  for (int n = 1; n <= 40; ++n) {
    sim::ExposureSpec e;
    e.exposure_s = 0.05;
    e.seed = static_cast<std::uint64_t>(n);
    for (sim::PointSource& s : stars) {
      s.x_px = std::fmod(s.x_px + 3.0 - 2.0, d.width_px - 4.0) + 2.0;
      s.y_px = std::fmod(s.y_px + 1.0 - 2.0, d.height_px - 4.0) + 2.0;
      star_pixels.insert(
          {static_cast<int>(std::lround(s.x_px)), static_cast<int>(std::lround(s.y_px))});
    }
    const Image frame = sim::render_frame(d, stars, e);
    map.update(view_of(frame));
    if (n == 10 || n == kFramesToFlag || n == 40) {
      int interior_hot = 0, hot_flagged = 0, other_flagged = 0;
      for (const PixelIndex& p : hot) {
        if (p.x < 1 || p.y < 1 || p.x >= d.width_px - 1 || p.y >= d.height_px - 1) continue;
        ++interior_hot;
        if (map.flagged(p.x, p.y)) ++hot_flagged;
      }
      for (int y = 0; y < d.height_px; ++y) {
        for (int x = 0; x < d.width_px; ++x) {
          if (map.flagged(x, y) && hot_set.count({x, y}) == 0) ++other_flagged;
        }
      }
      if (n == 10) {
        EXPECT_EQ(hot_flagged, 0) << "flagged before the time constant allows";
      } else {
        EXPECT_EQ(hot_flagged, interior_hot) << "after " << n << " frames";
        EXPECT_EQ(other_flagged, 0) << "after " << n << " frames";
        EXPECT_EQ(map.flagged_count(), interior_hot);
      }
    }
  }
  // No pixel a star centre crossed is flagged (unless it is hot), and the mask is the map's.
  for (const auto& [x, y] : star_pixels) {
    if (hot_set.count({x, y}) == 0) {
      EXPECT_FALSE(map.flagged(x, y)) << x << ", " << y;
    }
  }
  EXPECT_EQ(map.mask().pixels.size(), static_cast<std::size_t>(map.flagged_count()));
  EXPECT_EQ(map.frames_fed(), 40u);
  EXPECT_NEAR(map.last_noise_adu(), 1.0, 0.5);  // quantised read noise of 1 ADU
}

TEST(FixedPatternMap, AStarThatStaysOnItsPixelsIsFlaggedSoTheCallerFeedsMovingSkiesOnly) {
  // The limitation the solve session's motion rule (min_motion_px) exists for.
  sim::DetectorSpec d = hard_detector();
  d.hot_pixel_fraction = 0.0;
  const std::vector<sim::PointSource> star = {{80.0, 60.0, 1000.0}};
  FixedPatternMap map(d.width_px, d.height_px);
  for (int n = 1; n <= 12; ++n) {
    sim::ExposureSpec e;
    e.exposure_s = 0.05;
    e.seed = static_cast<std::uint64_t>(n);
    map.update(view_of(sim::render_frame(d, star, e)));
  }
  EXPECT_TRUE(map.flagged(80, 60));
}

TEST(FixedPatternMap, RestoredScoresAndBadInput) {
  FixedPatternMap map(10, 8);
  std::vector<std::uint16_t> scores(80, 0);
  scores[3 * 10 + 4] = 65535;
  const FixedPatternMap restored = FixedPatternMap::from_scores(10, 8, 99, scores);
  EXPECT_TRUE(restored.flagged(4, 3));
  EXPECT_EQ(restored.flagged_count(), 1);
  EXPECT_EQ(restored.frames_fed(), 99u);
  EXPECT_NE(
      error_of([&] { FixedPatternMap::from_scores(10, 8, 1, std::vector<std::uint16_t>(79)); }),
      "");
  const Image other = constant(11, 8, PixelType::kU8, 0.0f);
  const std::string m = error_of([&] { map.update(view_of(other)); });
  EXPECT_NE(m.find("11 x 8 px"), std::string::npos) << m;
  FixedPatternOptions bad;
  bad.time_constant_frames = 1;
  EXPECT_NE(error_of([&] { validate(bad); }), "");
}

}  // namespace
}  // namespace startrack::image
