#pragma once
// The learned fixed-pattern map (core/image/fixed_pattern.hpp) in startrackd's state
// directory, <state_dir>/fixed_pattern.stfpm by default (pixel_correction.fixed_pattern.file).
//
// Format (little-endian): "STFPM1\n\0" (8 bytes), uint32 width_px, uint32 height_px, uint64
// frames fed, width x height uint16 scores (row-major, score x 65535), then the XXH3-64 of
// every byte before it (uint64). Written like every file startrack keeps: a temporary file
// in the same folder, written, fsynced, renamed over the old one, the folder fsynced
// (core/calib/calibration_file.cpp), so a crash leaves the old map or the new one, never half.
//
// A map that cannot be used (truncated, another format, a checksum that does not match, a
// size of 0) is an InputError naming the file and what is wrong; the daemon logs it and
// starts a new map (docs/operations.md).

#include <filesystem>
#include <optional>

#include "core/image/fixed_pattern.hpp"

namespace startrack::daemon {

// nullopt when the file does not exist; throws InputError for one that cannot be used.
std::optional<image::FixedPatternMap> read_fixed_pattern_file(
    const std::filesystem::path& file, const image::FixedPatternOptions& options);

// Writes atomically (above); throws InputError naming the file on any failure.
void write_fixed_pattern_file(const std::filesystem::path& file, const image::FixedPatternMap& map);

}  // namespace startrack::daemon
