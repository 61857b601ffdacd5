// dlopen of cfitsio (the FITS writer). See cfitsio_library.hpp.
#include "adapters/fits/cfitsio_library.hpp"

#include <string>

#include "adapters/fits/dynamic_library.hpp"
#include "core/common/input_error.hpp"

#ifndef STARTRACK_CFITSIO_SONAME
#error "STARTRACK_CFITSIO_SONAME (e.g. \"libcfitsio.so.10\") is set by adapters/fits/CMakeLists.txt"
#endif

namespace startrack::adapters::detail {
namespace {

struct Loaded {
  Cfitsio api{};
  std::string error;  // empty when every symbol resolved
};

Loaded load() {
  Loaded l;
  // Never closed: the library stays for the life of the process, as a linked one would.
  void* library = open_library(STARTRACK_CFITSIO_SONAME, l.error);
  if (library == nullptr) return l;
  Cfitsio& a = l.api;
  resolve(library, "ffgerr", a.get_errstatus, l.error);
  resolve(library, "ffgmsg", a.read_errmsg, l.error);
  resolve(library, "ffclos", a.close_file, l.error);
  resolve(library, "ffinit", a.create_file, l.error);
  resolve(library, "ffcrim", a.create_img, l.error);
  resolve(library, "ffuky", a.update_key, l.error);
  resolve(library, "ffppx", a.write_pix, l.error);
  return l;
}

}  // namespace

const Cfitsio& cfitsio(std::string_view file) {
  static const Loaded loaded = load();
  if (!loaded.error.empty()) {
    throw InputError(std::string(file) +
                     ": FITS needs cfitsio (" STARTRACK_CFITSIO_SONAME
                     ", Debian package libcfitsio10), which cannot be loaded: " +
                     loaded.error);
  }
  return loaded.api;
}

}  // namespace startrack::adapters::detail
