#pragma once
// Image files in and out: FITS (read by our own reader of primary images, fits_reader.hpp;
// written via cfitsio), JPEG (read, libjpeg-turbo), PNG (read and write, libpng), TIFF (read,
// libtiff) and binary PGM (read), into startrack's own image container (core/image/image.hpp;
// never OpenCV, whose core library alone costs a process 20 shared libraries). Rows are kept
// in stored order: the first stored row of a FITS
// file (FITS y = 1) becomes row y = 0 (project pixel convention, see
// docs/image-and-extraction.md); EXIF orientation tags are not applied. Every failure
// (missing, truncated or malformed file, unsupported pixel type, 0-sized or oversized image)
// throws startrack::InputError naming the file.

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "core/image/image.hpp"

namespace startrack::adapters {

// One header card as read: value text as written in the file (string quotes removed).
struct FitsCard {
  std::string name;
  std::string value;
  std::string comment;
};

// One keyword to write.
struct FitsKeyword {
  std::string name;  // <= 8 characters, upper case
  std::variant<std::string, double, long long, bool> value;
  std::string comment;
};

struct LoadedImage {
  image::Image pixels;           // 8-bit, 16-bit or float pixels (float FITS, may hold NaN)
  int bit_depth = 0;             // 8, 16 (or 32 for float data)
  std::string format;            // "fits", "png", "tiff", "jpeg" or "pgm"
  std::vector<FitsCard> header;  // FITS only

  // The header value of `name`, or "" when absent.
  std::string card(std::string_view name) const;
};

// Largest image accepted by the readers (64 Mpixel, any shape).
inline constexpr long long kMaxImagePixels = 1LL << 26;

// Reads FITS (recognised by its "SIMPLE  =" first card), JPEG, PNG, TIFF or binary PGM (by
// their signatures, not the file name); colour images are converted to grey with the BT.601
// luma weights (0.299 R + 0.587 G + 0.114 B, as OpenCV's imread did).
LoadedImage read_image(const std::filesystem::path& path);

// The same from bytes in memory; `name` is used in error messages.
LoadedImage read_image_from_memory(std::span<const std::byte> bytes, std::string_view name);

// Writes a FITS primary image (via cfitsio): 8-bit -> BITPIX 8, 16-bit -> BITPIX 16 with
// BZERO 32768, float -> BITPIX -32. Keywords are written after the mandatory ones. The file is
// written to a temporary name and renamed, so a reader never sees half a file.
void write_fits(const std::filesystem::path& path, const image::ImageView& image,
                std::span<const FitsKeyword> keywords = {});
// The same, with the cards of a FITS header text (whole 80-character cards, e.g.
// wcs_file.hpp's wcs_header_text) copied verbatim after `keywords`, except the structural
// ones the image's own header has (SIMPLE, BITPIX, NAXISn, EXTEND, END) and blank cards.
void write_fits(const std::filesystem::path& path, const image::ImageView& image,
                std::span<const FitsKeyword> keywords, std::string_view header_cards);

// Writes an 8- or 16-bit PNG (a quick look; 16-bit values are kept).
void write_png(const std::filesystem::path& path, const image::ImageView& image);

}  // namespace startrack::adapters
