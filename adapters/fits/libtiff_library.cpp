// dlopen of libtiff. See libtiff_library.hpp.
#include "adapters/fits/libtiff_library.hpp"

#include <string>

#include "adapters/fits/dynamic_library.hpp"
#include "core/common/input_error.hpp"

#ifndef STARTRACK_LIBTIFF_SONAME
#error "STARTRACK_LIBTIFF_SONAME (e.g. \"libtiff.so.6\") is set by adapters/fits/CMakeLists.txt"
#endif

namespace startrack::adapters::detail {
namespace {

struct Loaded {
  Libtiff api{};
  std::string error;  // empty when every symbol resolved
};

Loaded load() {
  Loaded l;
  void* library = open_library(STARTRACK_LIBTIFF_SONAME, l.error);
  if (library == nullptr) return l;
  Libtiff& a = l.api;
  resolve(library, "TIFFClientOpenExt", a.TIFFClientOpenExt, l.error);
  resolve(library, "TIFFClose", a.TIFFClose, l.error);
  resolve(library, "TIFFComputeStrip", a.TIFFComputeStrip, l.error);
  resolve(library, "TIFFGetField", a.TIFFGetField, l.error);
  resolve(library, "TIFFGetFieldDefaulted", a.TIFFGetFieldDefaulted, l.error);
  resolve(library, "TIFFIsTiled", a.TIFFIsTiled, l.error);
  resolve(library, "TIFFOpenOptionsAlloc", a.TIFFOpenOptionsAlloc, l.error);
  resolve(library, "TIFFOpenOptionsFree", a.TIFFOpenOptionsFree, l.error);
  resolve(library, "TIFFOpenOptionsSetErrorHandlerExtR", a.TIFFOpenOptionsSetErrorHandlerExtR,
          l.error);
  resolve(library, "TIFFOpenOptionsSetMaxSingleMemAlloc", a.TIFFOpenOptionsSetMaxSingleMemAlloc,
          l.error);
  resolve(library, "TIFFOpenOptionsSetWarningHandlerExtR", a.TIFFOpenOptionsSetWarningHandlerExtR,
          l.error);
  resolve(library, "TIFFRGBAImageOK", a.TIFFRGBAImageOK, l.error);
  resolve(library, "TIFFReadEncodedStrip", a.TIFFReadEncodedStrip, l.error);
  resolve(library, "TIFFReadRGBAImageOriented", a.TIFFReadRGBAImageOriented, l.error);
  resolve(library, "TIFFReadTile", a.TIFFReadTile, l.error);
  resolve(library, "TIFFScanlineSize", a.TIFFScanlineSize, l.error);
  resolve(library, "TIFFStripSize", a.TIFFStripSize, l.error);
  resolve(library, "TIFFTileRowSize", a.TIFFTileRowSize, l.error);
  resolve(library, "TIFFTileSize", a.TIFFTileSize, l.error);
  return l;
}

}  // namespace

const Libtiff& libtiff(std::string_view file) {
  static const Loaded loaded = load();
  if (!loaded.error.empty()) {
    throw InputError(std::string(file) +
                     ": TIFF needs libtiff (" STARTRACK_LIBTIFF_SONAME
                     ", Debian package libtiff6), which cannot be loaded: " +
                     loaded.error);
  }
  return loaded.api;
}

}  // namespace startrack::adapters::detail
