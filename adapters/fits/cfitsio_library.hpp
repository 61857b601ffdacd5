#pragma once
// cfitsio, the FITS writer (fits_reader.hpp reads), loaded on the first FITS write (dlopen)
// instead of linked into every process: Debian's libcfitsio is built with libcurl-gnutls (remote
// files), which brings ~30 shared libraries (GnuTLS, Kerberos, LDAP, SSH, ...) that cost a process
// ~10-20 ms of dynamic loading on this VM even when it never touches a FITS file (`startrack solve`
// on a JPEG). The pointers have the exact types of fitsio.h's declarations (decltype), so every
// call is type-checked as with direct linking. Internal to adapters/fits.

#include <fitsio.h>

#include <string_view>

namespace startrack::adapters::detail {

struct Cfitsio {
  decltype(&ffgerr) get_errstatus;
  decltype(&ffgmsg) read_errmsg;
  decltype(&ffclos) close_file;
  decltype(&ffinit) create_file;
  decltype(&ffcrim) create_img;
  decltype(&ffuky) update_key;
  decltype(&ffppx) write_pix;
};

// The library (STARTRACK_CFITSIO_SONAME, found at configure time), loaded once per process
// (thread-safe). Throws InputError naming `file` when it cannot be loaded.
const Cfitsio& cfitsio(std::string_view file);

}  // namespace startrack::adapters::detail
