#pragma once
// Loading a shared library on first use (dlopen) instead of linking it into every process:
// the one path cfitsio_library.cpp and libtiff_library.cpp share. Internal to adapters/fits.

#include <dlfcn.h>

#include <string>

namespace startrack::adapters::detail {

// dlopen(soname) for the life of the process (never closed, as a linked library); nullptr
// and the reason in `error` when it cannot be loaded.
inline void* open_library(const char* soname, std::string& error) {
  void* library = ::dlopen(soname, RTLD_NOW | RTLD_LOCAL);
  if (library == nullptr) {
    const char* why = ::dlerror();
    error = why != nullptr ? why : "dlopen failed";
  }
  return library;
}

// out = the address of `symbol` with the exact type of its declaration; the first missing
// symbol is named in `error`.
template <typename Pointer>
void resolve(void* library, const char* symbol, Pointer& out, std::string& error) {
  void* address = ::dlsym(library, symbol);
  if (address == nullptr) {
    if (error.empty()) error = std::string("symbol ") + symbol + " missing";
    return;
  }
  out = reinterpret_cast<Pointer>(address);
}

}  // namespace startrack::adapters::detail
