// libFuzzer target: arbitrary bytes as a star catalog file (core/catalog: StarCatalog::open,
// which memory-maps the file and checks a SHA-256 of its content), and cone queries on every
// catalog it accepts. Random bytes never match the checksum, so every input of at least a
// header is read twice: as given, and re-sealed (the harness writes the SHA-256 the file
// format defines into the header, as the writer does) so the fuzzer reaches the index checks
// behind it. No entry point skips the check in the reader itself. The only acceptable
// outcomes are a catalog or startrack::InputError.
#include <openssl/evp.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <vector>

#include "core/catalog/catalog_file_format.hpp"
#include "core/catalog/star_catalog.hpp"
#include "core/common/input_error.hpp"
#include "tests/fuzz/fuzz_temp_file.hpp"

namespace {

namespace format = startrack::catalog::format;

void open_and_query(std::span<const std::uint8_t> bytes) {
  try {
    const auto cat =
        startrack::catalog::StarCatalog::open(startrack::fuzz::write_temp_input("catalog", bytes));
    std::vector<std::uint32_t> out;
    for (const Eigen::Vector3d& centre :
         {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, -1),
          Eigen::Vector3d(-0.6, 0.8, 0)}) {
      cat.cone(centre, 0.2, 20.0, out);
      for (std::uint32_t i : out) (void)cat.unit_vector(i);
    }
    if (cat.size() > 0) (void)startrack::catalog::to_astrometry(cat[0]);
  } catch (const startrack::InputError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  open_and_query({data, size});
  if (size < sizeof(format::FileHeader)) return 0;
  format::FileHeader h;
  std::memcpy(&h, data, sizeof h);
  if (h.header_size > size) return 0;
  std::vector<std::uint8_t> sealed(data, data + size);
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  unsigned int n = 0;
  if (ctx == nullptr || EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr) != 1 ||
      EVP_DigestUpdate(ctx, data, format::kChecksummedHeaderBytes) != 1 ||
      EVP_DigestUpdate(ctx, data + h.header_size, size - h.header_size) != 1 ||
      EVP_DigestFinal_ex(ctx, sealed.data() + offsetof(format::FileHeader, content_sha256), &n) !=
          1) {
    std::abort();
  }
  EVP_MD_CTX_free(ctx);
  open_and_query(sealed);
  return 0;
}
