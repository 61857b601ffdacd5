#pragma once
// FITS binary tables of numbers, via cfitsio (loaded on first use, cfitsio_library.hpp): read
// for `startrack solve --centroids` (solve-field's .xyls: X, Y, FLUX in the first extension),
// written for `startrack solve --corr-dir` (the matched stars, as solve-field's .corr). Values
// are kept exactly as stored: FITS's 1-based pixel positions are converted by the caller, at
// the file edge (docs/conventions.md). Every failure throws InputError naming the file.

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "adapters/fits/image_io.hpp"

namespace startrack::adapters {

// One numeric column.
struct FitsTableColumn {
  std::string name;      // TTYPEn
  std::string unit;      // TUNITn ("" = none)
  bool integer = false;  // written as 64-bit integers (TFORM K), else doubles (TFORM D)
  std::vector<double> values;
};

// The first binary-table extension of a file, as read.
struct FitsTableRead {
  long rows = 0;
  // The integer keyword `name` of the table's header, else of the primary header.
  std::optional<long long> image_width_px, image_height_px;  // IMAGEW, IMAGEH
};

// Reads the columns `names` (case-insensitive; a missing column in `required` throws, one in
// `optional` gives an empty vector) of the first binary table (HDU 2) of `path`, and its
// IMAGEW/IMAGEH keywords. Columns come back in the order of `required` then `optional`.
std::vector<std::vector<double>> read_fits_table(const std::filesystem::path& path,
                                                 std::span<const std::string> required,
                                                 std::span<const std::string> optional,
                                                 FitsTableRead& info);

// Writes an empty primary HDU and one binary table of `columns` (all of one length) with
// `keywords` in the table's header, through a temporary file and a rename.
void write_fits_table(const std::filesystem::path& path, std::span<const FitsTableColumn> columns,
                      std::span<const FitsKeyword> keywords = {});

}  // namespace startrack::adapters
