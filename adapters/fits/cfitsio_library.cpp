// dlopen of cfitsio (the FITS writer): its symbol table. See cfitsio_library.hpp.
#include "adapters/fits/cfitsio_library.hpp"

#include "adapters/fits/dynamic_library.hpp"

#ifndef STARTRACK_CFITSIO_SONAME
#error "STARTRACK_CFITSIO_SONAME (e.g. \"libcfitsio.so.10\") is set by adapters/fits/CMakeLists.txt"
#endif

namespace startrack::adapters::detail {

const Cfitsio& cfitsio(std::string_view file) {
  static const LoadedApi<Cfitsio> loaded = load_api<Cfitsio>(
      STARTRACK_CFITSIO_SONAME,  //
      Symbol{"ffgerr", &Cfitsio::get_errstatus}, Symbol{"ffgmsg", &Cfitsio::read_errmsg},
      Symbol{"ffclos", &Cfitsio::close_file}, Symbol{"ffinit", &Cfitsio::create_file},
      Symbol{"ffcrim", &Cfitsio::create_img}, Symbol{"ffuky", &Cfitsio::update_key},
      Symbol{"ffppx", &Cfitsio::write_pix});
  return loaded.get(
      file, "FITS needs cfitsio (" STARTRACK_CFITSIO_SONAME ", Debian package libcfitsio10)");
}

}  // namespace startrack::adapters::detail
