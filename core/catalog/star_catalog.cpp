#include "core/catalog/star_catalog.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <utility>

#include "core/catalog/catalog_file_format.hpp"
#include "core/catalog/sha256.hpp"
#include "core/catalog/spatial_index.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::catalog {
namespace {

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& problem) {
  throw InputError("catalog file " + path.string() + ": " + problem);
}

}  // namespace

astro::CatalogAstrometry to_astrometry(const CatalogStar& star) {
  astro::CatalogAstrometry a;
  a.ra_rad = star.ra_rad;
  a.dec_rad = star.dec_rad;
  // ERFA wants d(RA)/dt; the catalog holds mu_alpha* = d(RA)/dt cos(Dec). No catalog star
  // sits within 1e-9 rad of a pole, so the division is safe.
  a.pm_ra_rad_per_yr = star.pm_ra_cosdec_rad_per_yr / std::cos(star.dec_rad);
  a.pm_dec_rad_per_yr = star.pm_dec_rad_per_yr;
  a.parallax_arcsec = static_cast<double>(star.parallax_mas) / 1000.0;
  a.radial_velocity_km_s = 0.0;
  return a;
}

Eigen::Vector3d icrs_unit_vector(const CatalogStar& star) {
  const double c = std::cos(star.dec_rad);
  return {c * std::cos(star.ra_rad), c * std::sin(star.ra_rad), std::sin(star.dec_rad)};
}

StarCatalog StarCatalog::open(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    fail(path, std::string("cannot open: ") + std::strerror(errno) +
                   " (build it with `startrack catalog build`)");
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    fail(path, std::string("cannot stat: ") + std::strerror(e));
  }
  if (S_ISDIR(st.st_mode)) {
    ::close(fd);
    fail(path, "is a directory, not a star catalog (.stcat)");
  }
  const auto size = static_cast<std::size_t>(st.st_size);
  if (size < sizeof(format::FileHeader)) {
    ::close(fd);
    fail(path, "truncated: " + std::to_string(size) + " bytes, shorter than the " +
                   std::to_string(sizeof(format::FileHeader)) + "-byte header");
  }
  void* map = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  const int map_errno = errno;
  ::close(fd);
  if (map == MAP_FAILED) fail(path, std::string("mmap failed: ") + std::strerror(map_errno));

  StarCatalog cat;
  cat.path_ = path;
  cat.mapping_ = map;
  cat.mapping_size_ = size;

  const auto* bytes = static_cast<const std::uint8_t*>(map);
  format::FileHeader h{};
  std::memcpy(&h, bytes, sizeof h);
  if (std::memcmp(h.magic, format::kMagic, sizeof h.magic) != 0) {
    fail(path, "not a startrack catalog (wrong magic)");
  }
  if (h.version != format::kVersion) {
    fail(path, "wrong version " + std::to_string(h.version) + ", this startrack reads version " +
                   std::to_string(format::kVersion) + " (rebuild with `startrack catalog build`)");
  }
  if (h.file_size != size) {
    fail(path, (size < h.file_size ? "truncated: " : "wrong size: ") + std::to_string(size) +
                   " bytes, the header says " + std::to_string(h.file_size));
  }
  const std::uint64_t n = h.star_count;
  const bool layout_ok =
      h.header_size == sizeof(format::FileHeader) && h.star_record_size == sizeof(CatalogStar) &&
      h.stars_offset == h.header_size &&
      h.unit_vectors_offset == h.stars_offset + n * sizeof(CatalogStar) &&
      h.band_first_cell_offset == h.unit_vectors_offset + n * 3 * sizeof(double) &&
      h.cell_first_star_offset == h.band_first_cell_offset + (std::uint64_t{h.band_count} + 1) * 4 +
                                      (h.band_count % 2 == 0 ? 4 : 0) &&
      h.file_size == h.cell_first_star_offset + (std::uint64_t{h.cell_count} + 1) * 4 &&
      h.band_count > 0;
  if (!layout_ok) fail(path, "inconsistent section offsets in the header");

  hash::Digest sha(EVP_sha256());
  sha.update(bytes, format::kChecksummedHeaderBytes);
  sha.update(bytes + h.header_size, size - h.header_size);
  const auto digest = sha.finish();
  if (digest.size() != 32 || std::memcmp(digest.data(), h.content_sha256, 32) != 0) {
    fail(path,
         "checksum mismatch (SHA-256 of the content differs from the header's): the "
         "file is corrupted, rebuild it with `startrack catalog build`");
  }

  cat.stars_ = std::span<const CatalogStar>(
      reinterpret_cast<const CatalogStar*>(bytes + h.stars_offset), h.star_count);
  cat.unit_vectors_ = reinterpret_cast<const double*>(bytes + h.unit_vectors_offset);
  cat.band_first_cell_ = reinterpret_cast<const std::uint32_t*>(bytes + h.band_first_cell_offset);
  cat.cell_first_star_ = reinterpret_cast<const std::uint32_t*>(bytes + h.cell_first_star_offset);
  cat.band_count_ = h.band_count;
  cat.max_pm_rad_per_yr_ = h.max_pm_rad_per_yr;
  cat.source_checksum_.assign(h.source_checksum_hex, sizeof h.source_checksum_hex);

  // The index must be consistent with the stars, or cone() would read out of bounds.
  const auto expected_cells = index::band_first_cells(h.band_count);
  if (expected_cells.back() != h.cell_count ||
      !std::equal(expected_cells.begin(), expected_cells.end(), cat.band_first_cell_) ||
      cat.cell_first_star_[0] != 0 || cat.cell_first_star_[h.cell_count] != h.star_count ||
      !std::is_sorted(cat.cell_first_star_, cat.cell_first_star_ + h.cell_count + 1)) {
    fail(path, "inconsistent spatial index");
  }
  return cat;
}

StarCatalog::StarCatalog(StarCatalog&& other) noexcept {
  *this = std::move(other);
}

StarCatalog& StarCatalog::operator=(StarCatalog&& other) noexcept {
  if (this != &other) {
    unmap();
    path_ = std::move(other.path_);
    mapping_ = std::exchange(other.mapping_, nullptr);
    mapping_size_ = std::exchange(other.mapping_size_, 0);
    stars_ = std::exchange(other.stars_, {});
    unit_vectors_ = std::exchange(other.unit_vectors_, nullptr);
    cell_first_star_ = std::exchange(other.cell_first_star_, nullptr);
    band_first_cell_ = std::exchange(other.band_first_cell_, nullptr);
    band_count_ = std::exchange(other.band_count_, 0);
    max_pm_rad_per_yr_ = other.max_pm_rad_per_yr_;
    source_checksum_ = std::move(other.source_checksum_);
  }
  return *this;
}

StarCatalog::~StarCatalog() {
  unmap();
}

void StarCatalog::unmap() noexcept {
  if (mapping_ != nullptr) ::munmap(const_cast<void*>(mapping_), mapping_size_);
  mapping_ = nullptr;
  mapping_size_ = 0;
}

void StarCatalog::cone(const Eigen::Vector3d& centre_icrs_unit, double radius_rad, double mag_limit,
                       std::vector<std::uint32_t>& out_indices) const {
  out_indices.clear();
  if (stars_.empty() || !(radius_rad >= 0.0)) return;
  const Eigen::Vector3d c = centre_icrs_unit.normalized();
  const double radius = std::min(radius_rad, kPi);
  const double cos_radius = std::cos(radius);
  const double dec0 = std::asin(std::clamp(c.z(), -1.0, 1.0));
  const double ra0 = std::atan2(c.y(), c.x());

  const double dec_lo = dec0 - radius;
  const double dec_hi = dec0 + radius;
  const bool contains_pole = dec_hi >= kPi / 2 || dec_lo <= -kPi / 2;
  // Half-width in RA of the cone, valid for every declination it covers.
  const double half_width_ra =
      contains_pole ? kPi : std::asin(std::min(1.0, std::sin(radius) / std::cos(dec0)));

  const std::uint32_t band_lo = index::band_of(dec_lo, band_count_);
  const std::uint32_t band_hi = index::band_of(dec_hi, band_count_);
  const float mag = static_cast<float>(mag_limit);

  auto scan_cell = [&](std::uint32_t cell) {
    for (std::uint32_t i = cell_first_star_[cell], end = cell_first_star_[cell + 1]; i < end; ++i) {
      if (stars_[i].vmag > mag) break;  // cells are sorted bright to faint
      const double* u = unit_vectors_ + 3 * static_cast<std::size_t>(i);
      if (u[0] * c.x() + u[1] * c.y() + u[2] * c.z() >= cos_radius) out_indices.push_back(i);
    }
  };

  for (std::uint32_t b = band_lo; b <= band_hi; ++b) {
    const std::uint32_t first = band_first_cell_[b];
    const std::uint32_t cells = band_first_cell_[b + 1] - first;
    const double width = kTwoPi / cells;
    if (half_width_ra >= kPi) {
      for (std::uint32_t k = 0; k < cells; ++k) scan_cell(first + k);
      continue;
    }
    const auto k_lo = static_cast<long>(std::floor((ra0 - half_width_ra) / width));
    const auto k_hi = static_cast<long>(std::floor((ra0 + half_width_ra) / width));
    if (k_hi - k_lo + 1 >= static_cast<long>(cells)) {
      for (std::uint32_t k = 0; k < cells; ++k) scan_cell(first + k);
      continue;
    }
    for (long k = k_lo; k <= k_hi; ++k) {
      long wrapped = k % static_cast<long>(cells);
      if (wrapped < 0) wrapped += cells;
      scan_cell(first + static_cast<std::uint32_t>(wrapped));
    }
  }
  // Sort compact (V, index) keys: a float compare on contiguous memory instead of a
  // 56-byte record read per comparison.
  std::vector<std::uint64_t> keys;
  keys.reserve(out_indices.size());
  for (const std::uint32_t i : out_indices) {
    // Order-preserving map of the float V to an unsigned integer (flip the sign bit of
    // positives, all bits of negatives), then the index as tie-breaker.
    std::uint32_t bits = 0;
    std::memcpy(&bits, &stars_[i].vmag, sizeof bits);
    bits = (bits & 0x80000000u) ? ~bits : (bits | 0x80000000u);
    keys.push_back((std::uint64_t{bits} << 32) | i);
  }
  std::sort(keys.begin(), keys.end());
  for (std::size_t k = 0; k < keys.size(); ++k) {
    out_indices[k] = static_cast<std::uint32_t>(keys[k] & 0xFFFFFFFFu);
  }
}

}  // namespace startrack::catalog
