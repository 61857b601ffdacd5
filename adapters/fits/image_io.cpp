// FITS via cfitsio (loaded on first use, cfitsio_library.hpp); JPEG, PNG, TIFF and PGM via
// raster_codecs.hpp. See image_io.hpp.
#include "adapters/fits/image_io.hpp"

#include <fitsio.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>
#include <system_error>

#include "adapters/fits/cfitsio_library.hpp"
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

[[noreturn]] void throw_fits(std::string_view name, std::string_view what, int status) {
  const detail::Cfitsio& cf = detail::cfitsio(name);
  char text[FLEN_STATUS] = {};
  cf.get_errstatus(status, text);
  // cfitsio keeps a message stack; its messages are folded into ours, then cleared.
  std::string detail;
  char message[FLEN_ERRMSG] = {};
  while (cf.read_errmsg(message) != 0) {
    if (!detail.empty()) detail += "; ";
    detail += message;
  }
  throw InputError(std::string(name) + ": " + std::string(what) + " (cfitsio " +
                   std::to_string(status) + ": " + text + (detail.empty() ? "" : "; " + detail) +
                   ")");
}

// The library (loaded here, InputError naming the file if it cannot be) and the open file,
// closed on every path out.
struct FitsHandle {
  const detail::Cfitsio* api;
  fitsfile* file = nullptr;
  explicit FitsHandle(std::string_view name) : api(&detail::cfitsio(name)) {}
  FitsHandle(const FitsHandle&) = delete;
  FitsHandle& operator=(const FitsHandle&) = delete;
  ~FitsHandle() {
    if (file != nullptr) {
      int status = 0;
      api->close_file(file, &status);
    }
  }
};

bool looks_like_fits(std::span<const std::byte> head) {
  static constexpr char kMagic[] = "SIMPLE  =";
  return head.size() >= 9 && std::memcmp(head.data(), kMagic, 9) == 0;
}

// disk_path: the file when reading from disk, which enables the direct path for unscaled
// 8-bit and BZERO-32768 16-bit data (the common camera formats): the data unit is read in
// one block and byte-swapped in place, several times faster than cfitsio's per-pixel
// conversion.
LoadedImage read_fits_handle(FitsHandle& fits, std::string_view name, LONGLONG available_bytes,
                             const std::filesystem::path* disk_path = nullptr) {
  int status = 0, bitpix = 0, naxis = 0;
  long naxes[3] = {0, 0, 0};
  if (fits.api->get_img_param(fits.file, 3, &bitpix, &naxis, naxes, &status) != 0) {
    throw_fits(name, "cannot read the image parameters", status);
  }
  if (naxis != 2 && !(naxis == 3 && naxes[2] == 1)) {
    throw InputError(std::string(name) + ": FITS primary image has NAXIS = " +
                     std::to_string(naxis) + "; a 2-D frame is needed");
  }
  check_dimensions(name, naxes[0], naxes[1]);
  int equivalent = 0;
  if (fits.api->get_img_equivtype(fits.file, &equivalent, &status) != 0) {
    throw_fits(name, "cannot read the pixel type", status);
  }
  LoadedImage image;
  image.format = "fits";
  const int width = static_cast<int>(naxes[0]), height = static_cast<int>(naxes[1]);
  // cfitsio reads a memory file past its end as zeros: check the data is all there.
  LONGLONG header_start = 0, data_start = 0, data_end = 0;
  if (fits.api->get_hduaddrll(fits.file, &header_start, &data_start, &data_end, &status) != 0) {
    throw_fits(name, "cannot locate the data unit", status);
  }
  const auto data_bytes =
      static_cast<LONGLONG>(width) * height * (bitpix < 0 ? -bitpix : bitpix) / 8;
  if (available_bytes < data_start + data_bytes) {
    throw InputError(std::string(name) +
                     ": truncated FITS file: " + std::to_string(available_bytes) +
                     " bytes, the header declares " + std::to_string(data_start + data_bytes));
  }
  int datatype = TFLOAT;
  if (equivalent == BYTE_IMG) {
    image.pixels.create(height, width, CV_8UC1);
    image.bit_depth = 8;
    datatype = TBYTE;
  } else if (equivalent == USHORT_IMG) {
    image.pixels.create(height, width, CV_16UC1);
    image.bit_depth = 16;
    datatype = TUSHORT;
  } else {
    // Signed or wider integers and floats: as 32-bit float (values kept, NaN kept).
    image.pixels.create(height, width, CV_32FC1);
    image.bit_depth = 32;
  }
  const bool direct = disk_path != nullptr && ((bitpix == 8 && equivalent == BYTE_IMG) ||
                                               (bitpix == 16 && equivalent == USHORT_IMG));
  if (direct) {
    std::ifstream in(*disk_path, std::ios::binary);
    in.seekg(static_cast<std::streamoff>(data_start));
    in.read(reinterpret_cast<char*>(image.pixels.data), static_cast<std::streamsize>(data_bytes));
    if (!in || in.gcount() != static_cast<std::streamsize>(data_bytes)) {
      throw InputError(std::string(name) + ": cannot read the pixels (truncated file?)");
    }
    if (bitpix == 16) {
      // Big-endian signed 16-bit with BZERO 32768: swap the bytes and flip the sign bit.
      auto* words = reinterpret_cast<std::uint16_t*>(image.pixels.data);
      const auto n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
      for (std::size_t i = 0; i < n; ++i) {
        const unsigned w = words[i];
        words[i] = static_cast<std::uint16_t>(((w >> 8) | (w << 8)) ^ 0x8000u);
      }
    }
  } else {
    long first[3] = {1, 1, 1};
    const auto count = static_cast<LONGLONG>(width) * height;
    int any_null = 0;
    if (fits.api->read_pix(fits.file, datatype, first, count, nullptr, image.pixels.data, &any_null,
                           &status) != 0) {
      throw_fits(name, "cannot read the pixels (truncated or corrupt file?)", status);
    }
  }
  int cards = 0;
  if (fits.api->get_hdrspace(fits.file, &cards, nullptr, &status) == 0) {
    for (int k = 1; k <= cards; ++k) {
      char key[FLEN_KEYWORD] = {}, value[FLEN_VALUE] = {}, comment[FLEN_COMMENT] = {};
      if (fits.api->read_keyn(fits.file, k, key, value, comment, &status) != 0) break;
      std::string v = value;
      if (v.size() >= 2 && v.front() == '\'') {
        v = v.substr(1, v.rfind('\'') > 0 ? v.rfind('\'') - 1 : std::string::npos);
        while (!v.empty() && v.back() == ' ') v.pop_back();
      }
      image.header.push_back({key, v, comment});
    }
  }
  return image;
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
    // FITS from disk: cfitsio reads straight into the frame buffer (the one copy).
    FitsHandle fits(name);
    int status = 0;
    if (fits.api->open_diskfile(&fits.file, name.c_str(), READONLY, &status) != 0) {
      fits.file = nullptr;
      throw_fits(name, "not a readable FITS file", status);
    }
    return read_fits_handle(fits, name, static_cast<LONGLONG>(size), &path);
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
  if (looks_like_fits(bytes)) {
    // cfitsio wants a mutable buffer it may not reallocate (READONLY, no realloc function).
    std::vector<std::byte> copy(bytes.begin(), bytes.end());
    // cfitsio reads memory files in whole 2880-byte FITS records: pad the last one (with
    // zeros; a truncated data unit is still caught by the size check in read_fits_handle).
    copy.resize((copy.size() + 2879) / 2880 * 2880, std::byte{0});
    void* buffer = copy.data();
    std::size_t size = copy.size();
    FitsHandle fits(name);
    int status = 0;
    if (fits.api->open_memfile(&fits.file, "memory.fits", READONLY, &buffer, &size, 0, nullptr,
                               &status) != 0) {
      fits.file = nullptr;
      throw_fits(name, "not a readable FITS file", status);
    }
    return read_fits_handle(fits, name, static_cast<LONGLONG>(bytes.size()));
  }
  return decode_raster(bytes, name);
}

void write_fits(const std::filesystem::path& path, const cv::Mat& image,
                std::span<const FitsKeyword> keywords) {
  const std::string name = path.string();
  int bitpix = 0, datatype = 0;
  switch (image.type()) {
    case CV_8UC1:
      bitpix = BYTE_IMG;
      datatype = TBYTE;
      break;
    case CV_16UC1:
      bitpix = USHORT_IMG;
      datatype = TUSHORT;
      break;
    case CV_32FC1:
      bitpix = FLOAT_IMG;
      datatype = TFLOAT;
      break;
    default:
      throw InputError(name + ": only 8-bit, 16-bit and float single-channel images are written");
  }
  check_dimensions(name, image.cols, image.rows);
  const cv::Mat packed = image.isContinuous() ? image : image.clone();
  const std::filesystem::path temporary = path.string() + ".tmp";
  {
    FitsHandle fits(name);
    int status = 0;
    const std::string clobber = "!" + temporary.string();
    if (fits.api->create_file(&fits.file, clobber.c_str(), &status) != 0) {
      fits.file = nullptr;
      throw_fits(name, "cannot create", status);
    }
    long naxes[2] = {image.cols, image.rows};
    if (fits.api->create_img(fits.file, bitpix, 2, naxes, &status) != 0) {
      throw_fits(name, "cannot create the image HDU", status);
    }
    for (const FitsKeyword& k : keywords) {
      char* comment = const_cast<char*>(k.comment.c_str());
      if (const auto* s = std::get_if<std::string>(&k.value)) {
        fits.api->update_key(fits.file, TSTRING, k.name.c_str(), const_cast<char*>(s->c_str()),
                             comment, &status);
      } else if (const auto* d = std::get_if<double>(&k.value)) {
        double v = *d;
        fits.api->update_key(fits.file, TDOUBLE, k.name.c_str(), &v, comment, &status);
      } else if (const auto* i = std::get_if<long long>(&k.value)) {
        LONGLONG v = *i;
        fits.api->update_key(fits.file, TLONGLONG, k.name.c_str(), &v, comment, &status);
      } else if (const auto* b = std::get_if<bool>(&k.value)) {
        int v = *b ? 1 : 0;
        fits.api->update_key(fits.file, TLOGICAL, k.name.c_str(), &v, comment, &status);
      }
      if (status != 0) throw_fits(name, "cannot write keyword " + k.name, status);
    }
    long first[2] = {1, 1};
    if (fits.api->write_pix(fits.file, datatype, first, static_cast<LONGLONG>(packed.total()),
                            packed.data, &status) != 0) {
      throw_fits(name, "cannot write the pixels", status);
    }
    if (fits.api->close_file(fits.file, &status) != 0) {
      fits.file = nullptr;
      throw_fits(name, "cannot close", status);
    }
    fits.file = nullptr;
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) throw InputError(name + ": cannot rename the temporary file: " + error.message());
}

void write_png(const std::filesystem::path& path, const cv::Mat& image) {
  detail::encode_png(path, image);
}

}  // namespace startrack::adapters
