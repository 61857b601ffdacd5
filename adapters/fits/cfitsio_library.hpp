#pragma once
// cfitsio, the FITS writer (fits_reader.hpp reads), loaded on the first FITS write (dlopen)
// instead of linked into every process: Debian's libcfitsio is built with libcurl-gnutls (remote
// files), which brings ~30 shared libraries (GnuTLS, Kerberos, LDAP, SSH, ...) that cost a process
// ~10-20 ms of dynamic loading on this VM even when it never touches a FITS file (`startrack solve`
// on a JPEG). The pointers have the exact types of fitsio.h's declarations (decltype), so every
// call is type-checked as with direct linking. Internal to adapters/fits.

#include <fitsio.h>

#include <filesystem>
#include <functional>
#include <span>
#include <string_view>

#include "adapters/fits/image_io.hpp"

namespace startrack::adapters::detail {

struct Cfitsio {
  decltype(&ffgerr) get_errstatus;
  decltype(&ffgmsg) read_errmsg;
  decltype(&ffclos) close_file;
  decltype(&ffinit) create_file;
  decltype(&ffcrim) create_img;
  decltype(&ffuky) update_key;
  decltype(&ffppx) write_pix;
  decltype(&ffprec) write_record;
  // Binary tables (fits_table.hpp): read and write.
  decltype(&ffopen) open_file;
  decltype(&ffmahd) move_abs_hdu;
  decltype(&ffgnrw) get_num_rows;
  decltype(&ffgcno) get_colnum;
  decltype(&ffgcv) read_col;
  decltype(&ffgky) read_key;
  decltype(&ffcrtb) create_tbl;
  decltype(&ffpcl) write_col;
};

// The library (STARTRACK_CFITSIO_SONAME, found at configure time), loaded once per process
// (thread-safe). Throws InputError naming `file` when it cannot be loaded.
const Cfitsio& cfitsio(std::string_view file);

// Throws InputError "<name>: <what> (cfitsio <status>: <text>; <message stack>)", clearing
// cfitsio's message stack.
[[noreturn]] void throw_fits(std::string_view name, std::string_view what, int status);

// The library (loaded here, InputError naming the file if it cannot be) and the open file,
// closed on every path out.
struct FitsHandle {
  const Cfitsio* api;
  fitsfile* file = nullptr;
  explicit FitsHandle(std::string_view name) : api(&cfitsio(name)) {}
  FitsHandle(const FitsHandle&) = delete;
  FitsHandle& operator=(const FitsHandle&) = delete;
  ~FitsHandle() {
    if (file != nullptr) {
      int status = 0;
      api->close_file(file, &status);
    }
  }
};

// Writes `keywords` into the current HDU of `fits` (throws naming `name` and the keyword).
void write_keywords(FitsHandle& fits, std::string_view name, std::span<const FitsKeyword> keywords);

// Writes a new FITS file at `path` so that a reader never sees it half written: cfitsio
// creates `path`.tmp, `write` fills it (its HDUs, keywords, data; throwing with throw_fits
// on failure), then it is closed and renamed over `path`. Errors name `path`.
void write_fits_file(const std::filesystem::path& path,
                     const std::function<void(FitsHandle& fits, const std::string& name)>& write);

}  // namespace startrack::adapters::detail
