#pragma once
// Our own reader of FITS primary images (internal to adapters/fits, behind image_io.hpp): a
// plain 2-D primary data unit of BITPIX 8, 16, 32, 64, -32 or -64 with BZERO/BSCALE, which is
// every FITS frame startrack reads (cameras, `startrack simulate`, astrometry.net's .new
// files). It replaces cfitsio on the read path because Debian's cfitsio is built with
// libcurl-gnutls: loading it costs a process 27 more shared libraries (~15 ms) for a 1024^2
// frame it reads in well under a millisecond. cfitsio is still used to write FITS
// (image_io.cpp). Tile-compressed images (which live in an extension, NAXIS = 0 in the
// primary header) are refused, as they were with cfitsio.
//
// Pixel types, as cfitsio's equivalent types gave them: BITPIX 8 unscaled -> 8-bit; BITPIX
// 16 with BZERO 32768, BSCALE 1 -> 16-bit; anything else -> float (BZERO + BSCALE * value;
// NaN kept). Rows in stored order (FITS y = 1 is row 0).

#include <cstddef>
#include <filesystem>
#include <span>
#include <string_view>

#include "adapters/fits/image_io.hpp"

namespace startrack::adapters::detail {

// A FITS file in memory.
LoadedImage decode_fits(std::span<const std::byte> bytes, std::string_view name);

// A FITS file on disk of `size_bytes`: the header is read block by block, the data unit in one
// read straight into the frame buffer (the one copy) when its pixels need no widening.
LoadedImage read_fits_file(const std::filesystem::path& path, std::uintmax_t size_bytes);

}  // namespace startrack::adapters::detail
