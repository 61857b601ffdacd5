#pragma once
// A header-only FITS file carrying a celestial WCS (what astrometry.net writes as .wcs):
// TAN for a distortion-free solution, TAN-SIP otherwise (core/solve/sip_wcs.hpp holds the
// fit and the conventions). Plain 2880-byte FITS header records, fixed-format cards, read by
// astropy.wcs, wcslib, cfitsio and astrometry.net's wcsinfo.

#include <filesystem>
#include <string>

#include "core/solve/sip_wcs.hpp"

namespace startrack::adapters {

// What the header's COMMENT cards say about where the WCS came from.
struct WcsProvenance {
  std::string source;        // the solved image's file name
  std::string sensor_model;  // e.g. "pinhole (identification)" or "physical (calibration id)"
};

// The header text: whole 80-character cards, END, padded with spaces to a multiple of 2880.
std::string wcs_header_text(const solve::TanSipWcs& wcs, const WcsProvenance& provenance);

// Writes wcs_header_text to `path` (through a temporary file and a rename, so a reader never
// sees half a header). Throws InputError naming the file when it cannot be written.
void write_wcs_file(const std::filesystem::path& path, const solve::TanSipWcs& wcs,
                    const WcsProvenance& provenance);

}  // namespace startrack::adapters
