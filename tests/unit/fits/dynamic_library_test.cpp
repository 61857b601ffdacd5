// Tests of the shared dlopen loader of cfitsio and libtiff (adapters/fits/dynamic_library.hpp),
// on libm, which every process already has, and on names that do not exist.
#include "adapters/fits/dynamic_library.hpp"

#include <gtest/gtest.h>

#include <string>

#include "core/common/input_error.hpp"

namespace startrack::adapters::detail {
namespace {

struct Libm {
  double (*cos)(double);
  double (*sqrt)(double);
};

std::string message_of(const LoadedApi<Libm>& loaded) {
  try {
    (void)loaded.get("frame.x", "X needs libm (libm.so.6, Debian package libc6)");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(DynamicLibrary, ResolvesEverySymbolOfTheTable) {
  const LoadedApi<Libm> loaded =
      load_api<Libm>("libm.so.6", Symbol{"cos", &Libm::cos}, Symbol{"sqrt", &Libm::sqrt});
  EXPECT_EQ(loaded.error, "");
  const Libm& libm = loaded.get("frame.x", "X needs libm");
  EXPECT_EQ(libm.cos(0.0), 1.0);
  EXPECT_EQ(libm.sqrt(16.0), 4.0);
}

TEST(DynamicLibrary, AMissingLibraryIsNamedWithTheFileAndDlerror) {
  const LoadedApi<Libm> loaded =
      load_api<Libm>("libstartrack-none.so.0", Symbol{"cos", &Libm::cos});
  EXPECT_EQ(loaded.api.cos, nullptr);
  const std::string message = message_of(loaded);
  EXPECT_EQ(message.rfind("frame.x: X needs libm (libm.so.6, Debian package libc6), which cannot "
                          "be loaded: libstartrack-none.so.0",
                          0),
            0u)
      << message;
}

TEST(DynamicLibrary, TheFirstMissingSymbolIsNamed) {
  const LoadedApi<Libm> loaded =
      load_api<Libm>("libm.so.6", Symbol{"startrack_none_1", &Libm::cos},
                     Symbol{"sqrt", &Libm::sqrt}, Symbol{"startrack_none_2", &Libm::cos});
  EXPECT_EQ(loaded.api.cos, nullptr);
  EXPECT_NE(loaded.api.sqrt, nullptr);
  EXPECT_EQ(message_of(loaded),
            "frame.x: X needs libm (libm.so.6, Debian package libc6), which cannot be loaded: "
            "symbol startrack_none_1 missing");
}

}  // namespace
}  // namespace startrack::adapters::detail
