// dlopen of cfitsio (the FITS writer): its symbol table. See cfitsio_library.hpp.
#include "adapters/fits/cfitsio_library.hpp"

#include <string>
#include <system_error>

#include "adapters/fits/dynamic_library.hpp"
#include "core/common/input_error.hpp"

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
      Symbol{"ffppx", &Cfitsio::write_pix}, Symbol{"ffprec", &Cfitsio::write_record},
      Symbol{"ffopen", &Cfitsio::open_file}, Symbol{"ffmahd", &Cfitsio::move_abs_hdu},
      Symbol{"ffgnrw", &Cfitsio::get_num_rows}, Symbol{"ffgcno", &Cfitsio::get_colnum},
      Symbol{"ffgcv", &Cfitsio::read_col}, Symbol{"ffgky", &Cfitsio::read_key},
      Symbol{"ffcrtb", &Cfitsio::create_tbl}, Symbol{"ffpcl", &Cfitsio::write_col});
  return loaded.get(
      file, "FITS needs cfitsio (" STARTRACK_CFITSIO_SONAME ", Debian package libcfitsio10)");
}

void throw_fits(std::string_view name, std::string_view what, int status) {
  const Cfitsio& cf = cfitsio(name);
  char text[FLEN_STATUS] = {};
  cf.get_errstatus(status, text);
  // cfitsio keeps a message stack; its messages are folded into ours, then cleared.
  std::string detail;
  char message[FLEN_ERRMSG] = {};
  while (cf.read_errmsg(message) != 0) {
    if (!detail.empty()) detail += "; ";
    detail += message;
  }
  throw InputError(std::string(name) + ": " + std::string(what) + " (cfitsio " +
                   std::to_string(status) + ": " + text + (detail.empty() ? "" : "; " + detail) +
                   ")");
}

void write_keywords(FitsHandle& fits, std::string_view name,
                    std::span<const FitsKeyword> keywords) {
  int status = 0;
  for (const FitsKeyword& k : keywords) {
    char* comment = const_cast<char*>(k.comment.c_str());
    if (const auto* s = std::get_if<std::string>(&k.value)) {
      fits.api->update_key(fits.file, TSTRING, k.name.c_str(), const_cast<char*>(s->c_str()),
                           comment, &status);
    } else if (const auto* d = std::get_if<double>(&k.value)) {
      double v = *d;
      fits.api->update_key(fits.file, TDOUBLE, k.name.c_str(), &v, comment, &status);
    } else if (const auto* i = std::get_if<long long>(&k.value)) {
      LONGLONG v = *i;
      fits.api->update_key(fits.file, TLONGLONG, k.name.c_str(), &v, comment, &status);
    } else if (const auto* b = std::get_if<bool>(&k.value)) {
      int v = *b ? 1 : 0;
      fits.api->update_key(fits.file, TLOGICAL, k.name.c_str(), &v, comment, &status);
    }
    if (status != 0) throw_fits(name, "cannot write keyword " + k.name, status);
  }
}

void write_fits_file(const std::filesystem::path& path,
                     const std::function<void(FitsHandle& fits, const std::string& name)>& write) {
  const std::string name = path.string();
  const std::filesystem::path temporary = name + ".tmp";
  {
    FitsHandle fits(name);
    int status = 0;
    const std::string clobber = "!" + temporary.string();
    if (fits.api->create_file(&fits.file, clobber.c_str(), &status) != 0) {
      fits.file = nullptr;
      throw_fits(name, "cannot create", status);
    }
    write(fits, name);
    if (fits.api->close_file(fits.file, &status) != 0) {
      fits.file = nullptr;
      throw_fits(name, "cannot close", status);
    }
    fits.file = nullptr;
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) throw InputError(name + ": cannot rename the temporary file: " + error.message());
}

}  // namespace startrack::adapters::detail
