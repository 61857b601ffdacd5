// Star extraction pipeline. See extract.hpp.
#include "core/image/extract.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <type_traits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "core/image/centroid.hpp"
#include "core/image/patch.hpp"
#include "core/image/sharpness.hpp"

namespace startrack::image {
namespace {

constexpr double kFwhmPerSigma = 2.3548200450309493;        // 2 sqrt(2 ln 2)
constexpr std::int64_t kMaxPixels = std::int64_t{1} << 26;  // 64 Mpixel (8192 x 8192)
// Above this fraction of pixels over threshold the frame is not a star field at that
// threshold (or its noise estimate is wrong): stop rather than measure noise.
constexpr double kMaxDetectedFraction = 0.2;

struct Run {
  int y, x0, x1;  // inclusive
};

int find_root(std::vector<int>& parent, int i) {
  while (parent[static_cast<std::size_t>(i)] != i) {
    const int grand = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    parent[static_cast<std::size_t>(i)] = grand;
    i = grand;
  }
  return i;
}

void unite(std::vector<int>& parent, int a, int b) {
  a = find_root(parent, a);
  b = find_root(parent, b);
  if (a == b) return;
  if (a < b) std::swap(a, b);
  parent[static_cast<std::size_t>(a)] = b;
}

struct Detection {
  std::vector<Run> runs;  // sorted by row, then by x
  std::vector<int> parent;
  std::int64_t detected = 0;  // pixels in the runs
  bool overflow = false;
};

// Threshold rows (9 level + 3 k noise, the box-sum threshold) at key rows every kKeyStep rows,
// linearly interpolated in between: the background is bilinear between mesh cell centres, so
// this is exact except within kKeyStep rows of a cell-centre row, where it smooths the kink.
constexpr int kKeyStep = 8;

void threshold_row(const BackgroundMap& background, int y, float k, float noise_floor,
                   std::vector<float>& level, std::vector<float>& noise, std::vector<float>& out) {
  background.fill_row(y, level.data(), noise.data());
  for (std::size_t x = 0; x < out.size(); ++x) {
    out[x] = 9.0f * level[x] + 3.0f * k * std::max(noise[x], noise_floor);
  }
}

// ---- The integer frames' pre-test (speed only: it never decides a detection) ----
// A 3x3 box sum in saturating 16-bit arithmetic (8 pixels per SSE2 instruction, no
// conversion to float) against a lower bound of the thresholds of the key block's rows.
// A pixel it passes is only a candidate: the exact test (the float comparison of the box
// sum with the row's threshold, as the full pass makes it) decides, so the detections are
// exactly those of the full pass. A saturated sum (65535) is always a candidate.

// Lower bounds, per column, of the thresholds of the rows from key row `lo` to key row
// `hi` (each row's threshold is lo plus up to 7 float additions of the slope: within a few
// ulps of the segment between them; the margin is 40 times that). False when a bound is
// negative or not finite: the block then takes the full pass.
bool threshold_bounds(const std::vector<float>& lo, const std::vector<float>& hi,
                      std::vector<std::uint16_t>& bound) {
  const std::size_t n = lo.size();
  int unusable = 0;
  std::size_t x = 0;
#if defined(__SSE2__)
  const __m128 sign = _mm_set1_ps(-0.0f), zero = _mm_setzero_ps();
  const __m128 relative = _mm_set1_ps(1e-5f), absolute = _mm_set1_ps(1e-3f);
  const __m128 top = _mm_set1_ps(65534.0f);
  const __m128i offset = _mm_set1_epi16(static_cast<short>(-32768));
  const __m128i offset32 = _mm_set1_epi32(32768);
  const auto bound4 = [&](std::size_t i) {
    const __m128 a = _mm_loadu_ps(lo.data() + i), b = _mm_loadu_ps(hi.data() + i);
    const __m128 sum_abs = _mm_add_ps(_mm_andnot_ps(sign, a), _mm_andnot_ps(sign, b));
    const __m128 margin = _mm_add_ps(_mm_mul_ps(relative, sum_abs), absolute);
    // min(b, a) is std::min(a, b); a NaN makes the bound NaN, hence unusable.
    const __m128 low = _mm_sub_ps(_mm_min_ps(b, a), margin);
    const __m128 v = _mm_min_ps(low, top);
    unusable |= _mm_movemask_ps(_mm_or_ps(_mm_cmpnge_ps(low, zero), _mm_cmpunord_ps(low, low)));
    // Truncation is the floor for v >= 0; 0..65534 minus 32768 fits a signed pack.
    return _mm_sub_epi32(_mm_cvttps_epi32(_mm_max_ps(v, zero)), offset32);
  };
  for (; x + 8 <= n; x += 8) {
    const __m128i packed = _mm_packs_epi32(bound4(x), bound4(x + 4));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(bound.data() + x), _mm_xor_si128(packed, offset));
  }
#endif
  for (; x < n; ++x) {
    const float margin = 1e-5f * (std::abs(lo[x]) + std::abs(hi[x])) + 1e-3f;
    const float low = std::min(lo[x], hi[x]) - margin;
    unusable |= !(low >= 0.0f) ? 1 : 0;
    // Truncation is the floor for low >= 0; a NaN or negative one (unusable) is clamped.
    bound[x] =
        static_cast<std::uint16_t>(static_cast<int>(std::max(0.0f, std::min(low, 65534.0f))));
  }
  return unusable == 0;
}

std::uint16_t saturating_add(std::uint16_t a, std::uint16_t b) {
  const unsigned s = static_cast<unsigned>(a) + b;
  return static_cast<std::uint16_t>(s > 65535u ? 65535u : s);
}

// col[x] = r0[x] + r1[x] + r2[x], saturating at 65535 (integer pixels only: float frames
// never take the pre-test).
template <typename T>
void column_sums_16(const T* r0, const T* r1, const T* r2, std::size_t n, std::uint16_t* col) {
  if constexpr (!std::is_integral_v<T>) {
    (void)r0, (void)r1, (void)r2, (void)n, (void)col;
  } else {
    std::size_t x = 0;
#if defined(__SSE2__)
    for (; x + 8 <= n; x += 8) {
      __m128i a, b, c;
      if constexpr (sizeof(T) == 1) {
        const __m128i zero = _mm_setzero_si128();
        a = _mm_unpacklo_epi8(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(r0 + x)), zero);
        b = _mm_unpacklo_epi8(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(r1 + x)), zero);
        c = _mm_unpacklo_epi8(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(r2 + x)), zero);
      } else {
        a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(r0 + x));
        b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(r1 + x));
        c = _mm_loadu_si128(reinterpret_cast<const __m128i*>(r2 + x));
      }
      _mm_storeu_si128(reinterpret_cast<__m128i*>(col + x),
                       _mm_adds_epu16(_mm_adds_epu16(a, b), c));
    }
#endif
    for (; x < n; ++x) col[x] = saturating_add(saturating_add(r0[x], r1[x]), r2[x]);
  }
}

// Bit i of bits[g] = 1 where pixel 8 g + i is a candidate: the saturating box sum of col
// exceeds bound. The edge columns repeat the edge pixel, as the full pass does. `bits` holds
// at least (n + 7) / 8 bytes; bits past n are 0.
void candidate_bits_16(const std::uint16_t* col, const std::uint16_t* bound, std::size_t n,
                       std::uint8_t* bits) {
  const auto box = [&](std::size_t x) {
    const std::size_t l = x > 0 ? x - 1 : 0, r = x + 1 < n ? x + 1 : n - 1;
    return saturating_add(saturating_add(col[l], col[x]), col[r]);
  };
  const auto scalar_group = [&](std::size_t g) {
    unsigned mask = 0;
    for (std::size_t i = 0; i < 8 && 8 * g + i < n; ++i) {
      mask |= (box(8 * g + i) > bound[8 * g + i] ? 1u : 0u) << i;
    }
    bits[g] = static_cast<std::uint8_t>(mask);
  };
  const std::size_t groups = (n + 7) / 8;
  std::size_t g = 0;
#if defined(__SSE2__)
  const __m128i zero = _mm_setzero_si128();
  if (groups > 0) scalar_group(g++);  // x = 0 reads the edge pixel twice
  for (; 8 * g + 9 <= n; ++g) {
    const std::size_t x = 8 * g;
    const __m128i l = _mm_loadu_si128(reinterpret_cast<const __m128i*>(col + x - 1));
    const __m128i m = _mm_loadu_si128(reinterpret_cast<const __m128i*>(col + x));
    const __m128i r = _mm_loadu_si128(reinterpret_cast<const __m128i*>(col + x + 1));
    const __m128i sum = _mm_adds_epu16(_mm_adds_epu16(l, m), r);
    const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(bound + x));
    // sum > b  <=>  sum - b (saturating) != 0
    const __m128i below = _mm_cmpeq_epi16(_mm_subs_epu16(sum, b), zero);
    const int below_bits = _mm_movemask_epi8(_mm_packs_epi16(below, zero)) & 0xFF;
    bits[g] = static_cast<std::uint8_t>(~below_bits & 0xFF);
  }
#endif
  for (; g < groups; ++g) scalar_group(g);
}

// The one pass over rows [y_begin, y_end) of the frame (all of them, or one strip; y_begin a
// multiple of kKeyStep): 3x3 box sum against the threshold (a 3x3 mean of independent
// pixels has noise / 3), runs of detected pixels, unions with the previous row's overlapping
// runs (8-connectivity). Integer frames take the pre-test above first (same detections).
// A strip computes exactly what the full pass computes for its rows: its first row is a key
// row (thresholds filled, not carried), and the rolling column sums of integer frames are
// exact, so restarting them gives the same sums. Stops with overflow once more than
// max_detected pixels are detected.
template <typename T>
Detection detect(const ImageView& image, const BackgroundMap& background, double k_sigma,
                 int y_begin, int y_end, std::int64_t max_detected) {
  const int w = image.width_px, h = image.height_px;
  const auto uw = static_cast<std::size_t>(w);
  std::vector<float> level(uw), noise(uw), key_hi(uw), threshold(uw), column(uw);
  std::vector<std::uint8_t> on(uw + 8, 0);
  constexpr bool kInteger = std::is_integral_v<T>;
  std::vector<std::uint16_t> col16(kInteger ? uw : 0), bound16(kInteger ? uw : 0);
  // Candidate bits, 8 pixels a byte, padded to whole 64-bit words (the padding stays 0).
  std::vector<std::uint8_t> bits(kInteger ? ((uw + 7) / 8 + 7) / 8 * 8 : 0, 0);
  bool pretest = false;  // the current key block takes the pre-test
  int column_row = -1;   // the row `column` holds the float column sums of
  Detection det;
  std::int64_t& detected = det.detected;
  std::size_t prev_begin = 0, prev_end = 0;
  const auto k = static_cast<float>(k_sigma);
  // The noise floor of integer data: quantisation alone gives 1/sqrt(12) ADU.
  const float noise_floor = image.type == PixelType::kF32 ? 0.0f : 0.2887f;
  int key_y = -1;
  std::vector<float> slope(uw);
  int previous_next = -1;
  for (int y = y_begin; y < y_end; ++y) {
    if (y / kKeyStep * kKeyStep != key_y) {
      key_y = y / kKeyStep * kKeyStep;
      const int key_next = std::min(h - 1, key_y + kKeyStep);
      // The previous key's far row is this key's near row: reuse it (one fill per key).
      if (key_y > 0 && key_y == previous_next) {
        threshold.swap(key_hi);
      } else {
        threshold_row(background, key_y, k, noise_floor, level, noise, threshold);
      }
      threshold_row(background, key_next, k, noise_floor, level, noise, key_hi);
      previous_next = key_next;
      const float inv_span = 1.0f / static_cast<float>(std::max(1, key_next - key_y));
      for (std::size_t x = 0; x < uw; ++x) slope[x] = (key_hi[x] - threshold[x]) * inv_span;
      // In a pre-tested block `threshold` stays at the key row's values: a candidate's
      // threshold is rebuilt by the same additions the full pass makes row by row.
      if constexpr (kInteger) pretest = threshold_bounds(threshold, key_hi, bound16);
    } else if (!pretest) {
      for (std::size_t x = 0; x < uw; ++x) threshold[x] += slope[x];
    }
    const T* r0 = image.row<T>(std::max(0, y - 1));
    const T* r1 = image.row<T>(y);
    const T* r2 = image.row<T>(std::min(h - 1, y + 1));
    const std::size_t row_begin = det.runs.size();
    const auto add_run = [&](std::size_t first, std::size_t last) {
      det.runs.push_back({y, static_cast<int>(first), static_cast<int>(last)});
      det.parent.push_back(static_cast<int>(det.runs.size() - 1));
      detected += static_cast<std::int64_t>(last - first + 1);
    };
    if (kInteger && pretest) {
      column_sums_16(r0, r1, r2, uw, col16.data());
      candidate_bits_16(col16.data(), bound16.data(), uw, bits.data());
      // The exact test of each candidate: the full pass's float box sum (exact: integers
      // below 2^24) against the full pass's threshold of this row. Runs are the maximal
      // stretches of consecutive pixels that pass it (a non-candidate never does).
      const int steps = y - key_y;
      const auto column_at = [&](std::size_t x) {
        return static_cast<float>(r0[x]) + static_cast<float>(r1[x]) + static_cast<float>(r2[x]);
      };
      const auto exact = [&](std::size_t x) {
        float t = threshold[x];
        for (int i = 0; i < steps; ++i) t += slope[x];
        const float c = column_at(x);
        const float left = x > 0 ? column_at(x - 1) : c;
        const float right = x + 1 < uw ? column_at(x + 1) : c;
        float box = 0.0f;
        if (w == 1) {
          box = c + c + c;
        } else if (x == 0) {
          box = c + c + right;
        } else if (x + 1 == uw) {
          box = left + c + c;
        } else {
          box = left + c + right;
        }
        return box > t;
      };
      bool open = false;
      std::size_t first = 0, last = 0;
      for (std::size_t g = 0; g < bits.size(); g += 8) {
        std::uint64_t word = 0;
        std::memcpy(&word, bits.data() + g, 8);
        while (word != 0) {
          const std::size_t x = 8 * g + static_cast<std::size_t>(std::countr_zero(word));
          word &= word - 1;
          if (!exact(x)) continue;
          if (open && x == last + 1) {
            last = x;
            continue;
          }
          if (open) add_run(first, last);
          open = true;
          first = last = x;
        }
      }
      if (open) add_run(first, last);
    } else {
      if (std::is_integral_v<T> && y > 0 && column_row == y - 1) {
        // Rolling 3-row column sums (exact in float for integer pixels: 3 x 65535 < 2^24).
        const T* gone = image.row<T>(std::max(0, y - 2));
        for (std::size_t x = 0; x < uw; ++x) {
          column[x] += static_cast<float>(r2[x]) - static_cast<float>(gone[x]);
        }
      } else {
        for (std::size_t x = 0; x < uw; ++x) {
          column[x] =
              static_cast<float>(r0[x]) + static_cast<float>(r1[x]) + static_cast<float>(r2[x]);
        }
      }
      column_row = y;
      // Box sums against the threshold into a byte mask (vectorised).
      const float left_edge = column[0] + column[0] + (w > 1 ? column[1] : column[0]);
      on[0] = left_edge > threshold[0] ? 1 : 0;
      for (std::size_t x = 1; x + 1 < uw; ++x) {
        on[x] = column[x - 1] + column[x] + column[x + 1] > threshold[x] ? 1 : 0;
      }
      if (w > 1) on[uw - 1] = column[uw - 2] + column[uw - 1] + column[uw - 1] > threshold[uw - 1];
      // Runs of the mask: a scan that skips 8 empty pixels at a time (almost every pixel of
      // a star field is below threshold).
      std::size_t x = 0;
      while (x < uw) {
        if (x + 8 <= uw) {
          std::uint64_t eight = 0;
          std::memcpy(&eight, on.data() + x, 8);
          if (eight == 0) {
            x += 8;
            continue;
          }
        }
        if (on[x] == 0) {
          ++x;
          continue;
        }
        const std::size_t start = x;
        while (x < uw && on[x] != 0) ++x;
        add_run(start, x - 1);
      }
    }
    if (detected > max_detected) {
      det.overflow = true;
      return det;
    }
    // Union with overlapping runs of the previous row (both lists are sorted by x).
    std::size_t p = prev_begin;
    for (std::size_t c = row_begin; c < det.runs.size(); ++c) {
      const Run& cur = det.runs[c];
      while (p < prev_end && det.runs[p].x1 < cur.x0 - 1) ++p;
      for (std::size_t q = p; q < prev_end && det.runs[q].x0 <= cur.x1 + 1; ++q) {
        unite(det.parent, static_cast<int>(c), static_cast<int>(q));
      }
    }
    prev_begin = row_begin;
    prev_end = det.runs.size();
  }
  return det;
}

template <typename T>
double pixel(const ImageView& image, int x, int y) {
  return static_cast<double>(image.row<T>(y)[x]);
}

double read_pixel(const ImageView& image, int x, int y) {
  switch (image.type) {
    case PixelType::kU8:
      return pixel<std::uint8_t>(image, x, y);
    case PixelType::kU16:
      return pixel<std::uint16_t>(image, x, y);
    case PixelType::kF32:
      return pixel<float>(image, x, y);
  }
  return 0.0;
}

struct Component {
  int area = 0;
  int x_min = std::numeric_limits<int>::max(), x_max = -1;
  int y_min = std::numeric_limits<int>::max(), y_max = -1;
  int peak_x = 0, peak_y = 0;
  double peak_raw = -std::numeric_limits<double>::infinity();
  int peak_count = 0;  // pixels equal to the peak value (a flat top is a saturated core)
  bool saturated = false;
};

// Flux fraction of the central pixel's direct neighbour relative to the central pixel, for a
// star centred on a pixel with a Gaussian PSF of sigma_px (1-D pixel integrals).
double neighbour_ratio(double sigma_px) {
  const double s = 0.70710678118654752440 / sigma_px;
  const double centre = std::erf(0.5 * s);
  const double next = 0.5 * (std::erf(1.5 * s) - std::erf(0.5 * s));
  return next / centre;
}

// Second-moment axis ratio of the patch pixels above 2 noise.
double elongation_of(const Patch& patch, double cx, double cy, double noise_adu) {
  double sum = 0.0, xx = 0.0, yy = 0.0, xy = 0.0;
  const double cut = 2.0 * noise_adu;
  for (int j = 0; j < patch.height_px; ++j) {
    for (int i = 0; i < patch.width_px; ++i) {
      const double v = patch.at(i, j);
      if (!(v > cut)) continue;
      const double dx = patch.x0_px + i - cx, dy = patch.y0_px + j - cy;
      sum += v;
      xx += v * dx * dx;
      yy += v * dy * dy;
      xy += v * dx * dy;
    }
  }
  if (!(sum > 0.0)) return 1.0;
  xx /= sum;
  yy /= sum;
  xy /= sum;
  const double mean = 0.5 * (xx + yy);
  const double diff = std::sqrt(0.25 * (xx - yy) * (xx - yy) + xy * xy);
  const double major = mean + diff, minor = mean - diff;
  // Each pixel adds 1/12 px^2 of variance (its own width); keep the ratio finite.
  return std::sqrt((major + 1.0 / 12.0) / (std::max(0.0, minor) + 1.0 / 12.0));
}

// Pixel positions (x, y).
using PixelList = std::vector<PixelIndex>;

// ---- The stages of extract_stars, in the order it runs them ----

// 1. Refuses an image or options extraction cannot work on (InputError naming the value).
void check_inputs(const ImageView& image, const ExtractOptions& options) {
  if (image.data == nullptr || image.width_px <= 0 || image.height_px <= 0) {
    throw InputError("extract: empty image (" + std::to_string(image.width_px) + " x " +
                     std::to_string(image.height_px) + " px)");
  }
  if (static_cast<std::int64_t>(image.width_px) * image.height_px > kMaxPixels) {
    throw InputError("extract: image of " + std::to_string(image.width_px) + " x " +
                     std::to_string(image.height_px) + " px exceeds 64 Mpixel");
  }
  if (image.stride_bytes < static_cast<std::size_t>(image.width_px) * bytes_per_pixel(image.type)) {
    throw InputError("extract: row stride " + std::to_string(image.stride_bytes) +
                     " bytes is shorter than a row");
  }
  if (!(options.threshold_sigma > 0.0) || !std::isfinite(options.threshold_sigma)) {
    throw_bad_value("threshold_sigma", options.threshold_sigma, "extract options", "must be > 0");
  }
  if (options.min_area_px < 1) {
    throw_bad_value("min_area_px", options.min_area_px, "extract options", "must be >= 1");
  }
  if (options.max_stars < 0) {
    throw_bad_value("max_stars", options.max_stars, "extract options", "must be >= 0");
  }
  if (options.psf_sigma_px < 0.0 || options.psf_sigma_px > 20.0) {
    throw_bad_value("psf_sigma_px", options.psf_sigma_px, "extract options", "must be in [0, 20]");
  }
  if (!(options.gain_e_per_adu >= 0.0)) {
    throw_bad_value("gain_e_per_adu", options.gain_e_per_adu, "extract options", "must be >= 0");
  }
  if (options.tile_rows_px < 0 || options.tile_rows_px % kKeyStep != 0) {
    throw_bad_value("tile_rows_px", options.tile_rows_px, "extract options",
                    "must be 0 (automatic) or a positive multiple of 8");
  }
}

// 2. Records the frame's median background and noise; false, with the reason, when there is
// nothing to extract against (no finite pixel, or no noise).
bool background_usable(const BackgroundMap& background, ExtractionResult& result) {
  result.background_adu = static_cast<double>(background.median_level());
  result.noise_adu = static_cast<double>(background.median_noise());
  if (!std::isfinite(result.background_adu) || !std::isfinite(result.noise_adu)) {
    result.reason = "no finite pixels: the background cannot be estimated";
    return false;
  }
  if (!(result.noise_adu > 0.0)) {
    result.reason =
        "flat frame: background noise is 0 ADU (all pixels equal, e.g. all zero or all "
        "saturated)";
    return false;
  }
  return true;
}

// 3. The detection pass for the image's pixel type, over rows [y_begin, y_end).
Detection detect_rows(const ImageView& image, const BackgroundMap& background, double k_sigma,
                      int y_begin, int y_end, std::int64_t max_detected) {
  switch (image.type) {
    case PixelType::kU8:
      return detect<std::uint8_t>(image, background, k_sigma, y_begin, y_end, max_detected);
    case PixelType::kU16:
      return detect<std::uint16_t>(image, background, k_sigma, y_begin, y_end, max_detected);
    case PixelType::kF32:
      return detect<float>(image, background, k_sigma, y_begin, y_end, max_detected);
  }
  return {};
}

// Appends strip `next` (the rows after those of `into`) to `into`: its runs and union-find
// links shifted by the runs already there, then the runs of the seam's two rows (into's
// last row y_seam - 1, next's first row y_seam) joined by the single pass's rule (overlap
// or diagonal contact). The runs stay in row order, so the components come out in the
// single pass's order.
void append_strip(Detection& into, const Detection& next, int y_seam) {
  const std::size_t offset = into.runs.size();
  std::size_t above = offset;  // first run of into's row y_seam - 1
  while (above > 0 && into.runs[above - 1].y == y_seam - 1) --above;
  into.runs.insert(into.runs.end(), next.runs.begin(), next.runs.end());
  for (const int p : next.parent) into.parent.push_back(p + static_cast<int>(offset));
  into.detected += next.detected;
  std::size_t p = above;
  for (std::size_t c = offset; c < into.runs.size() && into.runs[c].y == y_seam; ++c) {
    const Run& cur = into.runs[c];
    while (p < offset && into.runs[p].x1 < cur.x0 - 1) ++p;
    for (std::size_t q = p; q < offset && into.runs[q].x0 <= cur.x1 + 1; ++q) {
      unite(into.parent, static_cast<int>(c), static_cast<int>(q));
    }
  }
}

int tile_rows_of(const ExtractOptions& options) {
  return options.tile_rows_px > 0 ? options.tile_rows_px : 256;
}

// The detection over the whole frame: one pass, or strips run by `runner` and joined.
Detection detect_pixels(const ImageView& image, const BackgroundMap& background, double k_sigma,
                        const ExtractOptions& options, const TileRunner& runner) {
  const int h = image.height_px;
  const auto max_detected =
      static_cast<std::int64_t>(kMaxDetectedFraction * image.width_px * static_cast<double>(h));
  const int rows = tile_rows_of(options);
  const int strips = (h + rows - 1) / rows;
  if (!runner || strips <= 1) {
    return detect_rows(image, background, k_sigma, 0, h, max_detected);
  }
  std::vector<Detection> parts(static_cast<std::size_t>(strips));
  runner(strips, [&](int s) {
    parts[static_cast<std::size_t>(s)] = detect_rows(image, background, k_sigma, s * rows,
                                                     std::min(h, (s + 1) * rows), max_detected);
  });
  Detection det = std::move(parts[0]);
  for (int s = 1; s < strips && !det.overflow; ++s) {
    const Detection& part = parts[static_cast<std::size_t>(s)];
    det.overflow = part.overflow;
    append_strip(det, part, s * rows);
  }
  // The single pass stops as soon as its running count passes the bound: so does the sum.
  det.overflow = det.overflow || det.detected > max_detected;
  return det;
}

// Raw ADU at and above which a pixel is saturated: the option, else the ADC maximum of the
// bit depth (none for float data).
double saturation_adu_of(const ImageView& image, const ExtractOptions& options) {
  const int bit_depth =
      options.bit_depth > 0 ? options.bit_depth : (image.type == PixelType::kU8 ? 8 : 16);
  return options.saturation_adu > 0.0
             ? options.saturation_adu
             : (image.type == PixelType::kF32 ? std::numeric_limits<double>::infinity()
                                              : std::ldexp(1.0, bit_depth) - 1.0);
}

// 4. Components: root run -> component statistics over the raw pixels.
std::vector<Component> components_of(const ImageView& image, Detection& det, double saturation) {
  std::vector<int> component_of(det.runs.size(), -1);
  std::vector<Component> components;
  for (std::size_t r = 0; r < det.runs.size(); ++r) {
    const int root = find_root(det.parent, static_cast<int>(r));
    int& index = component_of[static_cast<std::size_t>(root)];
    if (index < 0) {
      index = static_cast<int>(components.size());
      components.emplace_back();
    }
    Component& c = components[static_cast<std::size_t>(index)];
    const Run& run = det.runs[r];
    c.area += run.x1 - run.x0 + 1;
    c.x_min = std::min(c.x_min, run.x0);
    c.x_max = std::max(c.x_max, run.x1);
    c.y_min = std::min(c.y_min, run.y);
    c.y_max = std::max(c.y_max, run.y);
    for (int x = run.x0; x <= run.x1; ++x) {
      const double v = read_pixel(image, x, run.y);
      if (v >= saturation) c.saturated = true;
      if (v > c.peak_raw) {
        c.peak_raw = v;
        c.peak_x = x;
        c.peak_y = run.y;
        c.peak_count = 1;
      } else if (v == c.peak_raw) {
        ++c.peak_count;
      }
    }
  }
  return components;
}

// What measuring each component needs of the frame.
struct FrameContext {
  const ImageView& image;
  const BackgroundMap& background;
  const ExtractOptions& options;
  double saturation_adu;       // raw ADU of a saturated pixel
  double sigma_guess_px;       // the PSF sigma assumed before a fit
  double min_neighbour_ratio;  // sharpness limit
  int base_half_px;            // half width of the measurement window of an unsaturated star
};

// What the measurement of one star knows of it, beyond its component.
struct StarWindow {
  double level_adu = 0.0;  // background under the peak
  double noise_adu = 0.0;  // background noise under the peak (>= 1/sqrt(12) ADU)
  int half_px = 0;         // half width of the measurement window
  bool saturated = false;
  double saturation_level_adu = 0.0;  // raw ADU from which a pixel carries no shape
  PixelList sharp_pixels;             // left out of every patch (with their 8 neighbours)
};

// Saturation below the ADC maximum (the full well, or a 12-bit sensor in 16-bit words) shows
// as a flat top: 5 or more pixels of the 5x5 around the peak within max(2 noise, 2 % of the
// peak) of it, far above the noise (50 sigma). An unsaturated star has at most 4 such pixels
// (centred on a pixel corner), for any PSF width. Returns whether it has a flat top, and
// lowers `saturation_level` to where the flat top begins.
bool has_flat_top(const ImageView& image, const Component& c, double peak_adu, double noise,
                  double& saturation_level) {
  if (!(peak_adu > 50.0 * noise)) return false;
  const double tolerance = std::max(2.0 * noise, 0.02 * peak_adu);
  int near_peak = 0;
  for (int dy = -2; dy <= 2; ++dy) {
    for (int dx = -2; dx <= 2; ++dx) {
      const int x = c.peak_x + dx, y = c.peak_y + dy;
      if (x < 0 || y < 0 || x >= image.width_px || y >= image.height_px) continue;
      near_peak += read_pixel(image, x, y) >= c.peak_raw - tolerance ? 1 : 0;
    }
  }
  const bool flat_top = near_peak >= 5;
  if (flat_top) saturation_level = std::min(saturation_level, c.peak_raw - tolerance);
  return flat_top;
}

// Hot pixel / cosmic ray: the weaker of the two neighbour pairs far below a PSF's. When the
// peak is sharp but the component holds more (a star next to a hot pixel), the next peak at
// least 2 px from every sharp pixel is tried (c's peak and the star's peak move to it).
// Returns whether the peak left is still sharp; every sharp peak found goes to sharp_pixels.
bool skip_sharp_peaks(const FrameContext& f, double level, double noise, Component& c, Star& star,
                      PixelList& sharp_pixels) {
  const ImageView& image = f.image;
  const double min_ratio = f.min_neighbour_ratio;
  auto is_sharp = [&](int px, int py, double peak_adu) {
    auto at = [&](int dx, int dy) {
      const int x = std::clamp(px + dx, 0, image.width_px - 1);
      const int y = std::clamp(py + dy, 0, image.height_px - 1);
      return read_pixel(image, x, y) - level;
    };
    const double pair_x = 0.5 * (at(-1, 0) + at(1, 0));
    const double pair_y = 0.5 * (at(0, -1) + at(0, 1));
    // 2 sigma of a pair mean is sqrt(2) noise: a genuine star passes at every SNR.
    return std::min(pair_x, pair_y) + std::sqrt(2.0) * noise < 0.5 * min_ratio * peak_adu;
  };
  bool sharp = false;
  for (int attempt = 0; attempt < 8; ++attempt) {
    if (!is_sharp(c.peak_x, c.peak_y, star.peak_adu)) break;
    sharp_pixels.push_back(PixelIndex{c.peak_x, c.peak_y});
    sharp = true;
    double best = 3.0 * noise;  // an alternative peak must stand 3 sigma above the sky
    int best_x = -1, best_y = -1;
    for (int y = c.y_min; y <= c.y_max; ++y) {
      for (int x = c.x_min; x <= c.x_max; ++x) {
        bool far = true;
        for (const PixelIndex& p : sharp_pixels) {
          far = far && std::max(std::abs(p.x - x), std::abs(p.y - y)) >= 2;
        }
        if (!far) continue;
        const double v = read_pixel(image, x, y) - level;
        if (v > best) {
          best = v;
          best_x = x;
          best_y = y;
        }
      }
    }
    if (best_x < 0) break;
    c.peak_x = best_x;
    c.peak_y = best_y;
    c.peak_raw = best + level;
    star.peak_adu = best;
    sharp = false;
  }
  return sharp;
}

// The measurement patch around (x, y): the sky-subtracted pixels of the window, the sharp
// pixels (and their 8 neighbours: a cosmic ray's track is wider than one pixel) left out.
Patch cut_masked_patch(const ImageView& image, int x, int y, int half, const StarWindow& w) {
  Patch p = cut_patch(image, x, y, half, static_cast<float>(w.level_adu));
  for (const PixelIndex& q : w.sharp_pixels) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int i = q.x + dx - p.x0_px, j = q.y + dy - p.y0_px;
        if (i < 0 || j < 0 || i >= p.width_px || j >= p.height_px) continue;
        p.value[static_cast<std::size_t>(j * p.width_px + i)] =
            std::numeric_limits<double>::quiet_NaN();
      }
    }
  }
  return p;
}

// Saturated pixels carry no shape information: leave them out of every estimate.
void mask_saturated(Patch& patch, const StarWindow& w) {
  const double limit = w.saturation_level_adu - w.level_adu;
  for (double& v : patch.value) {
    if (v >= limit) v = std::numeric_limits<double>::quiet_NaN();
  }
}

// The Gaussian PSF fit from the centre-of-gravity start; re-centred once when the star is
// off the window centre (`patch` is then the re-centred one), widened once when the PSF is
// wider than the guess. Edge flags go to `star`.
std::optional<PsfFit> fit_psf(const FrameContext& f, const Component& c, const StarWindow& w,
                              const std::optional<Centroid>& cog, double x_start, double y_start,
                              Patch& patch, Star& star) {
  const ImageView& image = f.image;
  const double gain = f.options.gain_e_per_adu;
  PsfFitStart start{x_start, y_start, cog ? std::max(cog->flux_adu, 1.0) : star.peak_adu * 6.0,
                    f.sigma_guess_px};
  std::optional<PsfFit> fit = fit_gaussian_psf(patch, start, w.noise_adu, gain);
  if (fit && (std::abs(fit->x_px - c.peak_x) > 1.5 || std::abs(fit->y_px - c.peak_y) > 1.5)) {
    // The star is off the window centre (a skewed component): re-centre and fit again.
    patch = cut_masked_patch(image, static_cast<int>(std::lround(fit->x_px)),
                             static_cast<int>(std::lround(fit->y_px)), w.half_px, w);
    if (patch.clipped) star.flags |= kFlagEdge;
    if (w.saturated) mask_saturated(patch, w);
    start = {fit->x_px, fit->y_px, fit->flux_adu, fit->sigma_px};
    fit = fit_gaussian_psf(patch, start, w.noise_adu, gain);
  }
  if (fit && 3.0 * fit->sigma_px > w.half_px + 0.5 && w.half_px < 20) {
    // The PSF is wider than the guess: widen the window to 3 fitted sigma and fit again.
    const int wider = std::min(20, static_cast<int>(std::ceil(3.0 * fit->sigma_px)));
    Patch wide = cut_masked_patch(image, static_cast<int>(std::lround(fit->x_px)),
                                  static_cast<int>(std::lround(fit->y_px)), wider, w);
    if (wide.clipped) star.flags |= kFlagEdge;
    if (auto refit = fit_gaussian_psf(wide, {fit->x_px, fit->y_px, fit->flux_adu, fit->sigma_px},
                                      w.noise_adu, gain)) {
      fit = refit;
    }
  }
  return fit;
}

// A Gaussian fit's photon-noise terms when the gain is unknown (centroid.hpp, PsfFit): what
// the frame-level gain estimate (photon noise without the gain, below) needs of each star.
struct StarPhoton {
  double x_var_px2_e_per_adu = 0.0;
  double y_var_px2_e_per_adu = 0.0;
  double chi2_e_per_adu = 0.0;      // mean chi-square excess per unit 1 / gain
  double chi2_raw_e_per_adu = 0.0;  // its variance's terms (PsfFit)
  double chi2_var_e2_per_adu2 = 0.0;
  double chi2_excess = 0.0;  // chi-square - the median of its distribution without photons
  int dof = 0;
};

// The median of a chi-square of k degrees of freedom, k (1 - 2 / (9 k))^3 (Wilson-Hilferty;
// ~k - 2/3): the gain estimate is a median, so the excess is taken from the median.
double chi2_median(int k) {
  const double c = 1.0 - 2.0 / (9.0 * k);
  return k * c * c * c;
}

// The star's position by the configured method, falling back to the windowed centroid and
// then the centre of gravity; false when none gives one.
bool measure_position(const FrameContext& f, const Component& c, const StarWindow& w,
                      const std::optional<Centroid>& cog, double x_start, double y_start,
                      Patch& patch, Star& star, StarPhoton& photon) {
  const ImageView& image = f.image;
  const ExtractOptions& options = f.options;
  // The 2-D fit needs the star's profile in both axes: not on a frame 1 or 2 pixels thin.
  const bool fit_possible = image.width_px >= 3 && image.height_px >= 3;
  if (options.method == CentroidMethod::kGaussianFit && fit_possible) {
    if (const std::optional<PsfFit> fit = fit_psf(f, c, w, cog, x_start, y_start, patch, star)) {
      star.x_px = fit->x_px;
      star.y_px = fit->y_px;
      star.x_err_px = fit->x_err_px;
      star.y_err_px = fit->y_err_px;
      star.flux_adu = fit->flux_adu;
      star.flux_err_adu = fit->flux_err_adu;
      star.fwhm_px = kFwhmPerSigma * fit->sigma_px;
      star.detection_snr = fit->flux_adu / fit->flux_err_background_adu;
      photon = {fit->x_photon_var_px2_e_per_adu,
                fit->y_photon_var_px2_e_per_adu,
                fit->photon_chi2_e_per_adu,
                fit->photon_chi2_raw_e_per_adu,
                fit->photon_chi2_var_e2_per_adu2,
                fit->chi2 - chi2_median(fit->dof),
                fit->dof};
      return true;
    }
    star.flags |= kFlagFitFailed;
  }
  if (options.method != CentroidMethod::kCentreOfGravity) {
    // Window sigma: the PSF's, widened by the pixel (sigma^2 + 1/12).
    const double sigma_w = std::sqrt(f.sigma_guess_px * f.sigma_guess_px + 1.0 / 12.0);
    if (auto win = windowed_centroid(patch, x_start, y_start, sigma_w)) {
      star.x_px = win->x_px;
      star.y_px = win->y_px;
      return true;
    }
  }
  if (cog) {
    star.x_px = cog->x_px;
    star.y_px = cog->y_px;
    return true;
  }
  return false;
}

// Aperture flux and its noise for the non-fit methods: the patch sum.
void set_aperture_flux(const FrameContext& f, const std::optional<Centroid>& cog,
                       const Patch& patch, double noise, Star& star) {
  const double flux = cog ? cog->flux_adu : star.peak_adu;
  const double gain = f.options.gain_e_per_adu;
  const double photon = gain > 0.0 ? std::max(0.0, flux) / gain : 0.0;
  star.flux_adu = flux;
  const double background_err2 = static_cast<double>(patch.value.size()) * noise * noise;
  star.flux_err_adu = std::sqrt(photon + background_err2);
  star.detection_snr = flux / std::sqrt(background_err2);
  star.fwhm_px = kFwhmPerSigma * f.sigma_guess_px;
}

// Why a component gives no star.
enum class Rejection { kNone, kSmall, kSharp, kElongated, kUnmeasurable };

struct ComponentOutcome {
  Rejection rejection = Rejection::kNone;
  Star star;                    // when rejection is kNone
  StarPhoton photon;            // its fit's photon terms (gain unknown, Gaussian fit)
  int sharp_peaks_skipped = 0;  // sharp peaks passed over for a real one (counted as sharp)
};

// 5. One component -> one star (or why not): saturation, sharpness, window, elongation,
// position and flux.
ComponentOutcome measure_component(const FrameContext& f, Component c) {
  ComponentOutcome out;
  if (c.area < f.options.min_area_px) {
    out.rejection = Rejection::kSmall;
    return out;
  }
  const ImageView& image = f.image;
  const ExtractOptions& options = f.options;
  Star& star = out.star;
  star.area_px = c.area;
  StarWindow w;
  w.level_adu = static_cast<double>(f.background.level_at(c.peak_x, c.peak_y));
  w.noise_adu = std::max(0.2887, static_cast<double>(f.background.noise_at(c.peak_x, c.peak_y)));
  const double level = w.level_adu, noise = w.noise_adu;
  star.background_adu = level;
  star.peak_adu = c.peak_raw - level;
  w.saturation_level_adu = f.saturation_adu;
  const bool flat_top = has_flat_top(image, c, star.peak_adu, noise, w.saturation_level_adu);
  w.saturated = c.saturated || flat_top;
  if (w.saturated) star.flags |= kFlagSaturated;

  const bool sharp = !w.saturated && skip_sharp_peaks(f, level, noise, c, star, w.sharp_pixels);
  out.sharp_peaks_skipped = static_cast<int>(w.sharp_pixels.size()) - (sharp ? 1 : 0);
  if (sharp) {
    star.flags |= kFlagSharp;
    if (!options.keep_rejected) {
      out.rejection = Rejection::kSharp;
      return out;
    }
  }

  const int extent = std::max(c.x_max - c.x_min, c.y_max - c.y_min) / 2 + 2;
  // The window follows the PSF (3 sigma holds all but ~1 % of the position information);
  // a saturated star, whose core is left out, gets its whole component.
  w.half_px = w.saturated ? std::clamp(extent, f.base_half_px, 20) : f.base_half_px;
  Patch patch = cut_masked_patch(image, c.peak_x, c.peak_y, w.half_px, w);
  if (patch.clipped) star.flags |= kFlagEdge;
  if (w.saturated) mask_saturated(patch, w);
  std::optional<Centroid> cog = centre_of_gravity(patch);
  const double x_start = cog ? cog->x_px : c.peak_x;
  const double y_start = cog ? cog->y_px : c.peak_y;
  star.elongation = elongation_of(patch, x_start, y_start, noise);
  // (Not on frames 1 or 2 pixels thin, where every blob is a line.)
  if (star.elongation > options.max_elongation && star.peak_adu > 10.0 * noise &&
      image.width_px >= 3 && image.height_px >= 3) {
    star.flags |= kFlagElongated;
    if (!options.keep_rejected) {
      out.rejection = Rejection::kElongated;
      return out;
    }
  }

  if (!measure_position(f, c, w, cog, x_start, y_start, patch, star, out.photon)) {
    out.rejection = Rejection::kUnmeasurable;
    return out;
  }
  if (star.flux_err_adu <= 0.0) set_aperture_flux(f, cog, patch, noise, star);
  star.snr = star.flux_adu / star.flux_err_adu;
  if (!w.saturated) {
    // The template: the given PSF, else the star's own fitted width (clamped there).
    const double sigma_px = options.psf_sigma_px > 0.0 ? options.psf_sigma_px
                            : star.fwhm_px > 0.0       ? star.fwhm_px / kFwhmPerSigma
                                                       : f.sigma_guess_px;
    star.psf_over_pixel_chi2 =
        psf_over_pixel_chi2(image, star.x_px, star.y_px, level, noise, sigma_px, f.saturation_adu);
  }
  return out;
}

// 6. Photon noise without the gain. The fit's errors with background-only weights leave out
// the star's own photon noise, 1.2x (variance 1.45x) for a star of 220 e- on the hard set's
// 1 ADU background and 4.5x at 9200 e- (docs/image-and-extraction.md): the attitude's
// covariance then comes from the residuals alone (FrameSolver's variance factor), which is
// right on average but not frame by frame (a variance from 10-20 residuals). The gain is
// the one unknown of that noise, and the fits measure it: each star's chi-square exceeds
// its degrees of freedom by photon_chi2 / g on average (centroid.hpp), with a variance of
// about 2 dof + 4 raw / g + 2 var / g^2 (a bright star's chi-square is photon-limited too:
// it tells g to ~40 %, not better however bright). So 1 / g is the weighted median of the
// stars' excess / photon_chi2 with inverse-variance weights (once with the weights of
// 1 / g = 0, then with those of that first estimate), over the stars that pass the shape
// test unflagged at detection SNR >= 10; the median because a hot pixel or a neighbour inside a
// star's window inflates its chi-square, and such stars are a minority. Each star's centroid
// variance then gets its photon term / g. Only the positions' errors: the flux error, and so snr,
// stay background-only. Returns the gain estimate (e-/ADU), 0 when no star tells it.
double weighted_median(std::vector<std::pair<double, double>>& value_weight) {
  std::sort(value_weight.begin(), value_weight.end());
  double total = 0.0;
  for (const auto& vw : value_weight) total += vw.second;
  double cumulative = 0.0;
  for (const auto& vw : value_weight) {
    cumulative += vw.second;
    if (cumulative >= 0.5 * total) return vw.first;
  }
  return value_weight.empty() ? 0.0 : value_weight.back().first;
}

double add_photon_noise(std::vector<Star>& stars, const std::vector<StarPhoton>& photon) {
  // Detections fainter than this tell nothing of g (at SNR 10 on the hard set the photon
  // excess is ~0.5 sigma of a star's chi-square) and are often noise peaks or hot pixels
  // that passed the shape test, whose fits over- or underfit the noise.
  constexpr double kMinPhotonSnr = 10.0;
  std::vector<const StarPhoton*> usable;
  for (std::size_t i = 0; i < stars.size(); ++i) {
    const Star& s = stars[i];
    const StarPhoton& p = photon[i];
    if (s.flags != 0 || !(s.psf_over_pixel_chi2 > 0.0) || p.dof <= 0 || !(p.chi2_e_per_adu > 0.0) ||
        s.detection_snr < kMinPhotonSnr)
      continue;
    usable.push_back(&p);
  }
  if (usable.empty()) return 0.0;
  double inv_gain = 0.0;
  std::vector<std::pair<double, double>> ratio_weight;  // (excess / photon_chi2, weight)
  for (int pass = 0; pass < 2; ++pass) {
    const double r = std::max(0.0, inv_gain);
    ratio_weight.clear();
    for (const StarPhoton* p : usable) {
      const double variance =
          2.0 * p->dof + 4.0 * r * p->chi2_raw_e_per_adu + 2.0 * r * r * p->chi2_var_e2_per_adu2;
      ratio_weight.emplace_back(p->chi2_excess / p->chi2_e_per_adu,
                                p->chi2_e_per_adu * p->chi2_e_per_adu / variance);
    }
    inv_gain = weighted_median(ratio_weight);
  }
  if (!(inv_gain > 0.0)) return 0.0;
  for (std::size_t i = 0; i < stars.size(); ++i) {
    Star& s = stars[i];
    const StarPhoton& p = photon[i];
    s.x_err_px = std::sqrt(s.x_err_px * s.x_err_px + inv_gain * p.x_var_px2_e_per_adu);
    s.y_err_px = std::sqrt(s.y_err_px * s.y_err_px + inv_gain * p.y_var_px2_e_per_adu);
  }
  return 1.0 / inv_gain;
}

// 7. Brightest first, at most max_stars; the reason when none is left.
void finish(const ExtractOptions& options, ExtractionResult& result) {
  std::sort(result.stars.begin(), result.stars.end(),
            [](const Star& a, const Star& b) { return a.flux_adu > b.flux_adu; });
  if (options.max_stars > 0 && result.stars.size() > static_cast<std::size_t>(options.max_stars)) {
    result.stars.resize(static_cast<std::size_t>(options.max_stars));
  }
  if (result.stars.empty() && result.reason.empty()) {
    result.reason = result.components == 0 ? "no pixel above the threshold"
                                           : "no component passed the rejection tests";
  }
}

}  // namespace

std::string describe_flags(std::uint32_t flags) {
  std::string out;
  auto add = [&](std::uint32_t bit, const char* name) {
    if ((flags & bit) == 0) return;
    if (!out.empty()) out += '|';
    out += name;
  };
  add(kFlagSaturated, "saturated");
  add(kFlagEdge, "edge");
  add(kFlagElongated, "elongated");
  add(kFlagSharp, "sharp");
  add(kFlagFitFailed, "fit-failed");
  return out;
}

ExtractionResult extract_stars(const ImageView& image, const ExtractOptions& options) {
  return extract_stars(image, options, TileRunner{});
}

ExtractionResult extract_stars(const ImageView& image, const ExtractOptions& options,
                               const TileRunner& runner) {
  check_inputs(image, options);
  ExtractionResult result;
  result.width_px = image.width_px;
  result.height_px = image.height_px;
  const BackgroundMap background = estimate_background(image, options.background, runner);
  if (!background_usable(background, result)) return result;

  Detection det = detect_pixels(image, background, options.threshold_sigma, options, runner);
  if (det.overflow) {
    result.reason =
        "more than 20 % of the pixels are above the threshold: not a star field "
        "at this threshold";
    return result;
  }
  const double saturation = saturation_adu_of(image, options);
  const std::vector<Component> components = components_of(image, det, saturation);
  result.components = static_cast<int>(components.size());

  const double sigma_guess = options.psf_sigma_px > 0.0 ? options.psf_sigma_px : 1.0;
  // Sharpness limit: a real star's neighbour/centre ratio is at least that of the narrowest
  // PSF considered (0.7 px unless told); a hot pixel or cosmic ray has ~0.
  const FrameContext frame{image,
                           background,
                           options,
                           saturation,
                           sigma_guess,
                           neighbour_ratio(std::min(0.7, sigma_guess)),
                           std::max(3, static_cast<int>(std::ceil(3.0 * sigma_guess)))};
  // Each component is measured on its own (the pieces a runner may spread); the outcomes
  // are then counted in component order, as the single pass counts them.
  std::vector<ComponentOutcome> outcomes(components.size());
  const auto measure = [&](int i) {
    const auto u = static_cast<std::size_t>(i);
    outcomes[u] = measure_component(frame, components[u]);
  };
  if (runner && components.size() > 1) {
    runner(static_cast<int>(components.size()), measure);
  } else {
    for (std::size_t i = 0; i < components.size(); ++i) measure(static_cast<int>(i));
  }
  std::vector<StarPhoton> photon;  // of each star kept, for the photon noise without the gain
  for (const ComponentOutcome& out : outcomes) {
    result.rejected_sharp += out.sharp_peaks_skipped;
    switch (out.rejection) {
      case Rejection::kNone:
        result.stars.push_back(out.star);
        photon.push_back(out.photon);
        break;
      case Rejection::kSmall:
        ++result.rejected_small;
        break;
      case Rejection::kSharp:
        ++result.rejected_sharp;
        break;
      case Rejection::kElongated:
        ++result.rejected_elongated;
        break;
      case Rejection::kUnmeasurable:
        ++result.rejected_unmeasurable;
        break;
    }
  }
  if (!(options.gain_e_per_adu > 0.0)) {
    result.gain_estimate_e_per_adu = add_photon_noise(result.stars, photon);
  }
  finish(options, result);
  return result;
}

}  // namespace startrack::image
