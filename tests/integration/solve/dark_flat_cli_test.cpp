// `startrack solve --dark/--flat` as a real process on bad calibration frames: a dark of
// another size, of another bit depth, with a negative or NaN pixel, a flat with a zero or
// negative pixel. Each error names the file and the bad value (adapters/fits/
// calibration_frame_io.hpp, core/image/pixel_correction.hpp); a frame of another size than
// the dark fails alone (its JSON line carries the error), exit status 2.
#include <fitsio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/integration/support/child_process.hpp"

namespace {

using namespace std::chrono_literals;
using startrack::testing::ChildProcess;
namespace fs = std::filesystem;

const std::string kDb = std::string(STARTRACK_STATE_DIR) + "/wide-10deg.stpdb";

struct SolveRun {
  int exit_code = -1;
  std::string out, err;
};

SolveRun solve(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> argv{STARTRACK_BIN, "solve", "--json", "--db", kDb};
  argv.insert(argv.end(), args.begin(), args.end());
  ChildProcess p(argv, {}, log);
  SolveRun r;
  r.exit_code = p.wait(60s).value_or(-1);
  r.out = p.stdout_text();
  r.err = p.stderr_text();
  return r;
}

void write_fits(const fs::path& path, int width, int height, int bitpix,
                const std::vector<float>& values) {
  fs::remove(path);
  fitsfile* f = nullptr;
  int status = 0;
  long axes[2] = {width, height};
  fits_create_file(&f, path.c_str(), &status);
  fits_create_img(f, bitpix, 2, axes, &status);
  std::vector<float> copy = values;
  fits_write_img(f, TFLOAT, 1, static_cast<LONGLONG>(copy.size()), copy.data(), &status);
  fits_close_file(f, &status);
  ASSERT_EQ(status, 0) << "cfitsio writing " << path;
}

// An 8-bit binary PGM.
void write_pgm(const fs::path& path, int width, int height, std::uint8_t value) {
  std::ofstream out(path, std::ios::binary);
  out << "P5\n" << width << " " << height << "\n255\n";
  out << std::string(static_cast<std::size_t>(width * height), static_cast<char>(value));
}

class DarkFlatCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("startrack-dark-flat-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    // A 16-bit frame of a flat 1000 ADU with a little pattern (no stars: not solved).
    std::vector<float> frame(64 * 48);
    for (std::size_t i = 0; i < frame.size(); ++i) frame[i] = 1000.0f + static_cast<float>(i % 7);
    write_fits(frame_ = dir_ / "frame.fits", 64, 48, USHORT_IMG, frame);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_, frame_;
};

TEST_F(DarkFlatCli, AGoodDarkAndFlatAreApplied) {
  write_fits(dir_ / "dark.fits", 64, 48, USHORT_IMG, std::vector<float>(64 * 48, 100.0f));
  write_fits(dir_ / "flat.fits", 64, 48, FLOAT_IMG, std::vector<float>(64 * 48, 0.8f));
  const SolveRun r = solve({"--dark", (dir_ / "dark.fits").string(), "--flat",
                            (dir_ / "flat.fits").string(), frame_.string()},
                           dir_ / "good");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j.contains("error")) << j.dump();
  EXPECT_EQ(j.at("solved"), false);
}

TEST_F(DarkFlatCli, ADarkOfAnotherSizeFailsTheFrameNamingBothSizes) {
  const fs::path dark = dir_ / "small-dark.fits";
  write_fits(dark, 32, 48, USHORT_IMG, std::vector<float>(32 * 48, 100.0f));
  const SolveRun r = solve({"--dark", dark.string(), frame_.string()}, dir_ / "size");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const std::string e = j.at("error");
  EXPECT_NE(e.find("dark frame " + dark.string() + " is 32 x 48 px, the frame 64 x 48 px"),
            std::string::npos)
      << e;
}

TEST_F(DarkFlatCli, AnIntegerDarkOfAnotherBitDepthFailsTheFrame) {
  const fs::path dark = dir_ / "dark8.pgm";
  write_pgm(dark, 64, 48, 5);
  const SolveRun r = solve({"--dark", dark.string(), frame_.string()}, dir_ / "depth");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  const std::string e = nlohmann::json::parse(r.out).at("error");
  EXPECT_NE(e.find("dark frame " + dark.string() + " is 8-bit, the frame 16-bit"),
            std::string::npos)
      << e;
}

TEST_F(DarkFlatCli, BadPixelValuesStopTheRunNamingTheFileAndThePixel) {
  std::vector<float> dark(64 * 48, 10.0f);
  dark[5 * 64 + 9] = std::numeric_limits<float>::quiet_NaN();
  write_fits(dir_ / "nan-dark.fits", 64, 48, FLOAT_IMG, dark);
  SolveRun r = solve({"--dark", (dir_ / "nan-dark.fits").string(), frame_.string()}, dir_ / "nan");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(
      r.err.find("dark frame " + (dir_ / "nan-dark.fits").string() + ": pixel (x 9, y 5) = nan"),
      std::string::npos)
      << r.err;

  for (const float bad : {0.0f, -0.5f}) {
    std::vector<float> flat(64 * 48, 1.0f);
    flat[47 * 64 + 63] = bad;
    write_fits(dir_ / "bad-flat.fits", 64, 48, FLOAT_IMG, flat);
    r = solve({"--flat", (dir_ / "bad-flat.fits").string(), frame_.string()}, dir_ / "flat");
    EXPECT_EQ(r.exit_code, 2);
    std::ostringstream value;
    value << bad;
    EXPECT_NE(r.err.find("flat frame " + (dir_ / "bad-flat.fits").string() +
                         ": pixel (x 63, y 47) = " + value.str() + " (must be finite and > 0)"),
              std::string::npos)
        << r.err;
  }

  r = solve({"--dark", (dir_ / "absent.fits").string(), frame_.string()}, dir_ / "absent");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("dark frame: " + (dir_ / "absent.fits").string()), std::string::npos)
      << r.err;
}

}  // namespace
