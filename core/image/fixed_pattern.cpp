#include "core/image/fixed_pattern.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/common/input_error.hpp"

namespace startrack::image {

namespace {

constexpr double kScoreFull = 65535.0;

std::string size_text(int width_px, int height_px) {
  return std::to_string(width_px) + " x " + std::to_string(height_px) + " px";
}

// Row y of any view as floats into `out`.
void load_row(const ImageView& v, int y, std::vector<float>& out) {
  out.resize(static_cast<std::size_t>(v.width_px));
  switch (v.type) {
    case PixelType::kU8: {
      const std::uint8_t* r = v.row<std::uint8_t>(y);
      for (int x = 0; x < v.width_px; ++x) out[static_cast<std::size_t>(x)] = r[x];
      break;
    }
    case PixelType::kU16: {
      const std::uint16_t* r = v.row<std::uint16_t>(y);
      for (int x = 0; x < v.width_px; ++x) out[static_cast<std::size_t>(x)] = r[x];
      break;
    }
    case PixelType::kF32: {
      const float* r = v.row<float>(y);
      for (int x = 0; x < v.width_px; ++x) out[static_cast<std::size_t>(x)] = r[x];
      break;
    }
  }
}

}  // namespace

void validate(const FixedPatternOptions& o) {
  if (!(o.threshold_sigma > 0.0) || !std::isfinite(o.threshold_sigma)) {
    throw_bad_value("fixed-pattern threshold_sigma", o.threshold_sigma, "options", "must be > 0");
  }
  if (!(o.min_excess_adu >= 0.0) || !std::isfinite(o.min_excess_adu)) {
    throw_bad_value("fixed-pattern min_excess_adu", o.min_excess_adu, "options", "must be >= 0");
  }
  if (o.time_constant_frames < 2) {
    throw_bad_value("fixed-pattern time_constant_frames", o.time_constant_frames, "options",
                    "must be >= 2");
  }
  if (!(o.flag_score > 0.0 && o.flag_score < 1.0)) {
    throw_bad_value("fixed-pattern flag_score", o.flag_score, "options", "must be in (0, 1)");
  }
}

FixedPatternMap::FixedPatternMap(int width_px, int height_px, FixedPatternOptions options)
    : width_px_(width_px), height_px_(height_px), options_(options) {
  validate(options_);
  if (width_px < 3 || height_px < 3) {
    throw InputError("fixed-pattern map of " + size_text(width_px, height_px) +
                     ": at least 3 x 3 px");
  }
  scores_.assign(static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px), 0);
}

FixedPatternMap FixedPatternMap::from_scores(int width_px, int height_px, std::uint64_t frames_fed,
                                             std::vector<std::uint16_t> scores,
                                             FixedPatternOptions options) {
  FixedPatternMap map(width_px, height_px, options);
  if (scores.size() != map.scores_.size()) {
    throw InputError("fixed-pattern map: " + std::to_string(scores.size()) + " scores for " +
                     size_text(width_px, height_px));
  }
  map.scores_ = std::move(scores);
  map.frames_fed_ = frames_fed;
  return map;
}

double adjacent_difference_noise_adu(const ImageView& v) {
  std::vector<float> row;
  std::vector<float> diffs;
  const int step = std::max(1, v.height_px / 64);
  for (int y = 0; y < v.height_px; y += step) {
    load_row(v, y, row);
    for (int x = 0; x + 1 < v.width_px; ++x) {
      const float d =
          std::abs(row[static_cast<std::size_t>(x) + 1] - row[static_cast<std::size_t>(x)]);
      if (std::isfinite(d)) diffs.push_back(d);
    }
  }
  if (diffs.empty()) return 0.0;
  const auto mid = diffs.begin() + static_cast<std::ptrdiff_t>(diffs.size() / 2);
  std::nth_element(diffs.begin(), mid, diffs.end());
  return 1.4826 * static_cast<double>(*mid) / std::sqrt(2.0);
}

void FixedPatternMap::update(const ImageView& frame) {
  if (frame.width_px != width_px_ || frame.height_px != height_px_) {
    throw InputError("fixed-pattern map of " + size_text(width_px_, height_px_) +
                     " fed a frame of " + size_text(frame.width_px, frame.height_px));
  }
  last_noise_adu_ = adjacent_difference_noise_adu(frame);
  const float threshold_adu = static_cast<float>(
      std::max(options_.threshold_sigma * last_noise_adu_, options_.min_excess_adu));
  const int shift_tau = options_.time_constant_frames;
  std::vector<float> above, here, below;
  load_row(frame, 0, here);
  load_row(frame, 1, below);
  for (int y = 1; y + 1 < height_px_; ++y) {
    std::swap(above, here);
    std::swap(here, below);
    load_row(frame, y + 1, below);
    std::uint16_t* s =
        scores_.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width_px_);
    for (int x = 1; x + 1 < width_px_; ++x) {
      const std::size_t i = static_cast<std::size_t>(x);
      const float neighbours = 0.25f * (above[i] + below[i] + here[i - 1] + here[i + 1]);
      const bool bright = here[i] - neighbours > threshold_adu;  // false for NaN
      const int target = bright ? 65535 : 0;
      // s += (target - s) / tau, rounded towards the target so a score can reach 0 and 1.
      const int delta = target - static_cast<int>(s[x]);
      int step = delta / shift_tau;
      if (step == 0 && delta != 0) step = delta > 0 ? 1 : -1;
      s[x] = static_cast<std::uint16_t>(static_cast<int>(s[x]) + step);
    }
  }
  ++frames_fed_;
}

double FixedPatternMap::score(int x, int y) const {
  return scores_[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_px_) +
                 static_cast<std::size_t>(x)] /
         kScoreFull;
}

bool FixedPatternMap::flagged(int x, int y) const {
  return score(x, y) >= options_.flag_score;
}

int FixedPatternMap::flagged_count() const {
  const auto limit = static_cast<std::uint16_t>(std::ceil(options_.flag_score * kScoreFull));
  return static_cast<int>(
      std::count_if(scores_.begin(), scores_.end(), [&](std::uint16_t s) { return s >= limit; }));
}

PixelMask FixedPatternMap::mask() const {
  const auto limit = static_cast<std::uint16_t>(std::ceil(options_.flag_score * kScoreFull));
  std::vector<std::uint8_t> flags(scores_.size());
  for (std::size_t i = 0; i < scores_.size(); ++i) flags[i] = scores_[i] >= limit ? 1 : 0;
  return mask_from_bitmap(width_px_, height_px_, std::move(flags));
}

}  // namespace startrack::image
