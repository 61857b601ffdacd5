#include "core/ident/pattern_database.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <thread>

#include <Eigen/Dense>

#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/ident/pattern_shape.hpp"
#include "core/ident/verification_stamp.hpp"

namespace startrack::ident {
namespace {

std::vector<DatabaseStarInput> random_stars(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> mag(0.0, 6.0);
  std::vector<DatabaseStarInput> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    out[i].icrs_unit = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    out[i].vmag = mag(rng);
    out[i].catalog_id = static_cast<std::uint32_t>(i);
    out[i].catalog_index = static_cast<std::uint32_t>(i);
  }
  return out;
}

DatabaseBuildOptions options_20deg() {
  DatabaseBuildOptions o;
  o.fov_min_rad = deg_to_rad(20.0);
  o.fov_max_rad = deg_to_rad(20.0);
  o.mag_limit = 5.5;
  return o;
}

std::filesystem::path temp_path(const char* name) {
  return std::filesystem::temp_directory_path() /
         (std::string("startrack_") + name + "_" + std::to_string(::getpid()) + ".stpdb");
}

// Cone queries agree with a brute-force scan, at the poles, across RA 0 and at large radii.
TEST(PatternDatabase, ConeMatchesBruteForce) {
  const auto stars = random_stars(3000, 1);
  const auto db =
      PatternDatabase::from_image(build_pattern_database(stars, options_20deg(), "t"), "t");
  std::mt19937_64 rng(2);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<Eigen::Vector3d> centres{Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ(),
                                       Eigen::Vector3d::UnitX()};
  for (int i = 0; i < 50; ++i)
    centres.push_back(Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized());
  std::vector<std::uint32_t> got;
  for (const auto& c : centres) {
    for (double radius_deg : {1.0, 7.0, 25.0, 80.0}) {
      db.cone(c, deg_to_rad(radius_deg), 4.0, got);
      std::set<std::uint32_t> expected;
      for (std::uint32_t i = 0; i < db.stars().size(); ++i) {
        const DbStar& s = db.stars()[i];
        if (static_cast<double>(s.vmag) <= 4.0 &&
            db.star_unit(i).dot(c) >= std::cos(deg_to_rad(radius_deg)))
          expected.insert(i);
      }
      EXPECT_EQ(std::set<std::uint32_t>(got.begin(), got.end()), expected) << radius_deg;
      EXPECT_TRUE(std::is_sorted(got.begin(), got.end(), [&](std::uint32_t a, std::uint32_t b) {
        return db.stars()[a].vmag < db.stars()[b].vmag;
      }));
    }
  }
}

// Every stored pattern is found again through its own key, and its ratios are its stars'.
TEST(PatternDatabase, PatternsAreFoundByTheirKeys) {
  const auto stars = random_stars(3000, 3);
  const auto db =
      PatternDatabase::from_image(build_pattern_database(stars, options_20deg(), "t"), "t");
  ASSERT_GT(db.patterns().size(), 1000u);
  const int bins = static_cast<int>(db.header().ratio_bins);
  for (std::size_t i = 0; i < db.patterns().size(); i += 97) {
    const DbPattern& p = db.patterns()[i];
    std::array<Eigen::Vector3d, 4> v;
    for (std::size_t k = 0; k < 4; ++k) v[k] = db.star_unit(p.stars[k]);
    const PatternShape shape = pattern_shape(v);
    for (std::size_t r = 0; r < 5; ++r) EXPECT_NEAR(p.ratios[r] / 65535.0, shape.ratios[r], 1e-4);
    const auto bucket = db.bucket(ratio_bins(shape.ratios, bins));
    EXPECT_TRUE(std::any_of(bucket.begin(), bucket.end(), [&](const DbPattern& q) {
      return std::equal(std::begin(q.stars), std::end(q.stars), std::begin(p.stars));
    }));
    EXPECT_LE(shape.largest_edge_rad, deg_to_rad(20.0) * 0.8 + 1e-9);  // within a field
  }
}

// The file round-trips; any corruption, truncation, wrong magic or version is a clear error.
TEST(PatternDatabase, FileRoundTripAndCorruption) {
  const auto stars = random_stars(2000, 4);
  const auto image = build_pattern_database(stars, options_20deg(), "catalog-sha");
  const auto path = temp_path("db");
  write_database_file(path, image);
  {
    const auto db = PatternDatabase::open(path);
    EXPECT_EQ(db.file_bytes(), image.size());
    EXPECT_STREQ(db.header().catalog_checksum, "catalog-sha");
    EXPECT_EQ(db.header().version, kDbVersion);
  }
  auto expect_error = [&](std::vector<std::byte> bytes, const char* what) {
    {
      std::ofstream out(path, std::ios::binary | std::ios::trunc);
      out.write(reinterpret_cast<const char*>(bytes.data()),
                static_cast<std::streamsize>(bytes.size()));
    }
    try {
      (void)PatternDatabase::open(path);
      ADD_FAILURE() << "no error for " << what;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    }
  };
  auto flipped = image;
  flipped[image.size() / 2] ^= std::byte{0x01};
  expect_error(flipped, "a flipped bit");
  expect_error(
      std::vector<std::byte>(image.begin(), image.begin() + static_cast<long>(image.size() / 3)),
      "truncation");
  expect_error(std::vector<std::byte>(image.begin(), image.begin() + 100), "a partial header");
  auto magic = image;
  magic[0] = std::byte{'X'};
  expect_error(magic, "bad magic");
  auto version = image;
  version[8] = std::byte{99};
  expect_error(version, "a future version");
  std::filesystem::remove(path);
  EXPECT_THROW((void)PatternDatabase::open(path), InputError);  // missing
}

// The whole-file check runs once per file identity: a settled file (ctime older than
// kSettleSeconds) gets a PATH.verified stamp, and a later in-place change of one byte (same
// size, same inode) still fails, because the write moved the file's ctime.
TEST(PatternDatabase, VerifiedOncePerFileAndChangesStillCaught) {
  const auto stars = random_stars(2000, 5);
  const auto image = build_pattern_database(stars, options_20deg(), "catalog-sha");
  const auto path = temp_path("stamped_db");
  const std::filesystem::path stamp = path.string() + ".verified";
  std::filesystem::remove(stamp);
  write_database_file(path, image);
  (void)PatternDatabase::open(path);  // fresh file: checked in full, not stamped
  EXPECT_FALSE(std::filesystem::exists(stamp));
  std::this_thread::sleep_for(std::chrono::duration<double>(kSettleSeconds + 0.2));
  (void)PatternDatabase::open(path);
  ASSERT_TRUE(std::filesystem::exists(stamp));
  EXPECT_EQ(PatternDatabase::open(path).file_bytes(), image.size());  // through the stamp
  {
    std::fstream io(path, std::ios::binary | std::ios::in | std::ios::out);
    io.seekp(static_cast<std::streamoff>(image.size() / 2));
    const char flipped =
        static_cast<char>(std::to_integer<unsigned char>(image[image.size() / 2]) ^ 1u);
    io.write(&flipped, 1);
  }
  try {
    (void)PatternDatabase::open(path);
    ADD_FAILURE() << "a byte changed after the stamp was not caught";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("checksum mismatch"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
  std::filesystem::remove(stamp);
}

TEST(PatternDatabase, RejectsBadOptions) {
  const auto stars = random_stars(100, 5);
  auto o = options_20deg();
  o.fov_min_rad = 0.0;
  EXPECT_THROW(build_pattern_database(stars, o, "t"), InputError);
  o = options_20deg();
  o.fov_min_rad = deg_to_rad(30.0);
  EXPECT_THROW(build_pattern_database(stars, o, "t"), InputError);
  o = options_20deg();
  o.mag_limit = -5.0;
  EXPECT_THROW(build_pattern_database(stars, o, "t"), InputError);
}

}  // namespace
}  // namespace startrack::ident
