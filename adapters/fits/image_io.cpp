// FITS read by fits_reader.hpp and written via cfitsio (loaded on first write,
// cfitsio_library.hpp); JPEG, PNG, TIFF and PGM via raster_codecs.hpp. See image_io.hpp.
#include "adapters/fits/image_io.hpp"

#include <fitsio.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>
#include <system_error>

#include "adapters/fits/cfitsio_library.hpp"
#include "adapters/fits/fits_reader.hpp"
#include "adapters/fits/raster_codecs.hpp"
#include "core/common/input_error.hpp"

namespace startrack::adapters {

void detail::check_dimensions(std::string_view name, long long width, long long height) {
  if (width <= 0 || height <= 0) {
    throw InputError(std::string(name) + ": image has no pixels (" + std::to_string(width) + " x " +
                     std::to_string(height) + ")");
  }
  if (width > kMaxImagePixels || height > kMaxImagePixels || width * height > kMaxImagePixels) {
    throw InputError(std::string(name) + ": image of " + std::to_string(width) + " x " +
                     std::to_string(height) + " px exceeds the limit of 64 Mpixel");
  }
}

namespace {

using detail::check_dimensions;
using detail::FitsHandle;
using detail::throw_fits;

bool looks_like_fits(std::span<const std::byte> head) {
  static constexpr char kMagic[] = "SIMPLE  =";
  return head.size() >= 9 && std::memcmp(head.data(), kMagic, 9) == 0;
}

LoadedImage decode_raster(std::span<const std::byte> bytes, std::string_view name) {
  if (detail::looks_like_jpeg(bytes)) return detail::decode_jpeg(bytes, name);
  if (detail::looks_like_png(bytes)) return detail::decode_png(bytes, name);
  if (detail::looks_like_tiff(bytes)) return detail::decode_tiff(bytes, name);
  if (detail::looks_like_pgm(bytes)) return detail::decode_pgm(bytes, name);
  throw InputError(std::string(name) +
                   ": not an image file startrack reads (FITS, PNG, TIFF, JPEG, binary PGM)");
}

}  // namespace

std::string LoadedImage::card(std::string_view name) const {
  for (const FitsCard& c : header) {
    if (c.name == name) return c.value;
  }
  return "";
}

LoadedImage read_image(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    throw InputError(name + ": no such image file");
  }
  const auto size = std::filesystem::file_size(path, error);
  if (error) throw InputError(name + ": cannot read its size: " + error.message());
  if (size == 0) throw InputError(name + ": empty file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(name + ": cannot open");
  char head[9] = {};
  in.read(head, sizeof head);
  if (looks_like_fits(
          std::as_bytes(std::span<const char>(head, static_cast<std::size_t>(in.gcount()))))) {
    return detail::read_fits_file(path, size);
  }
  std::vector<char> bytes(static_cast<std::size_t>(size));
  in.seekg(0);
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (static_cast<std::uintmax_t>(in.gcount()) != size) throw InputError(name + ": cannot read");
  return read_image_from_memory(
      std::span<const std::byte>(reinterpret_cast<const std::byte*>(bytes.data()), bytes.size()),
      name);
}

LoadedImage read_image_from_memory(std::span<const std::byte> bytes, std::string_view name) {
  if (bytes.empty()) throw InputError(std::string(name) + ": empty file");
  if (looks_like_fits(bytes)) return detail::decode_fits(bytes, name);
  return decode_raster(bytes, name);
}

void write_fits(const std::filesystem::path& path, const image::ImageView& image,
                std::span<const FitsKeyword> keywords) {
  write_fits(path, image, keywords, {});
}

void write_fits(const std::filesystem::path& path, const image::ImageView& image,
                std::span<const FitsKeyword> keywords, std::string_view header_cards) {
  const std::string name = path.string();
  int bitpix = 0, datatype = 0;
  switch (image.type) {
    case image::PixelType::kU8:
      bitpix = BYTE_IMG;
      datatype = TBYTE;
      break;
    case image::PixelType::kU16:
      bitpix = USHORT_IMG;
      datatype = TUSHORT;
      break;
    case image::PixelType::kF32:
      bitpix = FLOAT_IMG;
      datatype = TFLOAT;
      break;
  }
  check_dimensions(name, image.width_px, image.height_px);
  const image::Image packed = image::copy_of(image);
  detail::write_fits_file(path, [&](FitsHandle& fits, const std::string& file) {
    int status = 0;
    long naxes[2] = {image.width_px, image.height_px};
    if (fits.api->create_img(fits.file, bitpix, 2, naxes, &status) != 0) {
      throw_fits(file, "cannot create the image HDU", status);
    }
    detail::write_keywords(fits, file, keywords);
    for (std::size_t at = 0; at + 80 <= header_cards.size(); at += 80) {
      const std::string card(header_cards.substr(at, 80));
      std::string keyword = card.substr(0, 8);
      keyword.erase(keyword.find_last_not_of(' ') + 1);
      if (keyword == "SIMPLE" || keyword == "BITPIX" || keyword.rfind("NAXIS", 0) == 0 ||
          keyword == "EXTEND" || keyword == "END" ||
          card.find_first_not_of(' ') == std::string::npos) {
        continue;  // the image's own structure
      }
      if (fits.api->write_record(fits.file, card.c_str(), &status) != 0) {
        throw_fits(file, "cannot write header card " + keyword, status);
      }
    }
    long first[2] = {1, 1};
    if (fits.api->write_pix(fits.file, datatype, first, static_cast<LONGLONG>(packed.pixel_count()),
                            const_cast<std::byte*>(packed.data()), &status) != 0) {
      throw_fits(file, "cannot write the pixels", status);
    }
  });
}

void write_png(const std::filesystem::path& path, const image::ImageView& image) {
  detail::encode_png(path, image);
}

}  // namespace startrack::adapters
