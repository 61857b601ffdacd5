// dlopen of cfitsio. See cfitsio_library.hpp.
#include "adapters/fits/cfitsio_library.hpp"

#include <dlfcn.h>

#include <string>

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

template <typename Pointer>
void resolve(void* library, const char* symbol, Pointer& out, std::string& error) {
  void* address = ::dlsym(library, symbol);
  if (address == nullptr) {
    if (error.empty()) error = std::string("symbol ") + symbol + " missing";
    return;
  }
  out = reinterpret_cast<Pointer>(address);
}

Loaded load() {
  Loaded l;
  // Never closed: the library stays for the life of the process, as a linked one would.
  void* library = ::dlopen(STARTRACK_CFITSIO_SONAME, RTLD_NOW | RTLD_LOCAL);
  if (library == nullptr) {
    const char* why = ::dlerror();
    l.error = why != nullptr ? why : "dlopen failed";
    return l;
  }
  Cfitsio& a = l.api;
  resolve(library, "ffgerr", a.get_errstatus, l.error);
  resolve(library, "ffgmsg", a.read_errmsg, l.error);
  resolve(library, "ffclos", a.close_file, l.error);
  resolve(library, "ffgipr", a.get_img_param, l.error);
  resolve(library, "ffgiet", a.get_img_equivtype, l.error);
  resolve(library, "ffghadll", a.get_hduaddrll, l.error);
  resolve(library, "ffgpxv", a.read_pix, l.error);
  resolve(library, "ffghsp", a.get_hdrspace, l.error);
  resolve(library, "ffgkyn", a.read_keyn, l.error);
  resolve(library, "ffdkopn", a.open_diskfile, l.error);
  resolve(library, "ffomem", a.open_memfile, l.error);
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
