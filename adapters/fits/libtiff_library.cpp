// dlopen of libtiff: its symbol table. See libtiff_library.hpp.
#include "adapters/fits/libtiff_library.hpp"

#include "adapters/fits/dynamic_library.hpp"

#ifndef STARTRACK_LIBTIFF_SONAME
#error "STARTRACK_LIBTIFF_SONAME (e.g. \"libtiff.so.6\") is set by adapters/fits/CMakeLists.txt"
#endif

namespace startrack::adapters::detail {

const Libtiff& libtiff(std::string_view file) {
  using L = Libtiff;
  static const LoadedApi<Libtiff> loaded = load_api<Libtiff>(
      STARTRACK_LIBTIFF_SONAME,  //
      Symbol{"TIFFClientOpenExt", &L::TIFFClientOpenExt}, Symbol{"TIFFClose", &L::TIFFClose},
      Symbol{"TIFFComputeStrip", &L::TIFFComputeStrip}, Symbol{"TIFFGetField", &L::TIFFGetField},
      Symbol{"TIFFGetFieldDefaulted", &L::TIFFGetFieldDefaulted},
      Symbol{"TIFFIsTiled", &L::TIFFIsTiled},
      Symbol{"TIFFOpenOptionsAlloc", &L::TIFFOpenOptionsAlloc},
      Symbol{"TIFFOpenOptionsFree", &L::TIFFOpenOptionsFree},
      Symbol{"TIFFOpenOptionsSetErrorHandlerExtR", &L::TIFFOpenOptionsSetErrorHandlerExtR},
      Symbol{"TIFFOpenOptionsSetMaxSingleMemAlloc", &L::TIFFOpenOptionsSetMaxSingleMemAlloc},
      Symbol{"TIFFOpenOptionsSetWarningHandlerExtR", &L::TIFFOpenOptionsSetWarningHandlerExtR},
      Symbol{"TIFFRGBAImageOK", &L::TIFFRGBAImageOK},
      Symbol{"TIFFReadEncodedStrip", &L::TIFFReadEncodedStrip},
      Symbol{"TIFFReadRGBAImageOriented", &L::TIFFReadRGBAImageOriented},
      Symbol{"TIFFReadTile", &L::TIFFReadTile}, Symbol{"TIFFScanlineSize", &L::TIFFScanlineSize},
      Symbol{"TIFFStripSize", &L::TIFFStripSize}, Symbol{"TIFFTileRowSize", &L::TIFFTileRowSize},
      Symbol{"TIFFTileSize", &L::TIFFTileSize});
  return loaded.get(file,
                    "TIFF needs libtiff (" STARTRACK_LIBTIFF_SONAME ", Debian package libtiff6)");
}

}  // namespace startrack::adapters::detail
