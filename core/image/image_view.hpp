#pragma once
// A non-owning, read-only view of a single-channel frame: pointer, size and row stride. The
// extractor works on views so a frame is never copied (a camera buffer, an image::Image
// (core/image/image.hpp) or a file read buffer are all viewed in place).
//
// Pixel convention (see docs/image-and-extraction.md): x = column, y = row of the stored
// image, (0, 0) = centre of the first stored pixel.

#include <cstddef>
#include <cstdint>

#include "core/common/input_error.hpp"  // for the users that check views

namespace startrack::image {

enum class PixelType { kU8, kU16, kF32 };

struct ImageView {
  const std::byte* data = nullptr;
  int width_px = 0;
  int height_px = 0;
  std::size_t stride_bytes = 0;  // bytes from one row to the next
  PixelType type = PixelType::kU16;

  template <typename T>
  const T* row(int y) const {
    return reinterpret_cast<const T*>(data + static_cast<std::size_t>(y) * stride_bytes);
  }
};

// The integer position of one pixel (column x, row y).
struct PixelIndex {
  int x = 0;
  int y = 0;
  bool operator==(const PixelIndex&) const = default;
};

inline std::size_t bytes_per_pixel(PixelType type) {
  return type == PixelType::kU8 ? 1 : (type == PixelType::kU16 ? 2 : 4);
}

}  // namespace startrack::image
