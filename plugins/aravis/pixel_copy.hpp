#pragma once
// The one copy from an Aravis buffer into a frame: Mono8 -> 8-bit, Mono12/Mono16 (16-bit
// little-endian containers) -> 16-bit by memcpy, Mono12p (PFNC, LSB first) and Mono12Packed
// (GigE Vision) unpacked straight into 16-bit pixels (the unpack is the copy).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "core/image/image.hpp"

namespace startrack::plugins::aravis {

constexpr std::uint32_t kMono8 = 0x01080001u;
constexpr std::uint32_t kMono12 = 0x01100005u;
constexpr std::uint32_t kMono16 = 0x01100007u;
constexpr std::uint32_t kMono12p = 0x010C0047u;
constexpr std::uint32_t kMono12Packed = 0x010C0006u;

std::optional<std::uint32_t> pixel_format_of(const std::string& name);  // nullopt: not ours
int significant_bits_of(std::uint32_t format);                          // 8, 12, 16; 0: not ours
std::size_t payload_size_of(int width, int height, std::uint32_t format);

// Copies (or unpacks) `size` bytes of `data` into a new image; an empty image when the format
// is not ours, the size is short or a packed width is odd.
image::Image copy_pixels(const void* data, std::size_t size, int width, int height,
                         std::uint32_t format);

}  // namespace startrack::plugins::aravis
