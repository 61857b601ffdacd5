#pragma once
// The on-disk layout of the pattern database (".stpdb", docs/identification.md). Little-endian,
// every section 8-byte aligned, read in place through mmap. Version 2 (written); version 1
// (identical but for the checksum) is still read.
//
//   DbHeader (256 bytes)
//   DbStar[star_count]                  verification stars, grouped by sky cell, bright to
//                                       faint within a cell
//   uint32 band_first_cell[band_count+1]
//   uint32 cell_first_star[cell_count+1]
//   uint32 bucket_first_pattern[bucket_count+1]
//   DbPattern[pattern_count]            grouped by bucket = bins_hash(ratio bins) % buckets
//
// The checksum covers the whole file with the header's checksum field set to zero. Version 2:
// XXH3-128 (xxHash, canonical big-endian form) in the first 16 bytes of the field, the rest
// zero; it detects corruption (any change of the file, with probability 1 - 2^-128 for random
// damage), it is no protection against deliberate forgery, which an unsigned SHA-256 was not
// either. It runs at memory speed (~1.3 ms for a 21 MB database; SHA-256 took ~14 ms even with
// the CPU's SHA instructions, the largest part of opening the file). Version 1: SHA-256.

#include <cstdint>

namespace startrack::ident {

inline constexpr char kDbMagic[8] = {'S', 'T', 'K', 'P', 'A', 'T', 'D', 'B'};
inline constexpr std::uint32_t kDbVersion = 2;        // written by build_pattern_database
inline constexpr std::uint32_t kDbVersionSha256 = 1;  // still read (SHA-256 checksum)

struct DbHeader {
  char magic[8];
  std::uint32_t version;
  std::uint32_t header_bytes;
  std::uint64_t file_bytes;
  double fov_min_rad;      // field-of-view range the patterns were built for (larger
  double fov_max_rad;      // detector dimension)
  double mag_limit;        // V limit of the stored (verification and pattern) stars
  double ratio_tolerance;  // design tolerance of the edge ratios; bins = floor(1/(2 tol))
  double cell_size_rad;    // declination band height of the sky grid
  std::uint32_t star_count;
  std::uint32_t band_count;
  std::uint32_t cell_count;
  std::uint32_t pattern_count;
  std::uint32_t bucket_count;
  std::uint32_t ratio_bins;
  std::uint32_t pattern_stars_per_field;
  std::uint32_t scale_count;
  std::uint64_t stars_offset;
  std::uint64_t band_first_cell_offset;
  std::uint64_t cell_first_star_offset;
  std::uint64_t bucket_first_pattern_offset;
  std::uint64_t patterns_offset;
  char catalog_checksum[72];  // NUL-terminated hex SHA-256 (or other id) of the source catalog
  std::uint8_t checksum[32];  // version 2: XXH3-128 + 16 zero bytes; version 1: SHA-256
  std::uint8_t reserved[16];
};
static_assert(sizeof(DbHeader) == 256);

struct DbStar {
  double x, y, z;          // ICRS unit vector, epoch J2000.0
  float pm_ra_rad_per_yr;  // ERFA convention: d(RA)/dt (not times cos Dec)
  float pm_dec_rad_per_yr;
  float parallax_arcsec;
  float vmag;
  std::uint32_t catalog_id;     // HIP number or the catalog's synthetic id
  std::uint32_t catalog_index;  // index in the source catalog file
};
static_assert(sizeof(DbStar) == 48);

struct DbPattern {
  std::uint32_t stars[4];   // indices into the DbStar array (no particular order)
  std::uint16_t ratios[5];  // sorted edge ratios * 65535
  std::uint16_t scale;      // index of the field-of-view scale it was built at
  float largest_edge_rad;
};
static_assert(sizeof(DbPattern) == 32);

}  // namespace startrack::ident
