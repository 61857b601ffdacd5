#pragma once
// Dark and flat frames from files, for `startrack solve --dark/--flat` and startrackd's
// pixel_correction.dark_frame / flat_frame (docs/operations.md): read by read_image
// (image_io.hpp: FITS, PNG, TIFF, PGM), checked, and prepared by core's make_dark_flat
// (core/image/pixel_correction.hpp). Each error is an InputError naming the file and the bad
// value: unreadable or malformed file, a JPEG (lossy: a dark or flat must keep every
// pixel's value), a negative or non-finite dark pixel, a zero, negative or non-finite flat
// pixel, a dark and flat of different sizes.
// The checks against the frames themselves (size, bit depth) are core's check_frame_matches,
// made on every frame solved (and at start by the daemon when the source's size is known).

#include <filesystem>
#include <optional>

#include "core/image/pixel_correction.hpp"

namespace startrack::adapters {

image::DarkFlat read_dark_flat(const std::optional<std::filesystem::path>& dark_file,
                               const std::optional<std::filesystem::path>& flat_file);

}  // namespace startrack::adapters
