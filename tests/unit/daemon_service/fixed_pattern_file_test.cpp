// daemon/service/fixed_pattern_file: the learned map in the state directory, written
// atomically and read back bit for bit; every damaged file is an error naming the file and
// what is wrong (the daemon then learns a new map: tests/integration/daemon/fixed_pattern_test).
#include "daemon/service/fixed_pattern_file.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/common/input_error.hpp"

namespace startrack::daemon {
namespace {

namespace fs = std::filesystem;

std::string error_reading(const fs::path& file) {
  try {
    (void)read_fixed_pattern_file(file, {});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

class FixedPatternFile : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "startrack-fpm-XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr);
    dir_ = pattern;
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(FixedPatternFile, RoundTripAndAbsentFile) {
  std::vector<std::uint16_t> scores(20 * 10, 0);
  scores[3 * 20 + 7] = 65535;
  scores[5 * 20 + 2] = 1234;
  const auto map = image::FixedPatternMap::from_scores(20, 10, 42, scores);
  const fs::path file = dir_ / "fixed_pattern.stfpm";
  EXPECT_FALSE(read_fixed_pattern_file(file, {}).has_value());
  write_fixed_pattern_file(file, map);
  const auto back = read_fixed_pattern_file(file, {});
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->scores(), scores);
  EXPECT_EQ(back->frames_fed(), 42u);
  EXPECT_EQ(back->flagged_count(), 1);
  EXPECT_EQ(fs::file_size(file), 24u + 2u * 200u + 8u);
  for (const auto& entry : fs::directory_iterator(dir_)) {
    EXPECT_EQ(entry.path().filename(), "fixed_pattern.stfpm") << "a temporary file is left";
  }
}

TEST_F(FixedPatternFile, DamagedFilesAreErrorsNamingTheFile) {
  const fs::path file = dir_ / "fixed_pattern.stfpm";
  write_fixed_pattern_file(file, image::FixedPatternMap(20, 10));
  std::string bytes;
  {
    std::ifstream in(file, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  const auto write = [&](const std::string& content) {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out << content;
  };
  std::string flipped = bytes;
  flipped[100] = static_cast<char>(flipped[100] ^ 0x10);  // a score bit
  write(flipped);
  std::string m = error_reading(file);
  EXPECT_NE(m.find(file.string()), std::string::npos) << m;
  EXPECT_NE(m.find("checksum does not match"), std::string::npos) << m;

  write(bytes.substr(0, bytes.size() - 10));
  m = error_reading(file);
  EXPECT_NE(m.find("truncated or damaged"), std::string::npos) << m;

  write("SIMPLE  = T  this is a FITS file, not a map................");
  m = error_reading(file);
  EXPECT_NE(m.find("not a fixed-pattern map"), std::string::npos) << m;

  write("STFPM1");
  m = error_reading(file);
  EXPECT_NE(m.find("6 bytes: truncated"), std::string::npos) << m;
}

}  // namespace
}  // namespace startrack::daemon
