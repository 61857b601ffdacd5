// libFuzzer target: arbitrary bytes into the image readers (FITS via cfitsio; JPEG, PNG, TIFF
// and PGM via libjpeg-turbo, libpng, libtiff and by hand), and every image they accept into
// the star extractor. The only acceptable outcomes are a LoadedImage or startrack::InputError;
// anything else (crash, sanitizer report, another exception) is a bug.
#include <cstddef>
#include <cstdint>
#include <span>

#include "adapters/fits/image_io.hpp"
#include "core/common/input_error.hpp"
#include "core/image/extract.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto image = startrack::adapters::read_image_from_memory(
        std::as_bytes(std::span<const std::uint8_t>(data, size)), "fuzz-input");
    // Keep iterations fast: extraction on frames up to 1 Mpixel.
    if (image.pixels.pixel_count() <= (1u << 20)) {
      (void)startrack::image::extract_stars(startrack::image::view_of(image.pixels));
    }
  } catch (const startrack::InputError&) {
  }
  return 0;
}
