#include "core/ident/pattern_database.hpp"

#include <fcntl.h>
#include <openssl/evp.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

// xxHash compiled into this file (header only): no shared library to load at start-up.
#define XXH_INLINE_ALL
#include <xxhash.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <numeric>
#include <utility>

#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/ident/pattern_shape.hpp"
#include "core/ident/sky_grid.hpp"
#include "core/ident/verification_stamp.hpp"

namespace startrack::ident {
namespace {

constexpr std::size_t align8(std::size_t n) {
  return (n + 7) & ~std::size_t{7};
}

// The checksum of a database image of `version`, into out[32]; the header's checksum field
// counts as zeros.
void checksum_of_image(const std::byte* data, std::size_t size, std::uint32_t version,
                       std::uint8_t out[32]) {
  DbHeader header;
  std::memcpy(&header, data, sizeof header);
  std::memset(header.checksum, 0, sizeof header.checksum);
  std::memset(out, 0, 32);
  if (version == kDbVersionSha256) {
    EVP_MD_CTX* ctx = EVP_MD_CTX_new();
    unsigned int n = 0;
    const bool ok = ctx != nullptr && EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr) == 1 &&
                    EVP_DigestUpdate(ctx, &header, sizeof header) == 1 &&
                    EVP_DigestUpdate(ctx, data + sizeof header, size - sizeof header) == 1 &&
                    EVP_DigestFinal_ex(ctx, out, &n) == 1 && n == 32;
    EVP_MD_CTX_free(ctx);
    if (!ok) throw std::runtime_error("OpenSSL SHA-256 failed");
    return;
  }
  XXH3_state_t state;
  XXH3_INITSTATE(&state);
  if (XXH3_128bits_reset(&state) != XXH_OK ||
      XXH3_128bits_update(&state, &header, sizeof header) != XXH_OK ||
      XXH3_128bits_update(&state, data + sizeof header, size - sizeof header) != XXH_OK) {
    throw std::runtime_error("XXH3 checksum failed");
  }
  XXH128_canonical_t canonical;
  XXH128_canonicalFromHash(&canonical, XXH3_128bits_digest(&state));
  static_assert(sizeof canonical.digest == 16);
  std::memcpy(out, canonical.digest, sizeof canonical.digest);
}

// Points spread evenly over the sphere (Fibonacci lattice), about `spacing_rad` apart.
std::vector<Eigen::Vector3d> sphere_lattice(double spacing_rad) {
  const auto count = static_cast<std::size_t>(std::ceil(4.0 * kPi / (spacing_rad * spacing_rad)));
  const double golden_angle = kPi * (3.0 - std::sqrt(5.0));
  std::vector<Eigen::Vector3d> points;
  points.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const double z = 1.0 - (2.0 * static_cast<double>(i) + 1.0) / static_cast<double>(count);
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden_angle * static_cast<double>(i);
    points.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
  }
  return points;
}

void validate_options(const DatabaseBuildOptions& o) {
  const char* src = "pattern database options";
  if (!(o.fov_min_rad > 0.0) || !(o.fov_max_rad <= deg_to_rad(60.0))) {
    throw_bad_value("field of view range (deg)",
                    std::to_string(rad_to_deg(o.fov_min_rad)) + ".." +
                        std::to_string(rad_to_deg(o.fov_max_rad)),
                    src, "must lie in (0, 60] deg");
  }
  if (!(o.fov_min_rad <= o.fov_max_rad)) {
    throw_bad_value("fov_min (deg)", rad_to_deg(o.fov_min_rad), src, "exceeds fov_max");
  }
  if (!(o.mag_limit > -2.0 && o.mag_limit < 20.0)) {
    throw_bad_value("magnitude limit", o.mag_limit, src, "must lie in (-2, 20)");
  }
  if (o.pattern_stars_per_field < 4 || o.pattern_stars_per_field > 16) {
    throw_bad_value("pattern stars per field", o.pattern_stars_per_field, src, "must be 4..16");
  }
  if (!(o.ratio_tolerance > 1e-4 && o.ratio_tolerance < 0.1)) {
    throw_bad_value("ratio tolerance", o.ratio_tolerance, src, "must lie in (1e-4, 0.1)");
  }
  if (!(o.lattice_spacing_fov > 0.05 && o.lattice_spacing_fov <= 1.0) ||
      !(o.field_radius_fov > 0.1 && o.field_radius_fov <= 1.0) || !(o.scale_step > 1.05)) {
    throw InputError(std::string(src) +
                     ": lattice spacing, field radius or scale step out of range");
  }
}

}  // namespace

std::vector<std::byte> build_pattern_database(std::span<const DatabaseStarInput> input,
                                              const DatabaseBuildOptions& options,
                                              const std::string& catalog_checksum) {
  validate_options(options);
  const detail::SkyGrid grid = detail::SkyGrid::with_cell_size(
      std::clamp(0.5 * options.fov_min_rad, deg_to_rad(0.25), deg_to_rad(10.0)));
  // Cells.
  std::vector<std::uint32_t> band_first_cell(grid.band_count + 1, 0);
  for (std::uint32_t b = 0; b < grid.band_count; ++b) {
    band_first_cell[b + 1] = band_first_cell[b] + grid.cells_in_band(b);
  }
  const std::uint32_t cell_count = band_first_cell[grid.band_count];

  // Stars: kept to the magnitude limit, sorted by (cell, magnitude).
  struct Keyed {
    std::uint32_t cell;
    std::size_t input;
  };
  std::vector<Keyed> keyed;
  for (std::size_t i = 0; i < input.size(); ++i) {
    const auto& s = input[i];
    if (!(s.vmag <= options.mag_limit) || !s.icrs_unit.allFinite()) continue;
    const Eigen::Vector3d u = s.icrs_unit.normalized();
    const astro::RaDec rd = astro::ra_dec_of(u);
    const std::uint32_t band = grid.band_of(rd.dec_rad);
    keyed.push_back({band_first_cell[band] + grid.cell_in_band(band, rd.ra_rad), i});
  }
  if (keyed.size() < 4) {
    throw_bad_value("star count", keyed.size(), "pattern database input",
                    "is below 4 at the magnitude limit");
  }
  std::stable_sort(keyed.begin(), keyed.end(), [&](const Keyed& a, const Keyed& b) {
    if (a.cell != b.cell) return a.cell < b.cell;
    return input[a.input].vmag < input[b.input].vmag;
  });
  std::vector<DbStar> stars(keyed.size());
  std::vector<std::uint32_t> cell_first_star(cell_count + 1, 0);
  for (std::size_t i = 0; i < keyed.size(); ++i) {
    const auto& s = input[keyed[i].input];
    const Eigen::Vector3d u = s.icrs_unit.normalized();
    stars[i] = DbStar{u.x(),
                      u.y(),
                      u.z(),
                      static_cast<float>(s.astrometry.pm_ra_rad_per_yr),
                      static_cast<float>(s.astrometry.pm_dec_rad_per_yr),
                      static_cast<float>(s.astrometry.parallax_arcsec),
                      static_cast<float>(s.vmag),
                      s.catalog_id,
                      s.catalog_index};
    ++cell_first_star[keyed[i].cell + 1];
  }
  std::partial_sum(cell_first_star.begin(), cell_first_star.end(), cell_first_star.begin());

  // Field-of-view scales.
  // n scales at the centres of n equal logarithmic intervals of [fov_min, fov_max], with n
  // the fewest that keep neighbouring scales within scale_step of each other.
  const double range = options.fov_max_rad / options.fov_min_rad;
  const auto scale_count = static_cast<std::size_t>(
      std::max(1.0, std::ceil(std::log(range) / std::log(options.scale_step) - 1e-9)));
  std::vector<double> scales;
  for (std::size_t i = 0; i < scale_count; ++i) {
    scales.push_back(options.fov_min_rad * std::pow(range, (static_cast<double>(i) + 0.5) /
                                                               static_cast<double>(scale_count)));
  }

  std::vector<std::vector<Eigen::Vector3d>> lattices;
  std::size_t total_fields = 0;
  for (double fov : scales) {
    lattices.push_back(sphere_lattice(options.lattice_spacing_fov * fov));
    total_fields += lattices.back().size();
  }

  // Patterns: every 4 of the brightest k (well separated) stars of every lattice field.
  struct Candidate {
    std::array<std::uint32_t, 4> stars;
    std::uint16_t scale;
  };
  std::vector<Candidate> candidates;
  std::vector<std::uint32_t> cone;
  std::vector<std::uint32_t> chosen;
  const auto k = static_cast<std::size_t>(options.pattern_stars_per_field);
  std::size_t done_fields = 0;
  for (std::size_t s = 0; s < scales.size(); ++s) {
    const double radius = options.field_radius_fov * scales[s];
    const double min_sep_cos = std::cos(options.min_separation_fov * scales[s]);
    for (const auto& centre : lattices[s]) {
      detail::grid_cone(grid, stars, band_first_cell, cell_first_star, centre, radius,
                        options.mag_limit, cone);
      chosen.clear();
      for (std::uint32_t i : cone) {
        const Eigen::Vector3d u(stars[i].x, stars[i].y, stars[i].z);
        bool crowded = false;
        for (std::uint32_t j : cone) {
          if (j == i) break;  // only brighter ones (cone is sorted bright to faint)
          if (u.dot(Eigen::Vector3d(stars[j].x, stars[j].y, stars[j].z)) > min_sep_cos) {
            crowded = true;
            break;
          }
        }
        if (!crowded) chosen.push_back(i);
        if (chosen.size() == k) break;
      }
      const std::size_t n = chosen.size();
      for (std::size_t a = 0; a + 3 < n; ++a)
        for (std::size_t b = a + 1; b + 2 < n; ++b)
          for (std::size_t c = b + 1; c + 1 < n; ++c)
            for (std::size_t d = c + 1; d < n; ++d) {
              std::array<std::uint32_t, 4> p{chosen[a], chosen[b], chosen[c], chosen[d]};
              std::sort(p.begin(), p.end());
              candidates.push_back({p, static_cast<std::uint16_t>(s)});
            }
      if (options.progress && (++done_fields % 256 == 0 || done_fields == total_fields)) {
        options.progress(done_fields, total_fields);
      }
    }
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    return a.stars < b.stars || (a.stars == b.stars && a.scale < b.scale);
  });
  candidates.erase(
      std::unique(candidates.begin(), candidates.end(),
                  [](const Candidate& a, const Candidate& b) { return a.stars == b.stars; }),
      candidates.end());

  // Hash table: patterns grouped by bucket (counting sort).
  const int bins = static_cast<int>(std::floor(1.0 / (2.0 * options.ratio_tolerance)));
  const auto bucket_count = static_cast<std::uint32_t>(std::max<std::size_t>(1, candidates.size()));
  std::vector<DbPattern> patterns;
  patterns.reserve(candidates.size());
  std::vector<std::uint32_t> bucket_of;
  bucket_of.reserve(candidates.size());
  for (const auto& c : candidates) {
    std::array<Eigen::Vector3d, 4> v;
    for (std::size_t i = 0; i < 4; ++i) {
      v[i] = Eigen::Vector3d(stars[c.stars[i]].x, stars[c.stars[i]].y, stars[c.stars[i]].z);
    }
    const PatternShape shape = pattern_shape(v);
    DbPattern p{};
    std::copy(c.stars.begin(), c.stars.end(), p.stars);
    for (std::size_t r = 0; r < 5; ++r) {
      p.ratios[r] = static_cast<std::uint16_t>(std::lround(shape.ratios[r] * 65535.0));
    }
    p.scale = c.scale;
    p.largest_edge_rad = static_cast<float>(shape.largest_edge_rad);
    patterns.push_back(p);
    bucket_of.push_back(
        static_cast<std::uint32_t>(bins_hash(ratio_bins(shape.ratios, bins)) % bucket_count));
  }
  std::vector<std::uint32_t> bucket_first(bucket_count + 1, 0);
  for (std::uint32_t b : bucket_of) ++bucket_first[b + 1];
  std::partial_sum(bucket_first.begin(), bucket_first.end(), bucket_first.begin());
  std::vector<DbPattern> sorted_patterns(patterns.size());
  {
    std::vector<std::uint32_t> cursor(bucket_first.begin(), bucket_first.end() - 1);
    for (std::size_t i = 0; i < patterns.size(); ++i)
      sorted_patterns[cursor[bucket_of[i]]++] = patterns[i];
  }

  // Assemble the image.
  DbHeader h{};
  std::memcpy(h.magic, kDbMagic, sizeof h.magic);
  h.version = kDbVersion;
  h.header_bytes = sizeof(DbHeader);
  h.fov_min_rad = options.fov_min_rad;
  h.fov_max_rad = options.fov_max_rad;
  h.mag_limit = options.mag_limit;
  h.ratio_tolerance = options.ratio_tolerance;
  h.cell_size_rad = grid.cell_size_rad;
  h.star_count = static_cast<std::uint32_t>(stars.size());
  h.band_count = grid.band_count;
  h.cell_count = cell_count;
  h.pattern_count = static_cast<std::uint32_t>(sorted_patterns.size());
  h.bucket_count = bucket_count;
  h.ratio_bins = static_cast<std::uint32_t>(bins);
  h.pattern_stars_per_field = static_cast<std::uint32_t>(options.pattern_stars_per_field);
  h.scale_count = static_cast<std::uint32_t>(scales.size());
  std::snprintf(h.catalog_checksum, sizeof h.catalog_checksum, "%s", catalog_checksum.c_str());
  std::size_t offset = sizeof(DbHeader);
  h.stars_offset = offset;
  offset = align8(offset + stars.size() * sizeof(DbStar));
  h.band_first_cell_offset = offset;
  offset = align8(offset + band_first_cell.size() * 4);
  h.cell_first_star_offset = offset;
  offset = align8(offset + cell_first_star.size() * 4);
  h.bucket_first_pattern_offset = offset;
  offset = align8(offset + bucket_first.size() * 4);
  h.patterns_offset = offset;
  offset = align8(offset + sorted_patterns.size() * sizeof(DbPattern));
  h.file_bytes = offset;
  std::vector<std::byte> image(offset, std::byte{0});
  auto put = [&](std::uint64_t at, const void* data, std::size_t n) {
    if (n > 0) std::memcpy(image.data() + at, data, n);
  };
  put(h.stars_offset, stars.data(), stars.size() * sizeof(DbStar));
  put(h.band_first_cell_offset, band_first_cell.data(), band_first_cell.size() * 4);
  put(h.cell_first_star_offset, cell_first_star.data(), cell_first_star.size() * 4);
  put(h.bucket_first_pattern_offset, bucket_first.data(), bucket_first.size() * 4);
  put(h.patterns_offset, sorted_patterns.data(), sorted_patterns.size() * sizeof(DbPattern));
  put(0, &h, sizeof h);
  checksum_of_image(image.data(), image.size(), h.version, h.checksum);
  put(0, &h, sizeof h);
  return image;
}

void write_database_file(const std::filesystem::path& path, std::span<const std::byte> image) {
  const std::filesystem::path tmp = path.string() + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw InputError("pattern database " + path.string() + ": cannot create " + tmp.string() +
                     ": " + std::strerror(errno));
  }
  std::size_t written = 0;
  while (written < image.size()) {
    const ssize_t n = ::write(fd, image.data() + written, image.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      ::close(fd);
      std::filesystem::remove(tmp);
      throw InputError("pattern database " + path.string() + ": write failed: " + std::strerror(e));
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    std::filesystem::remove(tmp);
    throw InputError("pattern database " + path.string() + ": fsync failed: " + std::strerror(e));
  }
  ::close(fd);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::filesystem::remove(tmp);
    throw InputError("pattern database " + path.string() + ": rename failed: " + std::strerror(e));
  }
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

namespace {

std::string hex_of(const std::uint8_t* bytes, std::size_t count) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  for (std::size_t i = 0; i < count; ++i) {
    out += kDigits[bytes[i] >> 4];
    out += kDigits[bytes[i] & 0xFu];
  }
  return out;
}

bool same_identity(const struct stat& a, const struct stat& b) {
  return a.st_dev == b.st_dev && a.st_ino == b.st_ino && a.st_size == b.st_size &&
         a.st_mtim.tv_sec == b.st_mtim.tv_sec && a.st_mtim.tv_nsec == b.st_mtim.tv_nsec &&
         a.st_ctim.tv_sec == b.st_ctim.tv_sec && a.st_ctim.tv_nsec == b.st_ctim.tv_nsec;
}

}  // namespace

PatternDatabase PatternDatabase::open(const std::filesystem::path& path, Check check) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    throw InputError("pattern database " + path.string() + ": cannot open: " +
                     std::strerror(errno) + " (build one with `startrack db build`)");
  }
  struct stat st {};
  if (::fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) {
    ::close(fd);
    throw InputError("pattern database " + path.string() +
                     ": is a directory, not a pattern database (.stpdb)");
  }
  if (::fstat(fd, &st) != 0 || st.st_size < static_cast<off_t>(sizeof(DbHeader))) {
    ::close(fd);
    throw InputError("pattern database " + path.string() + ": truncated (smaller than its header)");
  }
  const auto size = static_cast<std::size_t>(st.st_size);
  void* map = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  if (map == MAP_FAILED) {
    ::close(fd);
    throw InputError("pattern database " + path.string() +
                     ": mmap failed: " + std::strerror(errno));
  }
  PatternDatabase db;
  db.mapping_ = map;
  db.mapping_size_ = size;
  const auto* header = static_cast<const DbHeader*>(map);
  const std::string claimed = hex_of(header->checksum, sizeof header->checksum);
  const bool stamped = check == Check::kOncePerFile && stamp_matches(path, st, claimed);
  // Unmaps on throw via the destructor.
  db.adopt(static_cast<const std::byte*>(map), size, path.string(), !stamped);
  if (check == Check::kOncePerFile && !stamped) {
    // Checked in full: record it, unless the file changed while it was being read.
    struct stat after {};
    if (::fstat(fd, &after) == 0 && same_identity(st, after)) write_stamp(path, st, claimed);
  }
  ::close(fd);
  return db;
}

PatternDatabase PatternDatabase::from_image(std::vector<std::byte> image, const std::string& name) {
  PatternDatabase db;
  db.owned_ = std::move(image);
  db.adopt(db.owned_.data(), db.owned_.size(), name);
  return db;
}

void PatternDatabase::adopt(const std::byte* data, std::size_t size, const std::string& name,
                            bool full) {
  auto fail = [&](const std::string& what) {
    throw InputError("pattern database " + name + ": " + what);
  };
  if (size < sizeof(DbHeader)) fail("truncated (smaller than its header)");
  if (reinterpret_cast<std::uintptr_t>(data) % 8 != 0) fail("buffer not 8-byte aligned");
  const auto* h = reinterpret_cast<const DbHeader*>(data);
  if (std::memcmp(h->magic, kDbMagic, sizeof kDbMagic) != 0)
    fail("not a startrack pattern database (bad magic)");
  if (h->version != kDbVersion && h->version != kDbVersionSha256) {
    fail("version " + std::to_string(h->version) + " is not a supported version (" +
         std::to_string(kDbVersionSha256) + " or " + std::to_string(kDbVersion) +
         "); rebuild it with `startrack db build`");
  }
  if (h->header_bytes != sizeof(DbHeader)) fail("bad header size");
  if (h->file_bytes != size) {
    fail("size " + std::to_string(size) + " bytes differs from the " +
         std::to_string(h->file_bytes) + " its header records (truncated or appended)");
  }
  if (full) {
    std::uint8_t digest[32];
    checksum_of_image(data, size, h->version, digest);
    if (std::memcmp(digest, h->checksum, 32) != 0) {
      fail(std::string(h->version == kDbVersionSha256 ? "SHA-256" : "XXH3-128") +
           " checksum mismatch (corrupted file)");
    }
  }
  auto section = [&](std::uint64_t offset, std::uint64_t count, std::size_t element) {
    if (offset % 8 != 0 || offset > size || count > (size - offset) / element) {
      fail("section at offset " + std::to_string(offset) + " runs past the end of the file");
    }
    return data + offset;
  };
  header_ = h;
  stars_ = {
      reinterpret_cast<const DbStar*>(section(h->stars_offset, h->star_count, sizeof(DbStar))),
      h->star_count};
  band_first_cell_ = {reinterpret_cast<const std::uint32_t*>(
                          section(h->band_first_cell_offset, h->band_count + 1ULL, 4)),
                      h->band_count + 1ULL};
  cell_first_star_ = {reinterpret_cast<const std::uint32_t*>(
                          section(h->cell_first_star_offset, h->cell_count + 1ULL, 4)),
                      h->cell_count + 1ULL};
  bucket_first_pattern_ = {reinterpret_cast<const std::uint32_t*>(
                               section(h->bucket_first_pattern_offset, h->bucket_count + 1ULL, 4)),
                           h->bucket_count + 1ULL};
  patterns_ = {reinterpret_cast<const DbPattern*>(
                   section(h->patterns_offset, h->pattern_count, sizeof(DbPattern))),
               h->pattern_count};
  // Structural consistency (a valid checksum over a file written by a buggy builder, or by
  // hand, must still not make queries read out of bounds).
  // The cell size is checked before the grid is computed from it: 0, NaN or a tiny cell
  // would overflow the band count (found by tests/fuzz/fuzz_pattern_database).
  if (!(h->cell_size_rad >= 1e-6 && h->cell_size_rad <= kPi)) {
    fail("cell size " + std::to_string(h->cell_size_rad) + " rad is outside [1e-6, pi]");
  }
  const detail::SkyGrid grid = detail::SkyGrid::with_cell_size(h->cell_size_rad);
  if (grid.band_count != h->band_count || h->bucket_count == 0 || h->ratio_bins == 0) {
    fail("inconsistent grid or table parameters");
  }
  // The offset tables and the pattern table were checked, with the checksum, when this very
  // file was last opened in full (verification_stamp.hpp).
  if (!full) return;
  auto monotone = [&](std::span<const std::uint32_t> v, std::uint32_t last, const char* what) {
    if (v.front() != 0 || v.back() != last) fail(std::string(what) + " offsets do not add up");
    for (std::size_t i = 1; i < v.size(); ++i) {
      if (v[i] < v[i - 1]) fail(std::string(what) + " offsets decrease");
    }
  };
  monotone(band_first_cell_, h->cell_count, "band");
  for (std::uint32_t b = 0; b < h->band_count; ++b) {
    if (band_first_cell_[b + 1] - band_first_cell_[b] != grid.cells_in_band(b))
      fail("band cell counts");
  }
  monotone(cell_first_star_, h->star_count, "cell");
  monotone(bucket_first_pattern_, h->pattern_count, "bucket");
  for (const auto& p : patterns_) {
    for (std::uint32_t s : p.stars) {
      if (s >= h->star_count) fail("a pattern names a star outside the star table");
    }
  }
}

PatternDatabase::PatternDatabase(PatternDatabase&& o) noexcept {
  *this = std::move(o);
}

PatternDatabase& PatternDatabase::operator=(PatternDatabase&& o) noexcept {
  if (this != &o) {
    if (mapping_ != nullptr) ::munmap(const_cast<void*>(mapping_), mapping_size_);
    owned_ = std::move(o.owned_);
    mapping_ = std::exchange(o.mapping_, nullptr);
    mapping_size_ = std::exchange(o.mapping_size_, 0);
    header_ = std::exchange(o.header_, nullptr);
    stars_ = o.stars_;
    band_first_cell_ = o.band_first_cell_;
    cell_first_star_ = o.cell_first_star_;
    bucket_first_pattern_ = o.bucket_first_pattern_;
    patterns_ = o.patterns_;
  }
  return *this;
}

PatternDatabase::~PatternDatabase() {
  if (mapping_ != nullptr) ::munmap(const_cast<void*>(mapping_), mapping_size_);
}

astro::CatalogAstrometry PatternDatabase::star_astrometry(std::uint32_t i) const {
  const DbStar& s = stars_[i];
  const astro::RaDec rd = astro::ra_dec_of(Eigen::Vector3d(s.x, s.y, s.z));
  astro::CatalogAstrometry a;
  a.ra_rad = rd.ra_rad;
  a.dec_rad = rd.dec_rad;
  a.pm_ra_rad_per_yr = static_cast<double>(s.pm_ra_rad_per_yr);
  a.pm_dec_rad_per_yr = static_cast<double>(s.pm_dec_rad_per_yr);
  a.parallax_arcsec = static_cast<double>(s.parallax_arcsec);
  return a;
}

std::span<const DbPattern> PatternDatabase::bucket(const std::array<int, 5>& bins) const {
  const auto b = static_cast<std::size_t>(bins_hash(bins) % header_->bucket_count);
  return patterns_.subspan(bucket_first_pattern_[b],
                           bucket_first_pattern_[b + 1] - bucket_first_pattern_[b]);
}

void PatternDatabase::cone(const Eigen::Vector3d& centre, double radius_rad, double mag_limit,
                           std::vector<std::uint32_t>& out) const {
  const detail::SkyGrid grid = detail::SkyGrid::with_cell_size(header_->cell_size_rad);
  detail::grid_cone(grid, stars_, band_first_cell_, cell_first_star_, centre, radius_rad, mag_limit,
                    out);
}

}  // namespace startrack::ident
