// libFuzzer target: arbitrary bytes as a pattern database image (core/ident:
// PatternDatabase::from_image, which runs the same validation as open() on a memory-mapped
// file), and star, bucket and cone queries on every database it accepts. Random bytes never
// match the checksum (XXH3-128 for version 2, SHA-256 for version 1, over the image with the
// checksum field zeroed), so every input of at least a header is validated twice: as given,
// and re-sealed by the harness (the checksum its header's version names, as the builder
// writes it) so the fuzzer reaches the structural checks behind it. No entry point skips the
// check in the reader itself. The only acceptable outcomes are a database or
// startrack::InputError.
#include <openssl/evp.h>
#define XXH_INLINE_ALL
#include <xxhash.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "core/common/input_error.hpp"
#include "core/ident/database_format.hpp"
#include "core/ident/pattern_database.hpp"

namespace {

using startrack::ident::DbHeader;

void validate_and_query(std::vector<std::byte> image) {
  try {
    const auto db = startrack::ident::PatternDatabase::from_image(std::move(image), "fuzz-input");
    for (std::uint32_t i = 0; i < db.stars().size() && i < 4; ++i) {
      (void)db.star_unit(i);
      (void)db.star_astrometry(i);
    }
    for (const std::array<int, 5>& bins :
         {std::array<int, 5>{0, 0, 0, 0, 0}, std::array<int, 5>{1, 2, 3, 4, 5},
          std::array<int, 5>{-1, 1000000, 7, 0, 2}}) {
      for (const auto& p : db.bucket(bins)) (void)db.star_unit(p.stars[0]);
    }
    std::vector<std::uint32_t> out;
    for (const Eigen::Vector3d& centre : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 0, 1),
                                          Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(0, 1, 0)}) {
      db.cone(centre, 0.3, 20.0, out);
      for (std::uint32_t i : out) (void)db.star_unit(i);
    }
  } catch (const startrack::InputError&) {
  }
}

// The image with the checksum its header's version names (the builder's computation).
std::vector<std::byte> sealed(const std::uint8_t* data, std::size_t size) {
  std::vector<std::byte> image(size);
  std::memcpy(image.data(), data, size);
  DbHeader h;
  std::memcpy(&h, data, sizeof h);
  std::memset(h.checksum, 0, sizeof h.checksum);
  std::uint8_t digest[32] = {};
  if (h.version == startrack::ident::kDbVersionSha256) {
    EVP_MD_CTX* ctx = EVP_MD_CTX_new();
    unsigned int n = 0;
    if (ctx == nullptr || EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr) != 1 ||
        EVP_DigestUpdate(ctx, &h, sizeof h) != 1 ||
        EVP_DigestUpdate(ctx, data + sizeof h, size - sizeof h) != 1 ||
        EVP_DigestFinal_ex(ctx, digest, &n) != 1) {
      std::abort();
    }
    EVP_MD_CTX_free(ctx);
  } else {
    XXH3_state_t* state = XXH3_createState();
    XXH3_128bits_reset(state);
    XXH3_128bits_update(state, &h, sizeof h);
    XXH3_128bits_update(state, data + sizeof h, size - sizeof h);
    XXH128_canonical_t canonical;
    XXH128_canonicalFromHash(&canonical, XXH3_128bits_digest(state));
    XXH3_freeState(state);
    std::memcpy(digest, canonical.digest, sizeof canonical.digest);
  }
  std::memcpy(image.data() + offsetof(DbHeader, checksum), digest, sizeof digest);
  return image;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::byte> image(size);
  if (size > 0) std::memcpy(image.data(), data, size);
  validate_and_query(std::move(image));
  if (size >= sizeof(DbHeader)) validate_and_query(sealed(data, size));
  return 0;
}
