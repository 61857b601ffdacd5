// TIFF via libtiff (loaded on the first TIFF, libtiff_library.hpp), from memory. See
// raster_codecs.hpp.
#include <tiffio.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "adapters/fits/libtiff_library.hpp"
#include "adapters/fits/raster_codecs.hpp"
#include "core/common/input_error.hpp"

namespace startrack::adapters::detail {
namespace {

// The loaded library; only called once decode_tiff has loaded it (or thrown).
const Libtiff& tiff_api() {
  return libtiff("");
}

struct MemoryFile {
  const std::byte* data = nullptr;
  toff_t size = 0;
  toff_t position = 0;
};

tmsize_t read_proc(thandle_t handle, void* out, tmsize_t count) {
  auto* f = static_cast<MemoryFile*>(handle);
  if (count <= 0 || f->position >= f->size) return 0;
  const auto n = std::min<toff_t>(static_cast<toff_t>(count), f->size - f->position);
  std::memcpy(out, f->data + f->position, n);
  f->position += n;
  return static_cast<tmsize_t>(n);
}

tmsize_t write_proc(thandle_t, void*, tmsize_t) {
  return -1;
}

toff_t seek_proc(thandle_t handle, toff_t offset, int whence) {
  auto* f = static_cast<MemoryFile*>(handle);
  toff_t base = 0;
  if (whence == SEEK_CUR) base = f->position;
  if (whence == SEEK_END) base = f->size;
  // toff_t is unsigned: a negative offset arrives wrapped, and so does the sum; a position
  // before the start comes out huge and is refused.
  const toff_t target = base + offset;
  if (target > (toff_t{1} << 62)) return static_cast<toff_t>(-1);
  f->position = target;
  return target;
}

int close_proc(thandle_t) {
  return 0;
}
toff_t size_proc(thandle_t handle) {
  return static_cast<MemoryFile*>(handle)->size;
}

// The file is already in memory: libtiff reads uncompressed strips straight from it (it never
// writes to a mapping opened read-only).
int map_proc(thandle_t handle, void** base, toff_t* size) {
  auto* f = static_cast<MemoryFile*>(handle);
  *base = const_cast<std::byte*>(f->data);
  *size = f->size;
  return 1;
}
void unmap_proc(thandle_t, void*, toff_t) {}

struct Message {
  char text[512] = {};
};

// libtiff's printf-style message (the attribute lets the compiler check the forwarding).
__attribute__((format(printf, 4, 0))) int on_error(TIFF*, void* user, const char* module,
                                                   const char* format, va_list args) {
  auto* m = static_cast<Message*>(user);
  if (m->text[0] != '\0') return 1;  // keep the first (root-cause) message
  char detail[400];
  std::vsnprintf(detail, sizeof detail, format, args);
  std::snprintf(m->text, sizeof m->text, "%s%s%s", module != nullptr ? module : "",
                module != nullptr ? ": " : "", detail);
  return 1;
}

int on_warning(TIFF*, void*, const char*, const char*, va_list) {
  return 1;
}

struct TiffCloser {
  void operator()(TIFF* t) const { tiff_api().TIFFClose(t); }
};

struct OptionsFree {
  void operator()(TIFFOpenOptions* o) const { tiff_api().TIFFOpenOptionsFree(o); }
};

// Largest decoding buffer (one strip or tile) accepted from a header.
constexpr tmsize_t kMaxBlockBytes = tmsize_t{1} << 30;

class TiffDecoder {
 public:
  TiffDecoder(std::span<const std::byte> bytes, std::string_view name) : name_(name) {
    file_ = {bytes.data(), bytes.size(), 0};
    std::unique_ptr<TIFFOpenOptions, OptionsFree> options(tiff_api().TIFFOpenOptionsAlloc());
    if (!options) fail("cannot allocate libtiff options");
    tiff_api().TIFFOpenOptionsSetErrorHandlerExtR(options.get(), on_error, &message_);
    tiff_api().TIFFOpenOptionsSetWarningHandlerExtR(options.get(), on_warning, nullptr);
    tiff_api().TIFFOpenOptionsSetMaxSingleMemAlloc(options.get(), kMaxBlockBytes);
    tiff_.reset(tiff_api().TIFFClientOpenExt(name_.c_str(), "r", &file_, read_proc, write_proc,
                                             seek_proc, close_proc, size_proc, map_proc, unmap_proc,
                                             options.get()));
    if (!tiff_) fail("not a readable TIFF file");
  }

  LoadedImage decode() {
    TIFF* t = tiff_.get();
    std::uint32_t width = 0, height = 0;
    if (tiff_api().TIFFGetField(t, TIFFTAG_IMAGEWIDTH, &width) != 1 ||
        tiff_api().TIFFGetField(t, TIFFTAG_IMAGELENGTH, &height) != 1) {
      fail("TIFF without image width or length");
    }
    check_dimensions(name_, width, height);
    width_ = static_cast<int>(width);
    height_ = static_cast<int>(height);
    std::uint16_t bits = 1, samples = 1, planar = PLANARCONFIG_CONTIG, format = SAMPLEFORMAT_UINT;
    tiff_api().TIFFGetFieldDefaulted(t, TIFFTAG_BITSPERSAMPLE, &bits);
    tiff_api().TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLESPERPIXEL, &samples);
    tiff_api().TIFFGetFieldDefaulted(t, TIFFTAG_PLANARCONFIG, &planar);
    tiff_api().TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLEFORMAT, &format);
    std::uint16_t photometric = samples >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK;
    tiff_api().TIFFGetField(t, TIFFTAG_PHOTOMETRIC, &photometric);
    bits_ = bits;
    samples_ = samples;
    format_ = format;
    separate_ = planar == PLANARCONFIG_SEPARATE;
    const bool integer =
        (format == SAMPLEFORMAT_UINT || format == SAMPLEFORMAT_INT) && (bits == 8 || bits == 16);
    const bool real = format == SAMPLEFORMAT_IEEEFP && bits == 32;
    const bool grey = (photometric == PHOTOMETRIC_MINISBLACK && (integer || real)) ||
                      (photometric == PHOTOMETRIC_MINISWHITE && integer);
    const bool rgb =
        photometric == PHOTOMETRIC_RGB && samples >= 3 && integer && format == SAMPLEFORMAT_UINT;
    if ((grey || rgb) && samples <= 8) {
      invert_ = photometric == PHOTOMETRIC_MINISWHITE;
      return rgb ? read_rgb() : read_grey();
    }
    return read_rgba();
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(name_ + ": " + what +
                     (message_.text[0] != '\0' ? std::string(" (libtiff: ") + message_.text + ")"
                                               : std::string()));
  }

  // Calls emit(x0, y0, columns, rows, block, block_row_bytes) for every strip or tile of
  // `plane`, in file order.
  template <typename Emit>
  void for_each_block(int plane, Emit&& emit) {
    TIFF* t = tiff_.get();
    const auto p = static_cast<std::uint16_t>(plane);
    std::vector<std::uint8_t> block;
    if (tiff_api().TIFFIsTiled(t) != 0) {
      std::uint32_t tile_w = 0, tile_h = 0;
      tiff_api().TIFFGetField(t, TIFFTAG_TILEWIDTH, &tile_w);
      tiff_api().TIFFGetField(t, TIFFTAG_TILELENGTH, &tile_h);
      const tmsize_t size = tiff_api().TIFFTileSize(t), row_bytes = tiff_api().TIFFTileRowSize(t);
      if (tile_w == 0 || tile_h == 0 || size <= 0 || size > kMaxBlockBytes || row_bytes <= 0) {
        fail("bad tile layout");
      }
      block.resize(static_cast<std::size_t>(size));
      for (std::uint32_t y = 0; y < static_cast<std::uint32_t>(height_); y += tile_h) {
        for (std::uint32_t x = 0; x < static_cast<std::uint32_t>(width_); x += tile_w) {
          if (tiff_api().TIFFReadTile(t, block.data(), x, y, 0, p) < 0)
            fail("cannot decode a tile");
          emit(static_cast<int>(x), static_cast<int>(y),
               static_cast<int>(
                   std::min<std::uint32_t>(tile_w, static_cast<std::uint32_t>(width_) - x)),
               static_cast<int>(
                   std::min<std::uint32_t>(tile_h, static_cast<std::uint32_t>(height_) - y)),
               block.data(), static_cast<std::size_t>(row_bytes));
        }
      }
      return;
    }
    std::uint32_t rows_per_strip = 0;
    tiff_api().TIFFGetFieldDefaulted(t, TIFFTAG_ROWSPERSTRIP, &rows_per_strip);
    rows_per_strip =
        std::clamp<std::uint32_t>(rows_per_strip, 1, static_cast<std::uint32_t>(height_));
    const tmsize_t size = tiff_api().TIFFStripSize(t), row_bytes = tiff_api().TIFFScanlineSize(t);
    if (size <= 0 || size > kMaxBlockBytes || row_bytes <= 0) fail("bad strip layout");
    block.resize(static_cast<std::size_t>(size));
    for (std::uint32_t y = 0; y < static_cast<std::uint32_t>(height_); y += rows_per_strip) {
      const auto rows = std::min(rows_per_strip, static_cast<std::uint32_t>(height_) - y);
      const tmsize_t got = tiff_api().TIFFReadEncodedStrip(t, tiff_api().TIFFComputeStrip(t, y, p),
                                                           block.data(), size);
      if (got < static_cast<tmsize_t>(rows) * row_bytes) {
        fail("cannot decode the strip at row " + std::to_string(y) + " (truncated or corrupt?)");
      }
      emit(0, static_cast<int>(y), width_, static_cast<int>(rows), block.data(),
           static_cast<std::size_t>(row_bytes));
    }
  }

  // Sample `index` of a decoded block row as a number.
  double sample(const std::uint8_t* row, std::size_t index) const {
    if (format_ == SAMPLEFORMAT_IEEEFP) {
      float v;
      std::memcpy(&v, row + index * 4, 4);
      return static_cast<double>(v);
    }
    if (bits_ == 8) {
      return format_ == SAMPLEFORMAT_INT ? static_cast<double>(static_cast<std::int8_t>(row[index]))
                                         : static_cast<double>(row[index]);
    }
    std::uint16_t v;
    std::memcpy(&v, row + index * 2, 2);
    return format_ == SAMPLEFORMAT_INT ? static_cast<double>(static_cast<std::int16_t>(v))
                                       : static_cast<double>(v);
  }

  LoadedImage read_grey() {
    LoadedImage image;
    image.format = "tiff";
    const bool unsigned_int = format_ == SAMPLEFORMAT_UINT;
    image.bit_depth = unsigned_int ? bits_ : 32;
    using image::PixelType;
    const PixelType type = !unsigned_int ? PixelType::kF32
                           : bits_ == 8  ? PixelType::kU8
                                         : PixelType::kU16;
    image.pixels = image::Image(width_, height_, type);
    const std::size_t stride = separate_ ? 1 : samples_;
    const double full_scale = bits_ == 8 ? 255.0 : 65535.0;
    image::Image& out = image.pixels;
    const std::size_t pixel_bytes = image::bytes_per_pixel(type);
    for_each_block(0, [&](int x0, int y0, int cols, int rows, const std::uint8_t* block,
                          std::size_t row_bytes) {
      for (int r = 0; r < rows; ++r) {
        const std::uint8_t* in = block + static_cast<std::size_t>(r) * row_bytes;
        if (unsigned_int && stride == 1 && !invert_) {  // the common case: a plain copy
          std::memcpy(out.row<std::byte>(y0 + r) + static_cast<std::size_t>(x0) * pixel_bytes, in,
                      static_cast<std::size_t>(cols) * pixel_bytes);
          continue;
        }
        for (int c = 0; c < cols; ++c) {
          double v = sample(in, static_cast<std::size_t>(c) * stride);
          if (invert_) v = full_scale - v;
          if (type == PixelType::kF32) out.at<float>(y0 + r, x0 + c) = static_cast<float>(v);
          if (type == PixelType::kU8) {
            out.at<std::uint8_t>(y0 + r, x0 + c) = static_cast<std::uint8_t>(v);
          }
          if (type == PixelType::kU16) {
            out.at<std::uint16_t>(y0 + r, x0 + c) = static_cast<std::uint16_t>(v);
          }
        }
      }
    });
    return image;
  }

  // BT.601 luma in OpenCV's fixed point (weights * 2^14, rounded), the same for 8 and 16 bits.
  static constexpr std::uint32_t kR = 4899, kG = 9617, kB = 1868;

  LoadedImage read_rgb() {
    LoadedImage image;
    image.format = "tiff";
    image.bit_depth = bits_;
    image::Raster<std::int32_t> sum(width_, height_, 0);
    const std::uint32_t weights[3] = {kR, kG, kB};
    const int planes = separate_ ? 3 : 1;
    for (int plane = 0; plane < planes; ++plane) {
      for_each_block(plane, [&](int x0, int y0, int cols, int rows, const std::uint8_t* block,
                                std::size_t row_bytes) {
        for (int r = 0; r < rows; ++r) {
          const std::uint8_t* in = block + static_cast<std::size_t>(r) * row_bytes;
          auto* acc = sum.row(y0 + r) + x0;
          for (int c = 0; c < cols; ++c) {
            std::uint32_t v = 0;
            if (separate_) {
              v = weights[plane] *
                  static_cast<std::uint32_t>(sample(in, static_cast<std::size_t>(c)));
            } else {
              const std::size_t first = static_cast<std::size_t>(c) * samples_;
              for (std::size_t k = 0; k < 3; ++k) {
                v += weights[k] * static_cast<std::uint32_t>(sample(in, first + k));
              }
            }
            acc[c] = static_cast<std::int32_t>(static_cast<std::uint32_t>(acc[c]) + v);
          }
        }
      });
    }
    // sum / 2^14 rounded half to even (as OpenCV's convertTo did), into the sample depth.
    const bool eight_bit = bits_ == 8;
    image.pixels =
        image::Image(width_, height_, eight_bit ? image::PixelType::kU8 : image::PixelType::kU16);
    const double full_scale = eight_bit ? 255.0 : 65535.0;
    for (int y = 0; y < height_; ++y) {
      const std::int32_t* in = sum.row(y);
      for (int x = 0; x < width_; ++x) {
        const double v = std::clamp(std::nearbyint(in[x] / 16384.0), 0.0, full_scale);
        if (eight_bit) {
          image.pixels.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(v);
        } else {
          image.pixels.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(v);
        }
      }
    }
    return image;
  }

  LoadedImage read_rgba() {
    char why[1024] = {};
    if (tiff_api().TIFFRGBAImageOK(tiff_.get(), why) != 1) {
      fail(std::string("unsupported TIFF pixel layout: ") + why);
    }
    std::vector<std::uint32_t> raster(static_cast<std::size_t>(width_) *
                                      static_cast<std::size_t>(height_));
    if (tiff_api().TIFFReadRGBAImageOriented(tiff_.get(), static_cast<std::uint32_t>(width_),
                                             static_cast<std::uint32_t>(height_), raster.data(),
                                             ORIENTATION_TOPLEFT, 1) != 1) {
      fail("cannot decode the image (truncated or corrupt?)");
    }
    LoadedImage image;
    image.format = "tiff";
    image.bit_depth = 8;
    image.pixels = image::Image(width_, height_, image::PixelType::kU8);
    for (int y = 0; y < height_; ++y) {
      auto* out = image.pixels.row<std::uint8_t>(y);
      const std::uint32_t* in =
          raster.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width_);
      for (int x = 0; x < width_; ++x) {
        const std::uint32_t p = in[x];
        out[x] = static_cast<std::uint8_t>(
            (TIFFGetR(p) * kR + TIFFGetG(p) * kG + TIFFGetB(p) * kB + 8192u) >> 14);
      }
    }
    return image;
  }

  std::string name_;
  MemoryFile file_;
  Message message_;
  std::unique_ptr<TIFF, TiffCloser> tiff_;
  int width_ = 0, height_ = 0;
  int bits_ = 8;
  std::size_t samples_ = 1;
  std::uint16_t format_ = SAMPLEFORMAT_UINT;
  bool separate_ = false;
  bool invert_ = false;
};

}  // namespace

bool looks_like_tiff(std::span<const std::byte> bytes) {
  if (bytes.size() < 4) return false;
  const auto b = [&](std::size_t i) { return static_cast<unsigned char>(bytes[i]); };
  return (b(0) == 'I' && b(1) == 'I' && (b(2) == 42 || b(2) == 43) && b(3) == 0) ||
         (b(0) == 'M' && b(1) == 'M' && b(2) == 0 && (b(3) == 42 || b(3) == 43));
}

LoadedImage decode_tiff(std::span<const std::byte> bytes, std::string_view name) {
  (void)libtiff(name);  // loads it, or throws naming the file
  TiffDecoder decoder(bytes, name);
  return decoder.decode();
}

}  // namespace startrack::adapters::detail
