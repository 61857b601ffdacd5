#pragma once
// Loading a shared library on first use (dlopen) instead of linking it into every process:
// the one loader cfitsio_library.cpp and libtiff_library.cpp share, each of them only listing
// its symbols. Internal to adapters/fits.
//
//   const Api& api(std::string_view file) {
//     static const LoadedApi<Api> loaded = load_api<Api>(
//         "libfoo.so.1", Symbol{"foo_open", &Api::open}, Symbol{"foo_close", &Api::close});
//     return loaded.get(file, "FOO needs libfoo (libfoo.so.1, Debian package libfoo1)");
//   }

#include <dlfcn.h>

#include <string>
#include <string_view>

#include "core/common/input_error.hpp"

namespace startrack::adapters::detail {

// One entry of a symbol table: the symbol's name in the library and the member of Api that
// holds its address (a pointer with the exact type of the symbol's declaration, decltype).
template <typename Api, typename Pointer>
struct Symbol {
  constexpr Symbol(const char* symbol_name, Pointer Api::*api_member)
      : name(symbol_name), member(api_member) {}
  const char* name;
  Pointer Api::*member;
};

// The table filled in by load_api, or why it could not be.
template <typename Api>
struct LoadedApi {
  Api api{};
  std::string error;  // empty when the library loaded and every symbol resolved

  // The table; throws InputError "<file>: <needs>, which cannot be loaded: <error>" when the
  // library or one of its symbols is missing. `needs` says what the file needs the library
  // for, its soname and the Debian package that ships it.
  const Api& get(std::string_view file, std::string_view needs) const {
    if (!error.empty()) {
      throw InputError(std::string(file) + ": " + std::string(needs) +
                       ", which cannot be loaded: " + error);
    }
    return api;
  }
};

// dlopen(soname) for the life of the process (never closed, as a linked library); nullptr
// and the reason (dlerror) in `error` when it cannot be loaded.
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

// Loads `soname` (open_library) and resolves every symbol of the table into an Api. Call it
// once per process, to initialise a function-local static (thread-safe).
template <typename Api, typename... Pointers>
LoadedApi<Api> load_api(const char* soname, const Symbol<Api, Pointers>&... symbols) {
  LoadedApi<Api> loaded;
  void* library = open_library(soname, loaded.error);
  if (library == nullptr) return loaded;
  (resolve(library, symbols.name, loaded.api.*symbols.member, loaded.error), ...);
  return loaded;
}

}  // namespace startrack::adapters::detail
