// PNG via libpng: decode to 8/16-bit grey, encode 8/16-bit grey. See raster_codecs.hpp.
//
// libpng reports errors through a callback that must not return; it long-jumps back to the
// function that called setjmp, whose frame holds no object with a destructor (the state
// lives in the caller's PngReader / PngWriter), so no destructor is ever skipped.
#include <png.h>

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <string>
#include <system_error>
#include <vector>

#include "adapters/fits/raster_codecs.hpp"
#include "core/common/input_error.hpp"

namespace startrack::adapters::detail {
namespace {

struct PngMessage {
  char text[256] = {};
};

void on_error(png_structp png, png_const_charp message) {
  auto* m = static_cast<PngMessage*>(png_get_error_ptr(png));
  std::snprintf(m->text, sizeof m->text, "%s", message);
  png_longjmp(png, 1);
}

void on_warning(png_structp, png_const_charp) {}  // e.g. odd ICC profiles: pixels are fine

struct MemorySource {
  const std::byte* data = nullptr;
  std::size_t size = 0;
  std::size_t position = 0;
};

void read_from_memory(png_structp png, png_bytep out, png_size_t count) {
  auto* source = static_cast<MemorySource*>(png_get_io_ptr(png));
  if (count > source->size - source->position) png_error(png, "truncated file (read past its end)");
  std::memcpy(out, source->data + source->position, count);
  source->position += count;
}

struct PngReader {
  png_structp png = nullptr;
  png_infop info = nullptr;
  PngMessage message;
  MemorySource source;
  std::vector<png_bytep> rows;
  PngReader() = default;
  PngReader(const PngReader&) = delete;
  PngReader& operator=(const PngReader&) = delete;
  ~PngReader() {
    if (png != nullptr) png_destroy_read_struct(&png, info != nullptr ? &info : nullptr, nullptr);
  }
};

// False (with r.message set) when libpng reported an error. Throws InputError for a frame
// beyond the size limit.
bool run_decoder(PngReader& r, std::string_view name, LoadedImage& image) {
  r.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &r.message, on_error, on_warning);
  if (r.png == nullptr) {
    std::snprintf(r.message.text, sizeof r.message.text, "cannot create the reader");
    return false;
  }
  if (setjmp(png_jmpbuf(r.png)) != 0) return false;
  r.info = png_create_info_struct(r.png);
  if (r.info == nullptr) png_error(r.png, "cannot create the info structure");
  png_set_read_fn(r.png, &r.source, read_from_memory);
  png_read_info(r.png, r.info);
  const png_uint_32 width = png_get_image_width(r.png, r.info);
  const png_uint_32 height = png_get_image_height(r.png, r.info);
  check_dimensions(name, width, height);
  const int depth = png_get_bit_depth(r.png, r.info);
  const int colour = png_get_color_type(r.png, r.info);
  if (colour == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(r.png);
  if (colour == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(r.png);
  if ((colour & PNG_COLOR_MASK_ALPHA) != 0) png_set_strip_alpha(r.png);
  // Colour to grey with the BT.601 weights (red 0.299, green 0.587), as OpenCV does.
  if ((colour & PNG_COLOR_MASK_COLOR) != 0) png_set_rgb_to_gray_fixed(r.png, 1, 29900, 58700);
  const bool wide = depth == 16;
  if (wide) png_set_swap(r.png);  // PNG stores 16-bit samples big-endian
  png_set_interlace_handling(r.png);
  png_read_update_info(r.png, r.info);
  const std::size_t row_bytes = png_get_rowbytes(r.png, r.info);
  if (png_get_channels(r.png, r.info) != 1 || row_bytes != width * (wide ? 2u : 1u)) {
    png_error(r.png, "unexpected pixel layout after conversion to grey");
  }
  image.bit_depth = wide ? 16 : 8;
  image.pixels = image::Image(static_cast<int>(width), static_cast<int>(height),
                              wide ? image::PixelType::kU16 : image::PixelType::kU8);
  r.rows.resize(height);
  for (png_uint_32 y = 0; y < height; ++y)
    r.rows[y] = image.pixels.row<png_byte>(static_cast<int>(y));
  png_read_image(r.png, r.rows.data());
  png_read_end(r.png, nullptr);  // the chunks after the pixels, with their CRCs
  return true;
}

struct PngWriter {
  png_structp png = nullptr;
  png_infop info = nullptr;
  PngMessage message;
  std::FILE* file = nullptr;
  std::vector<png_bytep> rows;
  PngWriter() = default;
  PngWriter(const PngWriter&) = delete;
  PngWriter& operator=(const PngWriter&) = delete;
  ~PngWriter() {
    if (png != nullptr) png_destroy_write_struct(&png, info != nullptr ? &info : nullptr);
    if (file != nullptr) std::fclose(file);
  }
};

bool run_encoder(PngWriter& w, const image::ImageView& image) {
  w.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &w.message, on_error, on_warning);
  if (w.png == nullptr) {
    std::snprintf(w.message.text, sizeof w.message.text, "cannot create the writer");
    return false;
  }
  if (setjmp(png_jmpbuf(w.png)) != 0) return false;
  w.info = png_create_info_struct(w.png);
  if (w.info == nullptr) png_error(w.png, "cannot create the info structure");
  png_init_io(w.png, w.file);
  const bool wide = image.type == image::PixelType::kU16;
  png_set_IHDR(w.png, w.info, static_cast<png_uint_32>(image.width_px),
               static_cast<png_uint_32>(image.height_px), wide ? 16 : 8, PNG_COLOR_TYPE_GRAY,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  // zlib level 1, the fastest (OpenCV's imwrite default, which wrote these files before).
  png_set_compression_level(w.png, 1);
  png_write_info(w.png, w.info);
  if (wide) png_set_swap(w.png);
  w.rows.resize(static_cast<std::size_t>(image.height_px));
  for (int y = 0; y < image.height_px; ++y) {
    w.rows[static_cast<std::size_t>(y)] = const_cast<png_bytep>(image.row<png_byte>(y));
  }
  png_write_image(w.png, w.rows.data());
  png_write_end(w.png, nullptr);
  return true;
}

}  // namespace

bool looks_like_png(std::span<const std::byte> bytes) {
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  return bytes.size() >= 8 && std::memcmp(bytes.data(), kSignature, 8) == 0;
}

LoadedImage decode_png(std::span<const std::byte> bytes, std::string_view name) {
  LoadedImage image;
  image.format = "png";
  PngReader reader;
  reader.source = {bytes.data(), bytes.size(), 0};
  if (!run_decoder(reader, name, image)) {
    throw InputError(std::string(name) +
                     ": not a readable PNG file (truncated or corrupt?): " + reader.message.text);
  }
  return image;
}

void encode_png(const std::filesystem::path& path, const image::ImageView& image) {
  const std::string name = path.string();
  if (image.type != image::PixelType::kU8 && image.type != image::PixelType::kU16) {
    throw InputError(name + ": PNG output needs an 8- or 16-bit single-channel image");
  }
  check_dimensions(name, image.width_px, image.height_px);
  const std::filesystem::path temporary = name + ".tmp";
  bool ok = false;
  std::string detail;
  {
    PngWriter writer;
    writer.file = std::fopen(temporary.c_str(), "wb");
    if (writer.file == nullptr) {
      throw InputError(name + ": cannot create " + temporary.string() + ": " +
                       std::strerror(errno));
    }
    ok = run_encoder(writer, image);
    detail = writer.message.text;
    const int closed = std::fclose(writer.file);
    writer.file = nullptr;
    if (ok && closed != 0) {
      ok = false;
      detail = std::string("write failed: ") + std::strerror(errno);
    }
  }
  std::error_code error;
  if (!ok) {
    std::filesystem::remove(temporary, error);
    throw InputError(name + ": cannot write PNG: " + detail);
  }
  std::filesystem::rename(temporary, path, error);
  if (error) throw InputError(name + ": cannot rename the temporary file: " + error.message());
}

}  // namespace startrack::adapters::detail
