#include "tools/fakecam/pixel_packing.hpp"

#include <arv.h>

#include <cstring>
#include <sstream>

#include "core/common/input_error.hpp"

namespace startrack::fakecam {
namespace {
constexpr std::uint32_t kMono12p = 0x010C0047u;  // PFNC Mono12p (no ARV_ macro in 0.8.26)
}  // namespace

std::uint32_t pixel_format_code(std::string_view name, std::string_view source) {
  if (name == "Mono8") return ARV_PIXEL_FORMAT_MONO_8;
  if (name == "Mono12") return ARV_PIXEL_FORMAT_MONO_12;
  if (name == "Mono16") return ARV_PIXEL_FORMAT_MONO_16;
  if (name == "Mono12p") return kMono12p;
  if (name == "Mono12Packed") return ARV_PIXEL_FORMAT_MONO_12_PACKED;
  throw_bad_value("pixel format", name, source,
                  "is not one the fake camera renders (Mono8, Mono12, Mono16, Mono12p, "
                  "Mono12Packed)");
}

std::string pixel_format_name(std::uint32_t code) {
  switch (code) {
    case ARV_PIXEL_FORMAT_MONO_8:
      return "Mono8";
    case ARV_PIXEL_FORMAT_MONO_12:
      return "Mono12";
    case ARV_PIXEL_FORMAT_MONO_16:
      return "Mono16";
    case kMono12p:
      return "Mono12p";
    case ARV_PIXEL_FORMAT_MONO_12_PACKED:
      return "Mono12Packed";
    default: {
      std::ostringstream text;
      text << "0x" << std::hex << code;
      return text.str();
    }
  }
}

int significant_bits(std::uint32_t code) {
  switch (code) {
    case ARV_PIXEL_FORMAT_MONO_8:
      return 8;
    case ARV_PIXEL_FORMAT_MONO_12:
    case kMono12p:
    case ARV_PIXEL_FORMAT_MONO_12_PACKED:
      return 12;
    case ARV_PIXEL_FORMAT_MONO_16:
      return 16;
    default:
      return 0;
  }
}

cv::Mat to_format_values(const cv::Mat& full_scale_16u, std::uint32_t code) {
  CV_Assert(full_scale_16u.type() == CV_16UC1);
  const int bits = significant_bits(code);
  if (bits == 0)
    throw InputError("fakecam: pixel format " + pixel_format_name(code) + " cannot be rendered");
  const int shift = 16 - bits;
  cv::Mat values(full_scale_16u.size(), bits == 8 ? CV_8UC1 : CV_16UC1);
  for (int y = 0; y < full_scale_16u.rows; ++y) {
    const auto* in = full_scale_16u.ptr<std::uint16_t>(y);
    if (bits == 8) {
      auto* out = values.ptr<std::uint8_t>(y);
      for (int x = 0; x < full_scale_16u.cols; ++x) out[x] = static_cast<std::uint8_t>(in[x] >> 8);
    } else {
      auto* out = values.ptr<std::uint16_t>(y);
      for (int x = 0; x < full_scale_16u.cols; ++x) {
        out[x] = static_cast<std::uint16_t>(in[x] >> shift);
      }
    }
  }
  return values;
}

std::size_t payload_bytes(int width, int height, std::uint32_t code) {
  const auto bits_per_pixel = static_cast<std::size_t>(ARV_PIXEL_FORMAT_BIT_PER_PIXEL(code));
  return static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * bits_per_pixel / 8;
}

void pack(const cv::Mat& values, std::uint32_t code, std::uint8_t* out) {
  const int w = values.cols;
  if (code == ARV_PIXEL_FORMAT_MONO_8) {
    CV_Assert(values.type() == CV_8UC1);
    for (int y = 0; y < values.rows; ++y) {
      std::memcpy(out + static_cast<std::size_t>(y) * static_cast<std::size_t>(w),
                  values.ptr<std::uint8_t>(y), static_cast<std::size_t>(w));
    }
    return;
  }
  CV_Assert(values.type() == CV_16UC1);
  if (code == ARV_PIXEL_FORMAT_MONO_12 || code == ARV_PIXEL_FORMAT_MONO_16) {
    for (int y = 0; y < values.rows; ++y) {
      const auto* in = values.ptr<std::uint16_t>(y);
      std::uint8_t* row = out + static_cast<std::size_t>(y) * static_cast<std::size_t>(w) * 2;
      for (int x = 0; x < w; ++x) {
        row[2 * x] = static_cast<std::uint8_t>(in[x] & 0xFF);
        row[2 * x + 1] = static_cast<std::uint8_t>(in[x] >> 8);
      }
    }
    return;
  }
  if (w % 2 != 0) {
    throw InputError("fakecam: width " + std::to_string(w) + " must be even for " +
                     pixel_format_name(code));
  }
  const bool pfnc = code == kMono12p;
  for (int y = 0; y < values.rows; ++y) {
    const auto* in = values.ptr<std::uint16_t>(y);
    std::uint8_t* row = out + static_cast<std::size_t>(y) * static_cast<std::size_t>(w) * 3 / 2;
    for (int x = 0; x < w; x += 2) {
      const unsigned p0 = in[x] & 0xFFFu, p1 = in[x + 1] & 0xFFFu;
      std::uint8_t* b = row + x / 2 * 3;
      if (pfnc) {
        b[0] = static_cast<std::uint8_t>(p0 & 0xFF);
        b[1] = static_cast<std::uint8_t>((p0 >> 8) | ((p1 & 0xF) << 4));
        b[2] = static_cast<std::uint8_t>(p1 >> 4);
      } else {
        b[0] = static_cast<std::uint8_t>(p0 >> 4);
        b[1] = static_cast<std::uint8_t>((p0 & 0xF) | ((p1 & 0xF) << 4));
        b[2] = static_cast<std::uint8_t>(p1 >> 4);
      }
    }
  }
}

}  // namespace startrack::fakecam
