// Binary PGM ("P5", netpbm): header of ASCII fields and '#' comments, then the raster,
// 1 byte per sample when maxval < 256, else 2 bytes big-endian. See raster_codecs.hpp.
#include <algorithm>
#include <cstdint>
#include <string>

#include "adapters/fits/raster_codecs.hpp"
#include "core/common/input_error.hpp"

namespace startrack::adapters::detail {
namespace {

class HeaderParser {
 public:
  HeaderParser(std::span<const std::byte> bytes, std::string_view name)
      : bytes_(bytes), name_(name) {}

  // The next decimal field after whitespace and comments.
  long long field(const char* what) {
    skip_space_and_comments();
    long long value = 0;
    std::size_t digits = 0;
    while (position_ < bytes_.size() && is_digit(at(position_))) {
      value = value * 10 + (at(position_) - '0');
      ++position_;
      if (++digits > 9) fail(std::string(what) + " has too many digits");
    }
    if (digits == 0) fail(std::string("no ") + what + " in the PGM header");
    return value;
  }

  // Past the single whitespace byte that ends the header.
  std::size_t raster_start() {
    if (position_ >= bytes_.size() || !is_space(at(position_))) fail("PGM header not terminated");
    return position_ + 1;
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(std::string(name_) + ": " + what);
  }

 private:
  char at(std::size_t i) const { return static_cast<char>(bytes_[i]); }
  static bool is_digit(char c) { return c >= '0' && c <= '9'; }
  static bool is_space(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
  }
  void skip_space_and_comments() {
    while (position_ < bytes_.size()) {
      if (is_space(at(position_))) {
        ++position_;
      } else if (at(position_) == '#') {
        while (position_ < bytes_.size() && at(position_) != '\n') ++position_;
      } else {
        break;
      }
    }
  }

  std::span<const std::byte> bytes_;
  std::string_view name_;
  std::size_t position_ = 2;  // after "P5"
};

}  // namespace

bool looks_like_pgm(std::span<const std::byte> bytes) {
  return bytes.size() >= 3 && bytes[0] == std::byte{'P'} && bytes[1] == std::byte{'5'};
}

LoadedImage decode_pgm(std::span<const std::byte> bytes, std::string_view name) {
  HeaderParser header(bytes, name);
  const long long width = header.field("width");
  const long long height = header.field("height");
  const long long maxval = header.field("maxval");
  check_dimensions(name, width, height);
  if (maxval < 1 || maxval > 65535) {
    header.fail("PGM maxval " + std::to_string(maxval) + " is outside [1, 65535]");
  }
  const std::size_t start = header.raster_start();
  const bool wide = maxval > 255;
  const auto count = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  const std::size_t needed = count * (wide ? 2u : 1u);
  if (bytes.size() - start < needed) {
    header.fail("truncated PGM file: " + std::to_string(bytes.size() - start) +
                " raster bytes, the header declares " + std::to_string(needed));
  }
  LoadedImage image;
  image.format = "pgm";
  image.bit_depth = wide ? 16 : 8;
  image.pixels = image::Image(static_cast<int>(width), static_cast<int>(height),
                              wide ? image::PixelType::kU16 : image::PixelType::kU8);
  const auto* in = reinterpret_cast<const std::uint8_t*>(bytes.data()) + start;
  if (!wide) {
    std::copy(in, in + count, image.pixels.row<std::uint8_t>(0));
  } else {
    auto* out = image.pixels.row<std::uint16_t>(0);
    for (std::size_t i = 0; i < count; ++i) {
      out[i] = static_cast<std::uint16_t>((in[2 * i] << 8) | in[2 * i + 1]);
    }
  }
  return image;
}

}  // namespace startrack::adapters::detail
