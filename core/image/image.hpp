#pragma once
// An owning single-channel image: the frame container of startrack (camera frames, files read,
// simulated frames). Rows are contiguous (stride = width * pixel size); copying an Image copies
// its pixels. `Raster<T>` is the same for a typed working plane (the simulator's expected
// electrons, a colour reader's sums) whose pixel type is fixed at compile time.
//
// It replaces OpenCV's cv::Mat, which startrack used as a container only: libopencv_core
// alone makes a process load 20 shared libraries (libGLX, libX11, TBB, LAPACK, ATLAS,
// gfortran...), ~15 ms of start-up for every one-image `startrack` process and X11 in the
// headless daemon (docs/identification.md, start-up).
//
// Pixel convention (see docs/image-and-extraction.md): x = column, y = row of the stored
// image, (0, 0) = centre of the first stored pixel.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "core/common/input_error.hpp"
#include "core/image/image_view.hpp"

namespace startrack::image {

// The pixel type of a C++ scalar: uint8 -> kU8, uint16 -> kU16, float -> kF32.
template <typename T>
constexpr PixelType pixel_type_of() {
  static_assert(std::is_same_v<T, std::uint8_t> || std::is_same_v<T, std::uint16_t> ||
                    std::is_same_v<T, float>,
                "an Image holds uint8, uint16 or float pixels");
  if constexpr (std::is_same_v<T, std::uint8_t>) {
    return PixelType::kU8;
  } else if constexpr (std::is_same_v<T, std::uint16_t>) {
    return PixelType::kU16;
  } else {
    return PixelType::kF32;
  }
}

inline const char* to_string(PixelType type) {
  return type == PixelType::kU8 ? "8-bit" : (type == PixelType::kU16 ? "16-bit" : "float");
}

class Image {
 public:
  Image() = default;
  // A zero-filled image; throws InputError for a negative size.
  Image(int width_px, int height_px, PixelType type) : type_(type) {
    if (width_px < 0 || height_px < 0) {
      throw InputError("image size " + std::to_string(width_px) + " x " +
                       std::to_string(height_px) + " px is negative");
    }
    width_px_ = width_px;
    height_px_ = height_px;
    bytes_.resize(static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px) *
                  bytes_per_pixel(type));
  }

  int width_px() const { return width_px_; }
  int height_px() const { return height_px_; }
  PixelType type() const { return type_; }
  bool empty() const { return width_px_ == 0 || height_px_ == 0; }
  std::size_t pixel_count() const {
    return static_cast<std::size_t>(width_px_) * static_cast<std::size_t>(height_px_);
  }
  std::size_t stride_bytes() const {
    return static_cast<std::size_t>(width_px_) * bytes_per_pixel(type_);
  }
  std::byte* data() { return bytes_.data(); }
  const std::byte* data() const { return bytes_.data(); }
  std::size_t size_bytes() const { return bytes_.size(); }

  // Row y as pixels of type T; T must match type() (checked in debug builds only: this is the
  // per-pixel path).
  template <typename T>
  T* row(int y) {
    return reinterpret_cast<T*>(bytes_.data() + static_cast<std::size_t>(y) * stride_bytes());
  }
  template <typename T>
  const T* row(int y) const {
    return reinterpret_cast<const T*>(bytes_.data() + static_cast<std::size_t>(y) * stride_bytes());
  }
  template <typename T>
  T& at(int y, int x) {
    return row<T>(y)[x];
  }
  template <typename T>
  const T& at(int y, int x) const {
    return row<T>(y)[x];
  }

  // Frees the pixels (an empty image remains), e.g. once a frame's stars are extracted.
  void release() { *this = Image(); }

  ImageView view() const {
    ImageView v;
    v.data = bytes_.data();
    v.width_px = width_px_;
    v.height_px = height_px_;
    v.stride_bytes = stride_bytes();
    v.type = type_;
    return v;
  }

  bool operator==(const Image& other) const = default;

 private:
  int width_px_ = 0;
  int height_px_ = 0;
  PixelType type_ = PixelType::kU16;
  std::vector<std::byte> bytes_;
};

// The same view the extractor takes from any frame (no copy).
inline ImageView view_of(const Image& image) {
  return image.view();
}

// A copy of `view` (any stride) as an owning Image.
inline Image copy_of(const ImageView& view) {
  Image out(view.width_px, view.height_px, view.type);
  const std::size_t row_bytes = out.stride_bytes();
  for (int y = 0; y < view.height_px; ++y) {
    const std::byte* from = view.data + static_cast<std::size_t>(y) * view.stride_bytes;
    std::byte* to = out.data() + static_cast<std::size_t>(y) * row_bytes;
    std::copy_n(from, row_bytes, to);
  }
  return out;
}

// A typed working plane, width x height values of T, row-major.
template <typename T>
class Raster {
 public:
  Raster() = default;
  Raster(int width_px, int height_px, T fill = T{})
      : width_px_(width_px),
        height_px_(height_px),
        values_(static_cast<std::size_t>(width_px < 0 ? 0 : width_px) *
                    static_cast<std::size_t>(height_px < 0 ? 0 : height_px),
                fill) {}

  int width_px() const { return width_px_; }
  int height_px() const { return height_px_; }
  bool empty() const { return values_.empty(); }
  T* row(int y) { return values_.data() + static_cast<std::size_t>(y) * stride(); }
  const T* row(int y) const { return values_.data() + static_cast<std::size_t>(y) * stride(); }
  T& at(int y, int x) { return row(y)[x]; }
  const T& at(int y, int x) const { return row(y)[x]; }
  const std::vector<T>& values() const { return values_; }

  bool operator==(const Raster& other) const = default;

 private:
  std::size_t stride() const { return static_cast<std::size_t>(width_px_); }
  int width_px_ = 0;
  int height_px_ = 0;
  std::vector<T> values_;
};

}  // namespace startrack::image
