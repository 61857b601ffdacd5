#pragma once
// The non-FITS codecs behind image_io.hpp (internal to adapters/fits): JPEG via libjpeg-turbo,
// PNG via libpng, TIFF via libtiff, binary PGM by hand. Each decoder takes the whole file in
// memory, returns a single-channel image (colour converted to grey with the BT.601 luma
// weights 0.299, 0.587, 0.114, as OpenCV's imread does) in stored row order (EXIF and TIFF
// orientation tags are not applied), and throws startrack::InputError naming `name` on every
// failure: truncated or malformed data, unsupported pixel layout, more than kMaxImagePixels.

#include <cstddef>
#include <filesystem>
#include <span>
#include <string_view>

#include "adapters/fits/image_io.hpp"

namespace startrack::adapters::detail {

// Throws InputError unless 0 < width, height and width * height <= kMaxImagePixels.
void check_dimensions(std::string_view name, long long width, long long height);

bool looks_like_jpeg(std::span<const std::byte> bytes);
bool looks_like_png(std::span<const std::byte> bytes);
bool looks_like_tiff(std::span<const std::byte> bytes);
bool looks_like_pgm(std::span<const std::byte> bytes);

// 8-bit baseline or progressive JPEG; grey, YCbCr or RGB (the luma plane is decoded
// directly, chroma is never reconstructed). A premature end of data is an error (libjpeg
// itself would pad the frame with grey).
LoadedImage decode_jpeg(std::span<const std::byte> bytes, std::string_view name);

// 1- to 16-bit PNG of any colour type: 8-bit or 16-bit grey out (alpha dropped).
LoadedImage decode_png(std::span<const std::byte> bytes, std::string_view name);

// TIFF, first directory: 8/16-bit unsigned or 32-bit float grey; 8/16-bit RGB converted to
// grey; other layouts (palette, YCbCr, 1-4 bit...) through libtiff's RGBA reader, 8-bit.
LoadedImage decode_tiff(std::span<const std::byte> bytes, std::string_view name);

// Binary PGM (P5), maxval up to 65535.
LoadedImage decode_pgm(std::span<const std::byte> bytes, std::string_view name);

// 8- or 16-bit single-channel PNG, written to a temporary name and renamed.
void encode_png(const std::filesystem::path& path, const image::ImageView& image);

}  // namespace startrack::adapters::detail
