#pragma once
// The pattern database: catalog stars down to a magnitude limit on a sky grid (for
// predicting every star in a field) and a hash table of 4-star patterns (for lost-in-space
// identification), in one versioned, checksummed, memory-mappable file
// (database_format.hpp, docs/identification.md).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/astro/places.hpp"
#include "core/ident/database_format.hpp"

namespace startrack::ident {

// One star offered to the builder.
struct DatabaseStarInput {
  Eigen::Vector3d icrs_unit;  // ICRS unit vector, epoch J2000.0
  double vmag = 0.0;
  astro::CatalogAstrometry astrometry;  // ERFA conventions (for apparent places)
  std::uint32_t catalog_id = 0;
  std::uint32_t catalog_index = 0;
};

struct DatabaseBuildOptions {
  double fov_min_rad = 0.0;  // field-of-view range (larger detector dimension)
  double fov_max_rad = 0.0;
  double mag_limit = 7.0;            // V limit of the stars kept
  int pattern_stars_per_field = 8;   // brightest stars per lattice field combined in fours
  double lattice_spacing_fov = 0.3;  // spacing of the field centres, in fields of view
  double field_radius_fov = 0.4;     // radius of a lattice field, in fields of view
  double ratio_tolerance = 0.01;     // design tolerance of the edge ratios (0.005 suits
                                     // fields <= 5 deg, where distortion is small)
  double min_separation_fov = 0.02;  // pattern stars closer than this to a brighter one are
                                     // skipped (the extractor may merge them)
  double scale_step = 1.5;           // ratio between successive field-of-view scales
  // Called now and then with (done, total) work units; may be empty.
  std::function<void(std::size_t, std::size_t)> progress;
};

// Builds the database image (the whole file content). Throws InputError on options that
// make no sense (FOV range outside (0, 60 deg], min > max, fewer than 4 stars ...).
std::vector<std::byte> build_pattern_database(std::span<const DatabaseStarInput> stars,
                                              const DatabaseBuildOptions& options,
                                              const std::string& catalog_checksum);

// Writes `image` to `path` atomically: a temporary file in the same folder, fsync, rename,
// fsync of the folder. Throws InputError naming the path on failure.
void write_database_file(const std::filesystem::path& path, std::span<const std::byte> image);

class PatternDatabase {
 public:
  // How much of the file open() reads to check it.
  enum class Check {
    // Header, sizes and section bounds always; the checksum over the whole file and the
    // pattern table's structure once per file identity, recorded in PATH.verified (see
    // verification_stamp.hpp for why that stays safe). The default: it saves a one-image
    // process reading the whole file (the 274 MB 2 deg database: 40-65 ms of CPU).
    kOncePerFile,
    kFull,  // everything on every open (`startrack db info`)
  };

  // Memory-maps and validates a database file (magic, version, sizes, offsets, checksum:
  // XXH3-128 for version 2, SHA-256 for version 1; see database_format.hpp).
  // Throws InputError naming the file and the problem.
  static PatternDatabase open(const std::filesystem::path& path, Check check = Check::kOncePerFile);
  // Validates and adopts an in-memory image (tests, and a just-built database).
  static PatternDatabase from_image(std::vector<std::byte> image, const std::string& name);

  PatternDatabase(PatternDatabase&&) noexcept;
  PatternDatabase& operator=(PatternDatabase&&) noexcept;
  PatternDatabase(const PatternDatabase&) = delete;
  PatternDatabase& operator=(const PatternDatabase&) = delete;
  ~PatternDatabase();

  const DbHeader& header() const { return *header_; }
  std::span<const DbStar> stars() const { return stars_; }
  std::span<const DbPattern> patterns() const { return patterns_; }
  std::size_t file_bytes() const { return header_->file_bytes; }
  Eigen::Vector3d star_unit(std::uint32_t i) const {
    const DbStar& s = stars_[i];
    return {s.x, s.y, s.z};
  }
  astro::CatalogAstrometry star_astrometry(std::uint32_t i) const;

  // Patterns whose ratios fall in the bucket of `bins` (a superset: filter on the ratios).
  std::span<const DbPattern> bucket(const std::array<int, 5>& bins) const;

  // Stars within radius_rad of the unit vector `centre` with V <= mag_limit, bright to faint.
  void cone(const Eigen::Vector3d& centre, double radius_rad, double mag_limit,
            std::vector<std::uint32_t>& out) const;

 private:
  PatternDatabase() = default;
  // full: also the checksum and the pattern table's structure (reads the whole file).
  void adopt(const std::byte* data, std::size_t size, const std::string& name, bool full = true);

  std::vector<std::byte> owned_;
  const void* mapping_ = nullptr;
  std::size_t mapping_size_ = 0;
  const DbHeader* header_ = nullptr;
  std::span<const DbStar> stars_;
  std::span<const std::uint32_t> band_first_cell_;
  std::span<const std::uint32_t> cell_first_star_;
  std::span<const std::uint32_t> bucket_first_pattern_;
  std::span<const DbPattern> patterns_;
};

}  // namespace startrack::ident
