// `startrack solve` on frames it must not solve, as a real process with the real 10 deg
// pattern database: a blank frame, pure noise, a cloudy frame (few stars), and a good frame
// with a field-of-view hint 3x off. Each must give one JSON line with solved: false and a
// reason, exit status 0 (every image was read), never a wrong attitude, within the time
// bound of docs/attitude.md ("Bad input"). A truncated or bit-flipped database must stop the
// process with exit status 2 and a message naming the file and what is wrong with it.
#include <fitsio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/integration/support/child_process.hpp"

namespace {

using namespace std::chrono_literals;
using startrack::testing::ChildProcess;
namespace fs = std::filesystem;

// Whole-process wall time bound of one unsolvable frame (docs/attitude.md "Bad input"): the
// identifier's budgets (12 pattern stars, 20,000 screened candidates, 300 verifications)
// bound the search; measured 0.08-0.26 s whole process on the loaded 2-core development
// machine (search <= 40 ms), at most 3.2 s if the candidate budget were exhausted; 5 s leaves
// room for a loaded CI machine.
constexpr double kBoundS = 5.0;

const std::string kDb = std::string(STARTRACK_STATE_DIR) + "/wide-10deg.stpdb";

struct SolveRun {
  int exit_code = -1;
  std::vector<nlohmann::json> lines;
  std::string stderr_text;
  double wall_s = 0.0;
};

SolveRun run_startrack(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> argv{STARTRACK_BIN};
  argv.insert(argv.end(), args.begin(), args.end());
  const auto t0 = std::chrono::steady_clock::now();
  ChildProcess p(argv, {}, log);
  SolveRun r;
  r.exit_code = p.wait(60s).value_or(-1);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::istringstream out(p.stdout_text());
  for (std::string line; std::getline(out, line);) {
    if (!line.empty()) r.lines.push_back(nlohmann::json::parse(line));
  }
  r.stderr_text = p.stderr_text();
  return r;
}

void write_fits_u16(const fs::path& path, int width, int height,
                    const std::vector<std::uint16_t>& pixels) {
  fs::remove(path);
  fitsfile* f = nullptr;
  int status = 0;
  long axes[2] = {width, height};
  fits_create_file(&f, path.c_str(), &status);
  fits_create_img(f, USHORT_IMG, 2, axes, &status);
  std::vector<std::uint16_t> copy = pixels;
  fits_write_img(f, TUSHORT, 1, static_cast<LONGLONG>(copy.size()), copy.data(), &status);
  fits_close_file(f, &status);
  ASSERT_EQ(status, 0) << "cfitsio writing " << path;
}

double angle_deg(double ra1, double dec1, double ra2, double dec2) {
  const double d = M_PI / 180.0;
  const double c = std::sin(dec1 * d) * std::sin(dec2 * d) +
                   std::cos(dec1 * d) * std::cos(dec2 * d) * std::cos((ra1 - ra2) * d);
  return std::acos(std::clamp(c, -1.0, 1.0)) / d;
}

class SolveBadInput : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("startrack-solve-bad-input-" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // A real star field of the wide-10deg sensor (the database's), and cloudy ones of the
    // same pointing with 97% and 90% of the stars lost.
    for (const auto& [name, missing] : std::vector<std::pair<std::string, std::string>>{
             {"good", "0"}, {"cloudy", "0.97"}, {"thin-cloud", "0.9"}}) {
      ChildProcess sim({STARTRACK_BIN, "simulate", "--sensor",
                        std::string(STARTRACK_SOURCE_DIR) + "/config/sensors/wide-10deg.yaml",
                        "--out", (dir_ / name).string(), "--ra", "83.8", "--dec", "-5.4", "--roll",
                        "30", "--seed", "7", "--missing-fraction", missing, "--catalog",
                        std::string(STARTRACK_STATE_DIR) + "/catalog.stcat", "--no-png"},
                       {}, dir_ / ("simulate-" + name));
      ASSERT_EQ(sim.wait(60s).value_or(-1), 0) << sim.stderr_text();
    }
    std::mt19937_64 rng(11);
    const int n = 1024 * 1024;
    write_fits_u16(dir_ / "blank.fits", 1024, 1024, std::vector<std::uint16_t>(n, 200));
    std::normal_distribution<double> gauss(1000.0, 40.0);
    std::vector<std::uint16_t> noise(n);
    for (auto& v : noise) v = static_cast<std::uint16_t>(std::clamp(gauss(rng), 0.0, 65535.0));
    write_fits_u16(dir_ / "gaussian-noise.fits", 1024, 1024, noise);
    std::uniform_int_distribution<int> uniform(0, 65535);
    for (auto& v : noise) v = static_cast<std::uint16_t>(uniform(rng));
    write_fits_u16(dir_ / "uniform-noise.fits", 1024, 1024, noise);
    // Random "stars": 300 star-like spots (Gaussian PSF, sigma 1.2 px) at random places with
    // random fluxes on a noisy sky: extraction finds a full star list, so the identifier
    // searches to its budget (the worst case for time).
    std::vector<double> sky(n);
    std::normal_distribution<double> sky_noise(1000.0, 10.0);
    for (auto& v : sky) v = sky_noise(rng);
    std::uniform_real_distribution<double> place(8.0, 1016.0), log_peak(2.0, 4.3);
    for (int k = 0; k < 300; ++k) {
      const double x0 = place(rng), y0 = place(rng), peak = std::pow(10.0, log_peak(rng));
      for (int y = static_cast<int>(y0) - 6; y <= static_cast<int>(y0) + 6; ++y) {
        for (int x = static_cast<int>(x0) - 6; x <= static_cast<int>(x0) + 6; ++x) {
          const double r2 = (x - x0) * (x - x0) + (y - y0) * (y - y0);
          sky[static_cast<std::size_t>(y * 1024 + x)] += peak * std::exp(-r2 / (2 * 1.44));
        }
      }
    }
    for (int i = 0; i < n; ++i) {
      noise[static_cast<std::size_t>(i)] =
          static_cast<std::uint16_t>(std::clamp(sky[static_cast<std::size_t>(i)], 0.0, 65535.0));
    }
    write_fits_u16(dir_ / "random-stars.fits", 1024, 1024, noise);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static nlohmann::json truth() {
    std::ifstream in(dir_ / "good" / "frame_0000.truth.json");
    return nlohmann::json::parse(in);
  }

  // One unsolvable image: one JSON line, solved false, a reason, exit 0, within the bound.
  static void expect_unsolved(const std::string& image, const std::vector<std::string>& extra) {
    std::vector<std::string> args{"solve", image, "--db", kDb, "--json"};
    args.insert(args.end(), extra.begin(), extra.end());
    const SolveRun r = run_startrack(args, dir_ / fs::path(image).stem());
    EXPECT_EQ(r.exit_code, 0) << image << ": " << r.stderr_text;
    ASSERT_EQ(r.lines.size(), 1u) << image;
    const nlohmann::json& j = r.lines[0];
    EXPECT_EQ(j.value("file", ""), image);
    EXPECT_FALSE(j.value("solved", true)) << j.dump();
    EXPECT_FALSE(j.value("reason", "").empty()) << j.dump();
    EXPECT_FALSE(j.contains("error")) << j.dump();
    EXPECT_LT(r.wall_s, kBoundS) << image;
    std::printf("%-22s %s wall %.3f s (t_extract %.1f ms, t_solve %.1f ms, %d stars): %s\n",
                fs::path(image).filename().c_str(), extra.empty() ? "" : extra[1].c_str(), r.wall_s,
                j.value("t_extract_ms", 0.0), j.value("t_solve_ms", 0.0), j.value("stars", 0),
                j.value("reason", "").c_str());
  }

  static fs::path dir_;
};
fs::path SolveBadInput::dir_;

TEST_F(SolveBadInput, GoodFrameSolvesCorrectlyAndWritesAWcs) {
  // The positive control: the same field solves, at the truth, and its WCS is read by
  // astrometry.net's wcsinfo at the reported boresight.
  const std::string image = (dir_ / "good" / "frame_0000.fits").string();
  const SolveRun r =
      run_startrack({"solve", image, "--db", kDb, "--json", "--wcs-dir", (dir_ / "wcs").string()},
                    dir_ / "solve-good");
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  ASSERT_EQ(r.lines.size(), 1u);
  const nlohmann::json& j = r.lines[0];
  ASSERT_TRUE(j.value("solved", false)) << j.dump();
  const nlohmann::json camera = truth()["pointing"]["camera"];
  // 60" is under 2 px of this 35"/px sensor (its uncalibrated k1 = -0.05 lens is not
  // modelled here).
  EXPECT_LT(angle_deg(j["ra_deg"], j["dec_deg"], camera["ra_deg"], camera["dec_deg"]) * 3600.0,
            60.0)
      << j.dump();
  ASSERT_TRUE(j.contains("wcs")) << j.dump();
  // Uncalibrated, the WCS is fitted to the matched stars: the k1 = -0.05 lens is a distortion
  // a TAN cannot follow, so the solve chooses TAN-SIP, whose RMS is below the TAN's.
  EXPECT_EQ(j.value("wcs_type", ""), "TAN-SIP") << j.dump();
  ASSERT_TRUE(j.contains("wcs_sip")) << j.dump();
  EXPECT_LT(j["wcs_sip"]["rms_arcsec"].get<double>(), j["wcs_sip"]["tan_rms_arcsec"].get<double>())
      << j["wcs_sip"].dump();
  ChildProcess info({"/usr/bin/wcsinfo", j["wcs"].get<std::string>()}, {}, dir_ / "wcsinfo");
  ASSERT_EQ(info.wait(30s).value_or(-1), 0) << info.stderr_text();
  double ra = NAN, dec = NAN;
  std::istringstream in(info.stdout_text());
  for (std::string key, value; in >> key >> value;) {
    if (key == "ra_center") ra = std::stod(value);
    if (key == "dec_center") dec = std::stod(value);
  }
  EXPECT_LT(angle_deg(ra, dec, j["ra_deg"], j["dec_deg"]) * 3600.0, 1.0) << info.stdout_text();
}

TEST_F(SolveBadInput, BlankFrame) {
  expect_unsolved((dir_ / "blank.fits").string(), {});
}

TEST_F(SolveBadInput, GaussianNoise) {
  expect_unsolved((dir_ / "gaussian-noise.fits").string(), {});
}

TEST_F(SolveBadInput, UniformNoise) {
  expect_unsolved((dir_ / "uniform-noise.fits").string(), {});
}

TEST_F(SolveBadInput, RandomStars) {
  // Blind (the default, no FOV hint: every FOV hypothesis of the database is searched), and
  // with the database's own 10 deg as the hint.
  expect_unsolved((dir_ / "random-stars.fits").string(), {});
  expect_unsolved((dir_ / "random-stars.fits").string(), {"--fov", "10"});
}

TEST_F(SolveBadInput, CloudyFrame) {
  expect_unsolved((dir_ / "cloudy" / "frame_0000.fits").string(), {});
}

TEST_F(SolveBadInput, ThinCloudSolvesRightOrNotAtAll) {
  // 90% of the stars lost: a handful remain. Solved or not, never a wrong attitude.
  const std::string image = (dir_ / "thin-cloud" / "frame_0000.fits").string();
  const SolveRun r = run_startrack({"solve", image, "--db", kDb, "--json"}, dir_ / "solve-thin");
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  ASSERT_EQ(r.lines.size(), 1u);
  const nlohmann::json& j = r.lines[0];
  EXPECT_LT(r.wall_s, kBoundS);
  if (j.value("solved", false)) {
    const nlohmann::json camera = truth()["pointing"]["camera"];
    EXPECT_LT(angle_deg(j["ra_deg"], j["dec_deg"], camera["ra_deg"], camera["dec_deg"]) * 3600.0,
              60.0)
        << j.dump();
  } else {
    EXPECT_FALSE(j.value("reason", "").empty()) << j.dump();
  }
  std::printf("thin cloud: %s (%d stars, wall %.3f s)\n",
              j.value("solved", false) ? "solved at the truth" : j.value("reason", "").c_str(),
              j.value("stars", 0), r.wall_s);
}

TEST_F(SolveBadInput, FieldOfViewFarFromTheEstimate) {
  // The 10 deg frame with a hint 3x too wide and 3x too narrow, 5% tolerance.
  const std::string image = (dir_ / "good" / "frame_0000.fits").string();
  expect_unsolved(image, {"--fov", "30", "--fov-tolerance", "0.05"});
  expect_unsolved(image, {"--fov", "3.3", "--fov-tolerance", "0.05"});
}

void expect_corrupt_database_refused(const fs::path& db, const fs::path& image, const fs::path& log,
                                     const std::vector<std::string>& words) {
  const SolveRun r = run_startrack({"solve", image.string(), "--db", db.string(), "--json"}, log);
  EXPECT_EQ(r.exit_code, 2) << r.stderr_text;
  EXPECT_TRUE(r.lines.empty()) << "a frame was solved against a corrupt database";
  EXPECT_NE(r.stderr_text.find(db.string()), std::string::npos) << r.stderr_text;
  std::string lower = r.stderr_text;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  bool named = false;
  for (const std::string& w : words) named = named || lower.find(w) != std::string::npos;
  EXPECT_TRUE(named) << r.stderr_text;
  EXPECT_LT(r.wall_s, kBoundS);
}

TEST_F(SolveBadInput, CorruptDatabase) {
  const fs::path image = dir_ / "good" / "frame_0000.fits";
  std::ifstream in(kDb, std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
  ASSERT_GT(bytes.size(), 100000u);

  // One bit flipped in the middle (the patterns) and one near the end.
  for (const std::size_t at : {bytes.size() / 2, bytes.size() - 17}) {
    std::vector<char> flipped = bytes;
    flipped[at] = static_cast<char>(flipped[at] ^ 0x10);
    const fs::path db = dir_ / ("flipped-" + std::to_string(at) + ".stpdb");
    std::ofstream(db, std::ios::binary).write(flipped.data(), static_cast<long>(flipped.size()));
    expect_corrupt_database_refused(db, image, dir_ / "solve-flipped", {"corrupt", "checksum"});
  }
  // Truncated to half, and to less than its header.
  for (const std::size_t size : {bytes.size() / 2, std::size_t{40}}) {
    const fs::path db = dir_ / ("truncated-" + std::to_string(size) + ".stpdb");
    std::ofstream(db, std::ios::binary).write(bytes.data(), static_cast<long>(size));
    expect_corrupt_database_refused(db, image, dir_ / "solve-truncated",
                                    {"corrupt", "checksum", "truncated"});
  }
}

}  // namespace
