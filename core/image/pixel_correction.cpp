#include "core/image/pixel_correction.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

#include "core/common/input_error.hpp"

namespace startrack::image {

namespace {

// Pixel (x, y) of any view as a double.
double value_at(const ImageView& v, int x, int y) {
  switch (v.type) {
    case PixelType::kU8:
      return v.row<std::uint8_t>(y)[x];
    case PixelType::kU16:
      return v.row<std::uint16_t>(y)[x];
    case PixelType::kF32:
      return v.row<float>(y)[x];
  }
  return 0.0;
}

std::string size_text(int width_px, int height_px) {
  return std::to_string(width_px) + " x " + std::to_string(height_px) + " px";
}

std::string pixel_text(int x, int y, double value) {
  std::ostringstream s;
  s << "pixel (x " << x << ", y " << y << ") = " << value;
  return s.str();
}

std::string depth_text(int bit_depth) {
  return bit_depth == 32 ? std::string("float") : std::to_string(bit_depth) + "-bit";
}

// The frame as floats, each value checked by `check` (which throws).
template <typename Check>
Raster<float> checked_raster(const CalibrationFrameInput& in, Check check) {
  if (in.pixels.data == nullptr || in.pixels.width_px <= 0 || in.pixels.height_px <= 0) {
    throw InputError(in.source + ": empty image");
  }
  Raster<float> out(in.pixels.width_px, in.pixels.height_px);
  for (int y = 0; y < in.pixels.height_px; ++y) {
    float* row = out.row(y);
    for (int x = 0; x < in.pixels.width_px; ++x) {
      const double v = value_at(in.pixels, x, y);
      check(x, y, v);
      row[x] = static_cast<float>(v);
    }
  }
  return out;
}

template <typename T>
void mask_typed(Image& frame, const PixelMask& mask) {
  const int w = frame.width_px();
  const int h = frame.height_px();
  // Replacement values are computed from the frame as it was, then written.
  std::vector<T> replaced(mask.pixels.size());
  T neighbours[8];
  for (std::size_t i = 0; i < mask.pixels.size(); ++i) {
    const PixelIndex p = mask.pixels[i];
    int n = 0;
    for (int dy = -1; dy <= 1; ++dy) {
      const int y = p.y + dy;
      if (y < 0 || y >= h) continue;
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = p.x + dx;
        if ((dx == 0 && dy == 0) || x < 0 || x >= w || mask.at(x, y)) continue;
        neighbours[n++] = frame.at<T>(y, x);
      }
    }
    if (n == 0) {
      replaced[i] = frame.at<T>(p.y, p.x);
      continue;
    }
    std::nth_element(neighbours, neighbours + n / 2, neighbours + n);
    replaced[i] = neighbours[n / 2];
  }
  for (std::size_t i = 0; i < mask.pixels.size(); ++i) {
    frame.at<T>(mask.pixels[i].y, mask.pixels[i].x) = replaced[i];
  }
}

}  // namespace

DarkFlat make_dark_flat(const CalibrationFrameInput* dark, const CalibrationFrameInput* flat) {
  DarkFlat out;
  if (dark != nullptr) {
    out.dark_adu = checked_raster(*dark, [&](int x, int y, double v) {
      if (!std::isfinite(v) || v < 0.0) {
        throw InputError("dark frame " + dark->source + ": " + pixel_text(x, y, v) +
                         " (must be finite and >= 0 ADU)");
      }
    });
    out.dark_source = dark->source;
    out.dark_bit_depth = dark->pixels.type == PixelType::kF32 ? 0 : dark->bit_depth;
    std::vector<float> sorted = out.dark_adu.values();
    const auto mid = sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2);
    std::nth_element(sorted.begin(), mid, sorted.end());
    out.dark_median_adu = *mid;
    out.width_px = dark->pixels.width_px;
    out.height_px = dark->pixels.height_px;
  }
  if (flat != nullptr) {
    Raster<float> values = checked_raster(*flat, [&](int x, int y, double v) {
      if (!std::isfinite(v) || !(v > 0.0)) {
        throw InputError("flat frame " + flat->source + ": " + pixel_text(x, y, v) +
                         " (must be finite and > 0)");
      }
    });
    if (dark != nullptr &&
        (values.width_px() != out.width_px || values.height_px() != out.height_px)) {
      throw InputError("flat frame " + flat->source + " is " +
                       size_text(values.width_px(), values.height_px()) + ", the dark frame " +
                       dark->source + " " + size_text(out.width_px, out.height_px));
    }
    std::vector<float> sorted = values.values();
    std::nth_element(sorted.begin(),
                     sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    const float median = sorted[sorted.size() / 2];
    for (int y = 0; y < values.height_px(); ++y) {
      float* row = values.row(y);
      for (int x = 0; x < values.width_px(); ++x) row[x] /= median;
    }
    out.flat_gain = std::move(values);
    out.flat_source = flat->source;
    out.flat_median_adu = median;
    out.width_px = out.flat_gain.width_px();
    out.height_px = out.flat_gain.height_px();
  }
  return out;
}

void check_frame_matches(const DarkFlat& c, int width_px, int height_px, int bit_depth) {
  if (c.empty()) return;
  if (width_px != c.width_px || height_px != c.height_px) {
    const bool dark = !c.dark_adu.empty();
    throw InputError((dark ? "dark frame " + c.dark_source : "flat frame " + c.flat_source) +
                     " is " + size_text(c.width_px, c.height_px) + ", the frame " +
                     size_text(width_px, height_px));
  }
  if (c.dark_adu.empty()) return;
  if (c.dark_bit_depth != 0 && c.dark_bit_depth != bit_depth) {
    throw InputError("dark frame " + c.dark_source + " is " + depth_text(c.dark_bit_depth) +
                     ", the frame " + depth_text(bit_depth) +
                     " (an integer dark must have the frames' bit depth; a float dark any)");
  }
  if (bit_depth == 8 || bit_depth == 16) {
    const double full_adu = std::ldexp(1.0, bit_depth) - 1.0;
    for (int y = 0; y < c.height_px; ++y) {
      const float* row = c.dark_adu.row(y);
      for (int x = 0; x < c.width_px; ++x) {
        if (static_cast<double>(row[x]) > full_adu) {
          throw InputError("dark frame " + c.dark_source + ": " + pixel_text(x, y, row[x]) +
                           " ADU is above the " + depth_text(bit_depth) + " frame's range 0.." +
                           std::to_string(static_cast<long>(full_adu)));
        }
      }
    }
  }
}

Image apply_dark_flat(const ImageView& frame, int bit_depth, const DarkFlat& c) {
  check_frame_matches(c, frame.width_px, frame.height_px, bit_depth);
  const bool integer = frame.type != PixelType::kF32;
  const int depth = bit_depth > 0 ? bit_depth : (frame.type == PixelType::kU8 ? 8 : 16);
  const float full_adu = integer ? static_cast<float>(std::ldexp(1.0, depth) - 1.0) : 0.0f;
  const float pedestal_adu = integer ? static_cast<float>(c.dark_median_adu) : 0.0f;
  Image out(frame.width_px, frame.height_px, frame.type);
  const bool dark = !c.dark_adu.empty();
  const bool flat = !c.flat_gain.empty();
  std::vector<float> row(static_cast<std::size_t>(frame.width_px));
  for (int y = 0; y < frame.height_px; ++y) {
    for (int x = 0; x < frame.width_px; ++x) {
      row[static_cast<std::size_t>(x)] = static_cast<float>(value_at(frame, x, y));
    }
    const float* d = dark ? c.dark_adu.row(y) : nullptr;
    const float* f = flat ? c.flat_gain.row(y) : nullptr;
    for (int x = 0; x < frame.width_px; ++x) {
      const float raw = row[static_cast<std::size_t>(x)];
      float v = raw;
      if (d != nullptr) v -= d[x];
      if (f != nullptr) v /= f[x];
      row[static_cast<std::size_t>(x)] = v + pedestal_adu;
      if (integer) {
        row[static_cast<std::size_t>(x)] =
            raw >= full_adu ? full_adu : std::clamp(std::round(v + pedestal_adu), 0.0f, full_adu);
      }
    }
    switch (frame.type) {
      case PixelType::kU8: {
        std::uint8_t* to = out.row<std::uint8_t>(y);
        for (int x = 0; x < frame.width_px; ++x) {
          to[x] = static_cast<std::uint8_t>(row[static_cast<std::size_t>(x)]);
        }
        break;
      }
      case PixelType::kU16: {
        std::uint16_t* to = out.row<std::uint16_t>(y);
        for (int x = 0; x < frame.width_px; ++x) {
          to[x] = static_cast<std::uint16_t>(row[static_cast<std::size_t>(x)]);
        }
        break;
      }
      case PixelType::kF32:
        std::copy(row.begin(), row.end(), out.row<float>(y));
        break;
    }
  }
  return out;
}

PixelMask mask_from_bitmap(int width_px, int height_px, std::vector<std::uint8_t> flagged) {
  if (width_px < 0 || height_px < 0 ||
      flagged.size() != static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px)) {
    throw InputError("pixel mask: " + std::to_string(flagged.size()) + " values for " +
                     size_text(width_px, height_px));
  }
  PixelMask mask;
  mask.width_px = width_px;
  mask.height_px = height_px;
  for (int y = 0; y < height_px; ++y) {
    for (int x = 0; x < width_px; ++x) {
      if (flagged[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_px) +
                  static_cast<std::size_t>(x)] != 0) {
        mask.pixels.push_back({x, y});
      }
    }
  }
  mask.flagged = std::move(flagged);
  return mask;
}

void apply_mask(Image& frame, const PixelMask& mask) {
  if (mask.empty()) return;
  if (mask.width_px != frame.width_px() || mask.height_px != frame.height_px()) {
    throw InputError("pixel mask of " + size_text(mask.width_px, mask.height_px) +
                     " for a frame of " + size_text(frame.width_px(), frame.height_px()));
  }
  switch (frame.type()) {
    case PixelType::kU8:
      mask_typed<std::uint8_t>(frame, mask);
      break;
    case PixelType::kU16:
      mask_typed<std::uint16_t>(frame, mask);
      break;
    case PixelType::kF32:
      mask_typed<float>(frame, mask);
      break;
  }
}

}  // namespace startrack::image
