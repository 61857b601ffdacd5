#include "plugins/aravis/pixel_copy.hpp"

#include <cstring>

namespace startrack::plugins::aravis {

std::optional<std::uint32_t> pixel_format_of(const std::string& name) {
  if (name == "Mono8") return kMono8;
  if (name == "Mono12") return kMono12;
  if (name == "Mono16") return kMono16;
  if (name == "Mono12p") return kMono12p;
  if (name == "Mono12Packed") return kMono12Packed;
  return std::nullopt;
}

int significant_bits_of(std::uint32_t format) {
  switch (format) {
    case kMono8:
      return 8;
    case kMono12:
    case kMono12p:
    case kMono12Packed:
      return 12;
    case kMono16:
      return 16;
    default:
      return 0;
  }
}

std::size_t payload_size_of(int width, int height, std::uint32_t format) {
  const std::size_t bits = (format >> 16) & 0xFFu;
  return static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * bits / 8;
}

image::Image copy_pixels(const void* data, std::size_t size, int width, int height,
                         std::uint32_t format) {
  if (significant_bits_of(format) == 0 || width <= 0 || height <= 0 ||
      size < payload_size_of(width, height, format)) {
    return {};
  }
  const auto* in = static_cast<const std::uint8_t*>(data);
  if (format == kMono8) {
    image::Image out(width, height, image::PixelType::kU8);
    std::memcpy(out.data(), in, payload_size_of(width, height, format));
    return out;
  }
  image::Image out(width, height, image::PixelType::kU16);
  if (format == kMono12 || format == kMono16) {
    // Little-endian containers on a little-endian host: a plain copy.
    static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "big-endian host: swap bytes here");
    std::memcpy(out.data(), in, payload_size_of(width, height, format));
    return out;
  }
  if (width % 2 != 0) return {};
  const bool pfnc = format == kMono12p;
  const std::size_t pairs = static_cast<std::size_t>(width) * static_cast<std::size_t>(height) / 2;
  auto* px = out.row<std::uint16_t>(0);
  for (std::size_t i = 0; i < pairs; ++i, in += 3, px += 2) {
    const unsigned b0 = in[0], b1 = in[1], b2 = in[2];
    if (pfnc) {
      px[0] = static_cast<std::uint16_t>(b0 | ((b1 & 0xFu) << 8));
      px[1] = static_cast<std::uint16_t>((b1 >> 4) | (b2 << 4));
    } else {
      px[0] = static_cast<std::uint16_t>((b0 << 4) | (b1 & 0xFu));
      px[1] = static_cast<std::uint16_t>((b2 << 4) | (b1 >> 4));
    }
  }
  return out;
}

}  // namespace startrack::plugins::aravis
