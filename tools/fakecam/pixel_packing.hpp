#pragma once
// How the fake camera puts a rendered frame on the wire in each pixel format. The renderer
// works at 16-bit full scale; a format of N significant bits carries the top N bits
// (value >> (16 - N)), so Mono8, Mono12 and Mono16 of one scene differ only by quantisation.
//   Mono8         1 byte per pixel
//   Mono12/Mono16 2 bytes per pixel, little endian (Mono12: 12 significant bits)
//   Mono12p       PFNC packing, LSB first: 2 pixels in 3 bytes, p0 = b0 | (b1 & 0xF) << 8,
//                 p1 = b1 >> 4 | b2 << 4
//   Mono12Packed  GigE Vision packing: p0 = b0 << 4 | (b1 & 0xF), p1 = b2 << 4 | b1 >> 4

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>

namespace startrack::fakecam {

// PFNC code of a format name; throws InputError naming the name and `source`.
std::uint32_t pixel_format_code(std::string_view name, std::string_view source);
std::string pixel_format_name(std::uint32_t code);  // "0x...." when not one of ours
int significant_bits(std::uint32_t code);           // 8, 12 or 16; 0 when not one of ours

// The pixel values a client decodes from the wire: CV_8UC1 for Mono8, else CV_16UC1.
cv::Mat to_format_values(const cv::Mat& full_scale_16u, std::uint32_t code);

// Bytes on the wire for a frame of `values` (from to_format_values).
std::size_t payload_bytes(int width, int height, std::uint32_t code);
// Writes the payload; `out` holds payload_bytes() bytes. The width must be even for the
// 12-bit packed formats (checked: InputError).
void pack(const cv::Mat& values, std::uint32_t code, std::uint8_t* out);

}  // namespace startrack::fakecam
