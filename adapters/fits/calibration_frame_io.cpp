#include "adapters/fits/calibration_frame_io.hpp"

#include <string>

#include "adapters/fits/image_io.hpp"
#include "core/common/input_error.hpp"

namespace startrack::adapters {

namespace {

LoadedImage read_calibration_frame(const std::filesystem::path& file, const std::string& what) {
  LoadedImage loaded;
  try {
    loaded = read_image(file);
  } catch (const InputError& e) {
    throw InputError(what + ": " + e.what());  // read_image names the file
  }
  if (loaded.format == "jpeg") {
    throw InputError(what + " " + file.string() +
                     " is a JPEG (lossy compression changes every pixel's value): give it as "
                     "FITS, PNG, TIFF or PGM");
  }
  return loaded;
}

}  // namespace

image::DarkFlat read_dark_flat(const std::optional<std::filesystem::path>& dark_file,
                               const std::optional<std::filesystem::path>& flat_file) {
  std::optional<LoadedImage> dark, flat;
  std::optional<image::CalibrationFrameInput> dark_in, flat_in;
  if (dark_file) {
    dark = read_calibration_frame(*dark_file, "dark frame");
    dark_in = image::CalibrationFrameInput{image::view_of(dark->pixels), dark->bit_depth,
                                           dark_file->string()};
  }
  if (flat_file) {
    flat = read_calibration_frame(*flat_file, "flat frame");
    flat_in = image::CalibrationFrameInput{image::view_of(flat->pixels), flat->bit_depth,
                                           flat_file->string()};
  }
  return image::make_dark_flat(dark_in ? &*dark_in : nullptr, flat_in ? &*flat_in : nullptr);
}

}  // namespace startrack::adapters
