#pragma once
// libtiff, loaded on the first TIFF read (dlopen) instead of linked into every process:
// Debian's libtiff brings libwebp, libzstd, liblzma, libLerc, libjbig and libdeflate, 7 shared
// libraries (~4 ms of dynamic loading on this VM) that a process reading a FITS or JPEG frame
// never uses. The members are named and typed as tiffio.h's declarations (decltype), so every
// call is type-checked as with direct linking. Internal to adapters/fits.

#include <tiffio.h>

#include <string_view>

namespace startrack::adapters::detail {

struct Libtiff {
  decltype(&::TIFFClientOpenExt) TIFFClientOpenExt;
  decltype(&::TIFFClose) TIFFClose;
  decltype(&::TIFFComputeStrip) TIFFComputeStrip;
  decltype(&::TIFFGetField) TIFFGetField;
  decltype(&::TIFFGetFieldDefaulted) TIFFGetFieldDefaulted;
  decltype(&::TIFFIsTiled) TIFFIsTiled;
  decltype(&::TIFFOpenOptionsAlloc) TIFFOpenOptionsAlloc;
  decltype(&::TIFFOpenOptionsFree) TIFFOpenOptionsFree;
  decltype(&::TIFFOpenOptionsSetErrorHandlerExtR) TIFFOpenOptionsSetErrorHandlerExtR;
  decltype(&::TIFFOpenOptionsSetMaxSingleMemAlloc) TIFFOpenOptionsSetMaxSingleMemAlloc;
  decltype(&::TIFFOpenOptionsSetWarningHandlerExtR) TIFFOpenOptionsSetWarningHandlerExtR;
  decltype(&::TIFFRGBAImageOK) TIFFRGBAImageOK;
  decltype(&::TIFFReadEncodedStrip) TIFFReadEncodedStrip;
  decltype(&::TIFFReadRGBAImageOriented) TIFFReadRGBAImageOriented;
  decltype(&::TIFFReadTile) TIFFReadTile;
  decltype(&::TIFFScanlineSize) TIFFScanlineSize;
  decltype(&::TIFFStripSize) TIFFStripSize;
  decltype(&::TIFFTileRowSize) TIFFTileRowSize;
  decltype(&::TIFFTileSize) TIFFTileSize;
};

// The library (STARTRACK_LIBTIFF_SONAME, found at configure time), loaded once per process
// (thread-safe). Throws InputError naming `file` when it cannot be loaded.
const Libtiff& libtiff(std::string_view file);

}  // namespace startrack::adapters::detail
