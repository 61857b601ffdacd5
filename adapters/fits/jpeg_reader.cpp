// JPEG via libjpeg-turbo, decoded straight to grey. See raster_codecs.hpp.
//
// libjpeg reports errors through a callback that must not return; it long-jumps back to
// run_decoder(), whose frame holds no object with a destructor (everything lives in the
// caller's JpegDecoder and LoadedImage), so no destructor is ever skipped.
#include <csetjmp>
#include <cstdio>  // jpeglib.h needs FILE and size_t declared first
#include <cstring>
#include <string>

#include <jerror.h>
#include <jpeglib.h>

#include "adapters/fits/raster_codecs.hpp"
#include "core/common/input_error.hpp"

namespace startrack::adapters::detail {
namespace {

struct JpegError {
  jpeg_error_mgr manager;  // first: libjpeg hands back a pointer to it
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void on_error_exit(j_common_ptr cinfo) {
  auto* error = reinterpret_cast<JpegError*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, error->message);
  std::longjmp(error->jump, 1);
}

// Warnings (level -1) that mean pixels are missing or wrong are errors: libjpeg would fill a
// truncated frame with grey and carry on. Benign ones (extra bytes before a marker, odd JFIF
// headers) and trace messages (level >= 0) are ignored.
void on_message(j_common_ptr cinfo, int level) {
  if (level >= 0) return;
  const int code = cinfo->err->msg_code;
  if (code == JWRN_JPEG_EOF || code == JWRN_HIT_MARKER || code == JWRN_MUST_RESYNC) {
    on_error_exit(cinfo);
  }
}

struct JpegDecoder {
  jpeg_decompress_struct cinfo{};
  JpegError error{};
  bool created = false;
  JpegDecoder() = default;
  JpegDecoder(const JpegDecoder&) = delete;
  JpegDecoder& operator=(const JpegDecoder&) = delete;
  ~JpegDecoder() {
    if (created) jpeg_destroy_decompress(&cinfo);
  }
};

// False (with d.error.message set) when libjpeg reported an error. Throws InputError for a
// frame beyond the size limit.
bool run_decoder(JpegDecoder& d, std::span<const std::byte> bytes, std::string_view name,
                 image::Image& pixels) {
  d.cinfo.err = jpeg_std_error(&d.error.manager);
  d.error.manager.error_exit = on_error_exit;
  d.error.manager.emit_message = on_message;
  if (setjmp(d.error.jump) != 0) return false;
  jpeg_create_decompress(&d.cinfo);
  d.created = true;
  jpeg_mem_src(&d.cinfo, reinterpret_cast<const unsigned char*>(bytes.data()),
               static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(&d.cinfo, TRUE);
  check_dimensions(name, d.cinfo.image_width, d.cinfo.image_height);
  // Grey out: from YCbCr libjpeg decodes the Y component only (no chroma IDCT, no upsampling,
  // no colour conversion); RGB JPEGs get the BT.601 weights; CMYK is refused by libjpeg.
  d.cinfo.out_color_space = JCS_GRAYSCALE;
  d.cinfo.dct_method = JDCT_ISLOW;  // the accurate integer IDCT (libjpeg's and OpenCV's default)
  jpeg_start_decompress(&d.cinfo);
  if (d.cinfo.output_components != 1) {
    std::snprintf(d.error.message, sizeof d.error.message, "%d output components",
                  d.cinfo.output_components);
    return false;
  }
  pixels = image::Image(static_cast<int>(d.cinfo.output_width),
                        static_cast<int>(d.cinfo.output_height), image::PixelType::kU8);
  JSAMPROW rows[8];
  while (d.cinfo.output_scanline < d.cinfo.output_height) {
    const JDIMENSION first = d.cinfo.output_scanline;
    JDIMENSION n = 0;
    for (; n < 8 && first + n < d.cinfo.output_height; ++n) {
      rows[n] = pixels.row<JSAMPLE>(static_cast<int>(first + n));
    }
    if (jpeg_read_scanlines(&d.cinfo, rows, n) == 0) {
      std::snprintf(d.error.message, sizeof d.error.message, "no data at row %u", first);
      return false;
    }
  }
  jpeg_finish_decompress(&d.cinfo);
  return true;
}

}  // namespace

bool looks_like_jpeg(std::span<const std::byte> bytes) {
  return bytes.size() >= 3 && bytes[0] == std::byte{0xFF} && bytes[1] == std::byte{0xD8} &&
         bytes[2] == std::byte{0xFF};
}

LoadedImage decode_jpeg(std::span<const std::byte> bytes, std::string_view name) {
  LoadedImage image;
  image.format = "jpeg";
  image.bit_depth = 8;
  JpegDecoder decoder;
  if (!run_decoder(decoder, bytes, name, image.pixels)) {
    throw InputError(std::string(name) + ": not a readable JPEG file (truncated or corrupt?): " +
                     decoder.error.message);
  }
  return image;
}

}  // namespace startrack::adapters::detail
