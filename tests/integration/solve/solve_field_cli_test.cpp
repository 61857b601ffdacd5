// `startrack solve` with solve-field's habits, as a real process on the real 10 deg pattern
// database (fixture wide_database) and a frame rendered by `startrack simulate` (wide-10deg
// sensor: 1024 x 1024 px, ~35.2"/px, 10.0 deg across): `-` (names on stdin), --ra/--dec/
// --radius, --scale-low/--scale-high/--scale-units, the database-range reason, --centroids
// (extract's JSON lines and a FITS .xyls table with 1-based pixels), --corr-dir,
// --new-fits-dir, and the exit codes of usage errors and mistyped subcommands. Values are
// checked against the simulator's truth and the solution's own figures.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "adapters/fits/fits_table.hpp"
#include "adapters/fits/image_io.hpp"
#include "core/astro/places.hpp"
#include "core/common/units.hpp"
#include "tests/integration/support/child_process.hpp"

namespace startrack {
namespace {

using namespace std::chrono_literals;
using testing::ChildProcess;
namespace fs = std::filesystem;

const std::string kDb = std::string(STARTRACK_STATE_DIR) + "/wide-10deg.stpdb";

struct CliRun {
  int status = -1;
  std::string out, err;
  std::vector<nlohmann::json> lines;
};

CliRun run(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> argv = {STARTRACK_BIN};
  argv.insert(argv.end(), args.begin(), args.end());
  ChildProcess p(argv, {}, log);
  CliRun r;
  r.status = p.wait(120s).value_or(-1);
  r.out = p.stdout_text();
  r.err = p.stderr_text();
  std::istringstream in(r.out);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] == '{') r.lines.push_back(nlohmann::json::parse(line));
  }
  return r;
}

// Angle between two scalar-first quaternions (the same rotation up to sign), arcsec.
double quaternion_angle_arcsec(const nlohmann::json& a, const nlohmann::json& b) {
  const Eigen::Quaterniond qa(a[0].get<double>(), a[1].get<double>(), a[2].get<double>(),
                              a[3].get<double>());
  const Eigen::Quaterniond qb(b[0].get<double>(), b[1].get<double>(), b[2].get<double>(),
                              b[3].get<double>());
  return rad_to_arcsec(qa.angularDistance(qb));
}

class SolveFieldCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("startrack-solve-field-" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ChildProcess sim({STARTRACK_BIN, "simulate", "--sensor",
                      std::string(STARTRACK_SOURCE_DIR) + "/config/sensors/wide-10deg.yaml",
                      "--out", (dir_ / "frames").string(), "--ra", "83.8", "--dec", "-5.4",
                      "--roll", "30", "--seed", "7", "--count", "2", "--catalog",
                      std::string(STARTRACK_STATE_DIR) + "/catalog.stcat", "--no-png"},
                     {}, dir_ / "simulate");
    ASSERT_EQ(sim.wait(120s).value_or(-1), 0) << sim.stderr_text();
    std::ifstream(dir_ / "frames" / "frame_0000.truth.json") >> truth_;
    frame_ = (dir_ / "frames" / "frame_0000.fits").string();
    const CliRun image = run({"solve", frame_, "--db", kDb, "--json"}, dir_ / "image");
    ASSERT_EQ(image.status, 0) << image.err;
    ASSERT_EQ(image.lines.size(), 1u);
    image_solution_ = image.lines[0];
    ASSERT_TRUE(image_solution_.value("solved", false)) << image_solution_.dump();
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static fs::path dir_;
  static nlohmann::json truth_;
  static std::string frame_;
  static nlohmann::json image_solution_;
};

fs::path SolveFieldCli::dir_;
nlohmann::json SolveFieldCli::truth_;
std::string SolveFieldCli::frame_;
nlohmann::json SolveFieldCli::image_solution_;

// The image solution is the truth within its noise: the uncalibrated boresight is the
// detector centre's direction (the truth's camera pointing; catalog places, no --time).
TEST_F(SolveFieldCli, ImageSolutionIsTheTruth) {
  const double sigma = image_solution_["attitude_sigma_arcsec"]["cross_boresight"].get<double>();
  const Eigen::Vector3d solved =
      astro::unit_vector({deg_to_rad(image_solution_["ra_deg"].get<double>()),
                          deg_to_rad(image_solution_["dec_deg"].get<double>())});
  const nlohmann::json& camera = truth_["pointing"]["camera"];
  const Eigen::Vector3d truth = astro::unit_vector(
      {deg_to_rad(camera["ra_deg"].get<double>()), deg_to_rad(camera["dec_deg"].get<double>())});
  EXPECT_LT(rad_to_arcsec(std::acos(std::min(1.0, solved.dot(truth)))), 5.0 * sigma);
}

// `-`: image names from stdin, one per line (blank lines skipped), in order.
TEST_F(SolveFieldCli, DashReadsImageNamesFromStdin) {
  const fs::path list = dir_ / "list.txt";
  std::ofstream(list) << frame_ << "\n\n  " << (dir_ / "frames" / "frame_0001.fits").string()
                      << "  \n";
  ChildProcess p(
      {"/bin/sh", "-c",
       std::string(STARTRACK_BIN) + " solve - --db " + kDb + " --json < " + list.string()},
      {}, dir_ / "stdin");
  ASSERT_EQ(p.wait(120s).value_or(-1), 0) << p.stderr_text();
  std::istringstream in(p.stdout_text());
  std::vector<nlohmann::json> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(lines.size(), 2u) << p.stdout_text();
  EXPECT_EQ(lines[0]["file"], frame_);
  EXPECT_EQ(lines[1]["file"], (dir_ / "frames" / "frame_0001.fits").string());
  EXPECT_TRUE(lines[0].value("solved", false));
  EXPECT_TRUE(lines[1].value("solved", false));
}

// The hint around the truth keeps the solution (its distance is the field centre's, a few
// arcsec); a hint 30 deg away rejects it and says where the solution was.
TEST_F(SolveFieldCli, PositionHintKeepsTheRightRegionAndRejectsAWrongOne) {
  const CliRun near = run(
      {"solve", frame_, "--db", kDb, "--json", "--ra", "84.3", "--dec", "-5.0", "--radius", "1"},
      dir_ / "hint-near");
  ASSERT_EQ(near.status, 0) << near.err;
  ASSERT_TRUE(near.lines.at(0).value("solved", false)) << near.out;
  // (84.3, -5.0) is 0.64 deg from the centre (83.80, -5.42).
  EXPECT_NEAR(near.lines[0]["hint_distance_deg"].get<double>(), 0.645, 0.01);
  const CliRun far = run(
      {"solve", frame_, "--db", kDb, "--json", "--ra", "113.8", "--dec", "-5.4", "--radius", "10"},
      dir_ / "hint-far");
  ASSERT_EQ(far.status, 0) << far.err;
  const nlohmann::json& j = far.lines.at(0);
  EXPECT_FALSE(j.value("solved", true));
  EXPECT_EQ(j.value("status", ""), "outside_hint");
  EXPECT_NEAR(j["hint_distance_deg"].get<double>(), 29.86, 0.05);
  EXPECT_NE(j.value("reason", "").find("outside --radius 10"), std::string::npos) << j.dump();
  EXPECT_FALSE(j.contains("wcs"));
}

// A scale hint around the true 35.2"/px solves and is reported as the field-of-view range it
// means (10.0 deg across the 1024 px); the same in degwidth; a 2-3 deg hint on the 8-12 deg
// database fails naming the db build that would cover it.
TEST_F(SolveFieldCli, ScaleHintRestrictsTheFieldAndNamesTheDatabaseBuild) {
  const CliRun arcsec = run({"solve", frame_, "--db", kDb, "--json", "--scale-low", "34",
                             "--scale-high", "36", "--scale-units", "arcsecperpix"},
                            dir_ / "scale-arcsec");
  ASSERT_EQ(arcsec.status, 0) << arcsec.err;
  const nlohmann::json& a = arcsec.lines.at(0);
  ASSERT_TRUE(a.value("solved", false)) << a.dump();
  // 2 atan(512 px * 34"/px), 2 atan(512 px * 36"/px)
  EXPECT_NEAR(a["fov_hint_deg"][0].get<double>(),
              2.0 * rad_to_deg(std::atan(512 * arcsec_to_rad(34.0))), 1e-4);
  EXPECT_NEAR(a["fov_hint_deg"][1].get<double>(),
              2.0 * rad_to_deg(std::atan(512 * arcsec_to_rad(36.0))), 1e-4);
  EXPECT_GT(a["fov_deg"].get<double>(), a["fov_hint_deg"][0].get<double>());
  EXPECT_LT(a["fov_deg"].get<double>(), a["fov_hint_deg"][1].get<double>());
  EXPECT_LT(quaternion_angle_arcsec(a["quaternion_base_from_icrs"],
                                    image_solution_["quaternion_base_from_icrs"]),
            1e-3);

  const CliRun width =
      run({"solve", frame_, "--db", kDb, "--json", "--scale-low", "9.5", "--scale-high", "10.5"},
          dir_ / "scale-degwidth");
  ASSERT_EQ(width.status, 0) << width.err;
  EXPECT_TRUE(width.lines.at(0).value("solved", false)) << width.out;

  const CliRun small = run({"solve", frame_, "--db", kDb, "--json", "--scale-low", "2",
                            "--scale-high", "3", "--scale-units", "degwidth"},
                           dir_ / "scale-small");
  ASSERT_EQ(small.status, 0) << small.err;
  const nlohmann::json& s = small.lines.at(0);
  EXPECT_FALSE(s.value("solved", true));
  const std::string reason = s.value("reason", "");
  EXPECT_NE(reason.find("outside the database's range 8..12 deg"), std::string::npos) << reason;
  EXPECT_NE(reason.find("startrack db build --fov-min 2.0 --fov-max 3.0"), std::string::npos)
      << reason;
}

// No scale hint: the field of view the options imply (--fov 30) outside the database's
// range is the reason given for the failure.
TEST_F(SolveFieldCli, FovOptionOutsideTheDatabaseNamesTheDatabaseBuild) {
  const CliRun r = run({"solve", frame_, "--db", kDb, "--json", "--fov", "30"}, dir_ / "fov30");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json& j = r.lines.at(0);
  EXPECT_FALSE(j.value("solved", true));
  const std::string reason = j.value("reason", "");
  EXPECT_NE(reason.find("27..33 deg"), std::string::npos) << reason;
  EXPECT_NE(reason.find("from --fov/--fov-tolerance"), std::string::npos) << reason;
  EXPECT_NE(reason.find("startrack db build --fov-min 27.0 --fov-max 33.0"), std::string::npos)
      << reason;
}

// --centroids with extract's JSON lines: the same frame as the image, within the noise of
// the attitude (extract's default options are not the solver's, so the star lists differ a
// little).
TEST_F(SolveFieldCli, CentroidsFromExtractJsonGiveTheImageAttitude) {
  const CliRun x = run({"extract", frame_, "--json"}, dir_ / "extract");
  ASSERT_EQ(x.status, 0) << x.err;
  std::ofstream(dir_ / "stars.jsonl") << x.out;
  const CliRun r =
      run({"solve", "--centroids", (dir_ / "stars.jsonl").string(), "--db", kDb, "--json"},
          dir_ / "centroids-json");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json& j = r.lines.at(0);
  ASSERT_TRUE(j.value("solved", false)) << j.dump();
  EXPECT_EQ(j.value("input", ""), "centroids");
  EXPECT_EQ(j.value("file", ""), frame_);  // the name extract gave the frame
  const double sigma = image_solution_["attitude_sigma_arcsec"]["cross_boresight"].get<double>();
  const double roll_sigma = image_solution_["attitude_sigma_arcsec"]["roll"].get<double>();
  const double angle = quaternion_angle_arcsec(j["quaternion_base_from_icrs"],
                                               image_solution_["quaternion_base_from_icrs"]);
  std::printf("centroids (JSON) vs image: %.3f\" (sigma %.2f\" / roll %.2f\")\n", angle, sigma,
              roll_sigma);
  EXPECT_LT(angle, 3.0 * std::hypot(sigma, roll_sigma));
  // A bad line fails alone, named by file and line; the good one still solves; exit 2.
  std::ofstream(dir_ / "mixed.jsonl")
      << "{\"width\": 1024, \"height\": 1024, \"stars\": [{\"x\": 1, \"y\": \"two\"}]}\n"
      << x.out;
  const CliRun mixed =
      run({"solve", "--centroids", (dir_ / "mixed.jsonl").string(), "--db", kDb, "--json"},
          dir_ / "centroids-mixed");
  EXPECT_EQ(mixed.status, 2);
  ASSERT_EQ(mixed.lines.size(), 2u) << mixed.out;
  EXPECT_NE(mixed.lines[0].value("error", "").find("mixed.jsonl:1: star 0: needs numeric x and y"),
            std::string::npos)
      << mixed.lines[0].dump();
  EXPECT_TRUE(mixed.lines[1].value("solved", false));
}

// --centroids with a FITS table like solve-field's .xyls: X, Y 1-based (converted), FLUX,
// IMAGEW/IMAGEH. The extractor's own stars written 1-based give the JSON path's attitude
// (the same positions: within rounding); the same table written 0-based (no conversion) is
// off by the 1 px shift, 35" on the sky, far beyond the noise: the conversion is explicit.
TEST_F(SolveFieldCli, XylsTableIsConvertedFromOneBasedPixels) {
  const CliRun x = run({"extract", frame_, "--json"}, dir_ / "extract-xyls");
  ASSERT_EQ(x.status, 0) << x.err;
  const nlohmann::json e = nlohmann::json::parse(x.out);
  std::ofstream(dir_ / "one.jsonl") << x.out;
  auto write_xyls = [&](const fs::path& path, double offset_px) {
    std::vector<adapters::FitsTableColumn> c = {
        {"X", "pix", false, {}}, {"Y", "pix", false, {}}, {"FLUX", "", false, {}}};
    for (const auto& s : e["stars"]) {
      c[0].values.push_back(s["x"].get<double>() + offset_px);
      c[1].values.push_back(s["y"].get<double>() + offset_px);
      c[2].values.push_back(s["flux"].get<double>());
    }
    const std::vector<adapters::FitsKeyword> keys = {{"IMAGEW", 1024LL, ""},
                                                     {"IMAGEH", 1024LL, ""}};
    adapters::write_fits_table(path, c, keys);
  };
  write_xyls(dir_ / "stars.xyls", 1.0);
  write_xyls(dir_ / "unconverted.xyls", 0.0);
  const CliRun json =
      run({"solve", "--centroids", (dir_ / "one.jsonl").string(), "--db", kDb, "--json"},
          dir_ / "xyls-json");
  const CliRun xyls =
      run({"solve", "--centroids", (dir_ / "stars.xyls").string(), "--db", kDb, "--json"},
          dir_ / "xyls");
  const CliRun shifted =
      run({"solve", "--centroids", (dir_ / "unconverted.xyls").string(), "--db", kDb, "--json"},
          dir_ / "xyls-shifted");
  ASSERT_EQ(xyls.status, 0) << xyls.err;
  ASSERT_EQ(shifted.status, 0) << shifted.err;
  const nlohmann::json& a = json.lines.at(0);
  const nlohmann::json& b = xyls.lines.at(0);
  const nlohmann::json& c = shifted.lines.at(0);
  ASSERT_TRUE(a.value("solved", false)) << a.dump();
  ASSERT_TRUE(b.value("solved", false)) << b.dump();
  ASSERT_TRUE(c.value("solved", false)) << c.dump();
  EXPECT_EQ(b["width"], 1024);
  EXPECT_EQ(b["matched"], a["matched"]);
  const double same =
      quaternion_angle_arcsec(a["quaternion_base_from_icrs"], b["quaternion_base_from_icrs"]);
  const double off =
      quaternion_angle_arcsec(a["quaternion_base_from_icrs"], c["quaternion_base_from_icrs"]);
  std::printf("xyls 1-based vs JSON: %.4f\"; unconverted: %.2f\" (1 px = 35.2\" per axis)\n", same,
              off);
  EXPECT_LT(same, 0.05);
  // (1, 1) px = 49.8" on the sky, mostly cross-boresight.
  EXPECT_GT(off, 40.0);
  EXPECT_LT(off, 60.0);
  // Without IMAGEW/IMAGEH the size comes from the options, else the error says so.
  std::vector<adapters::FitsTableColumn> bare = {{"X", "", false, {10, 20}},
                                                 {"Y", "", false, {30, 40}}};
  adapters::write_fits_table(dir_ / "bare.xyls", bare);
  const CliRun no_size =
      run({"solve", "--centroids", (dir_ / "bare.xyls").string(), "--db", kDb, "--json"},
          dir_ / "xyls-bare");
  EXPECT_EQ(no_size.status, 2);
  EXPECT_NE(no_size.err.find("--image-width"), std::string::npos) << no_size.err;
}

// --corr-dir: one row per matched star; the residual column's RMS is the solution's
// residual_rms_arcsec, field and index places agree within the residuals, the catalog ids
// and places are the rendered stars', pixels are 1-based.
TEST_F(SolveFieldCli, CorrTableHoldsTheMatchedStarsWithTheirResiduals) {
  const CliRun r =
      run({"solve", frame_, "--db", kDb, "--json", "--corr-dir", (dir_ / "corr").string()},
          dir_ / "corr");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json& j = r.lines.at(0);
  ASSERT_TRUE(j.contains("corr")) << j.dump();
  EXPECT_EQ(j["corr"], (dir_ / "corr" / "frame_0000.corr").string());
  adapters::FitsTableRead info;
  const std::vector<std::string> names = {"field_x",  "field_y",   "field_ra", "field_dec",
                                          "index_ra", "index_dec", "index_id", "residual_arcsec"};
  const auto c = adapters::read_fits_table(j["corr"].get<std::string>(), names, {}, info);
  ASSERT_EQ(info.rows, j["matched"].get<long>());
  EXPECT_EQ(info.image_width_px.value_or(0), 1024);
  double sum2 = 0.0;
  std::map<long, nlohmann::json> rendered;
  for (const auto& s : truth_["stars"]) rendered[s["id"].get<long>()] = s;
  int found = 0;
  for (long i = 0; i < info.rows; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double residual = c[7][k];
    sum2 += residual * residual;
    const Eigen::Vector3d field = astro::unit_vector({deg_to_rad(c[2][k]), deg_to_rad(c[3][k])});
    const Eigen::Vector3d index = astro::unit_vector({deg_to_rad(c[4][k]), deg_to_rad(c[5][k])});
    // Same fit, same frame (no --time): the field-index distance is the residual.
    EXPECT_NEAR(rad_to_arcsec(std::acos(std::min(1.0, field.dot(index)))), residual, 0.05);
    const auto t = rendered.find(static_cast<long>(c[6][k]));
    ASSERT_NE(t, rendered.end()) << "catalog id " << c[6][k] << " was not rendered";
    ++found;
    EXPECT_NEAR(c[4][k], t->second["catalog_ra_deg"].get<double>(), 1e-6);
    EXPECT_NEAR(c[5][k], t->second["catalog_dec_deg"].get<double>(), 1e-6);
    // FITS 1-based: the true 0-based position + 1, within the centroid noise.
    EXPECT_NEAR(c[0][k] - 1.0, t->second["x_px"].get<double>(), 0.5);
    EXPECT_NEAR(c[1][k] - 1.0, t->second["y_px"].get<double>(), 0.5);
  }
  EXPECT_EQ(found, info.rows);
  const double rms = std::sqrt(sum2 / static_cast<double>(info.rows));
  std::printf("%ld matched stars in the .corr: residual RMS %.3f\" (solution %.3f\")\n", info.rows,
              rms, j["residual_rms_arcsec"].get<double>());
  EXPECT_NEAR(rms, j["residual_rms_arcsec"].get<double>(), 1e-3);
}

// --new-fits-dir: the image as FITS with the WCS cards; the pixels are the input's, the WCS
// header the .wcs file's, and the new file solves to the same attitude.
TEST_F(SolveFieldCli, NewFitsIsTheImageWithItsWcs) {
  const CliRun r = run({"solve", frame_, "--db", kDb, "--json", "--new-fits-dir",
                        (dir_ / "new").string(), "--wcs-dir", (dir_ / "wcs").string()},
                       dir_ / "new");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json& j = r.lines.at(0);
  ASSERT_TRUE(j.contains("new_fits")) << j.dump();
  const adapters::LoadedImage original = adapters::read_image(frame_);
  const adapters::LoadedImage written = adapters::read_image(j["new_fits"].get<std::string>());
  ASSERT_EQ(written.pixels.width_px(), original.pixels.width_px());
  ASSERT_EQ(written.pixels.height_px(), original.pixels.height_px());
  EXPECT_EQ(written.bit_depth, original.bit_depth);
  EXPECT_EQ(
      std::memcmp(written.pixels.data(), original.pixels.data(), original.pixels.pixel_count() * 2),
      0);
  // The projection the solve reports (uncalibrated: TAN, or TAN-SIP fitted to the matched
  // stars when that predicts held-out stars better, core/solve/sip_wcs.hpp).
  const std::string wcs_type = j["wcs_type"].get<std::string>();
  EXPECT_EQ(written.card("CTYPE1"), "RA---" + wcs_type);
  EXPECT_EQ(written.card("CTYPE2"), "DEC--" + wcs_type);
  // CRVAL is the sky at the detector centre: the boresight of the uncalibrated solution, to
  // within the WCS fit's own uncertainty there (a star-fitted WCS re-centres CRVAL on its fit:
  // 3 sigma of the mean of N stars of the fit's RMS, plus 0.1").
  const nlohmann::json& sip = j["wcs_sip"];
  const double crval_tol_deg =
      (3.0 * sip["rms_arcsec"].get<double>() / std::sqrt(sip["stars"].get<double>()) + 0.1) /
      3600.0;
  const double dec_deg = j["dec_deg"].get<double>();
  EXPECT_NEAR((std::stod(written.card("CRVAL1")) - j["ra_deg"].get<double>()) *
                  std::cos(dec_deg * M_PI / 180.0),
              0.0, crval_tol_deg);
  EXPECT_NEAR(std::stod(written.card("CRVAL2")), dec_deg, crval_tol_deg);
  EXPECT_EQ(std::stod(written.card("CRPIX1")), 512.5);  // 1-based centre of 1024 px
  // Every WCS card of the .wcs file is in the new file's header, with the same value.
  std::ifstream wcs_file(j["wcs"].get<std::string>());
  const std::string wcs((std::istreambuf_iterator<char>(wcs_file)), {});
  for (const char* key :
       {"CTYPE1", "CRVAL1", "CRVAL2", "CD1_1", "CD1_2", "CD2_1", "CD2_2", "CRPIX2", "RADESYS"}) {
    const std::string value = written.card(key);
    EXPECT_FALSE(value.empty()) << key;
    const std::string card = (std::string(key) + "        ").substr(0, 8) + "= ";
    const std::size_t at = wcs.find(card);
    ASSERT_NE(at, std::string::npos) << key << " not in the .wcs file";
    EXPECT_NE(wcs.substr(at + 10, 70).find(value), std::string::npos)
        << key << " = " << value << " differs from the .wcs file's card " << wcs.substr(at, 80);
  }
  const CliRun again =
      run({"solve", j["new_fits"].get<std::string>(), "--db", kDb, "--json"}, dir_ / "new-again");
  ASSERT_EQ(again.status, 0) << again.err;
  EXPECT_LT(quaternion_angle_arcsec(again.lines.at(0)["quaternion_base_from_icrs"],
                                    j["quaternion_base_from_icrs"]),
            1e-3);
  // Not with --centroids (there is no image to write).
  const CliRun refused = run({"solve", "--centroids", (dir_ / "stars.jsonl").string(), "--db", kDb,
                              "--new-fits-dir", (dir_ / "new").string()},
                             dir_ / "new-centroids");
  EXPECT_EQ(refused.status, 2);
}

// Usage errors exit 2 like bad input (CLI11's own codes are >= 100); --help exits 0; a
// mistyped subcommand names the nearest one.
TEST_F(SolveFieldCli, UsageErrorsExit2AndTyposNameTheNearestCommand) {
  EXPECT_EQ(run({"solve", "--no-such-option", frame_}, dir_ / "u1").status, 2);
  EXPECT_EQ(run({"solve", "--max-stars", "many", frame_}, dir_ / "u2").status, 2);
  EXPECT_EQ(run({"solve"}, dir_ / "u3").status, 2);
  EXPECT_EQ(run({}, dir_ / "u4").status, 2);
  const CliRun half_hint = run({"solve", frame_, "--db", kDb, "--ra", "10"}, dir_ / "u5");
  EXPECT_EQ(half_hint.status, 2);
  EXPECT_NE(half_hint.err.find("--ra, --dec and --radius together"), std::string::npos);
  const CliRun units = run({"solve", frame_, "--db", kDb, "--scale-low", "1", "--scale-high", "2",
                            "--scale-units", "furlongs"},
                           dir_ / "u6");
  EXPECT_EQ(units.status, 2);
  EXPECT_NE(units.err.find("furlongs"), std::string::npos);
  EXPECT_EQ(run({"solve", "--help"}, dir_ / "u7").status, 0);
  const CliRun typo = run({"solv", frame_}, dir_ / "u8");
  EXPECT_EQ(typo.status, 2);
  EXPECT_NE(typo.err.find("unknown command 'solv' (did you mean 'solve'?)"), std::string::npos)
      << typo.err;
  const CliRun nested = run({"db", "biuld"}, dir_ / "u9");
  EXPECT_EQ(nested.status, 2);
  EXPECT_NE(nested.err.find("did you mean 'build'?"), std::string::npos) << nested.err;
  const CliRun nothing_near = run({"xyzzy"}, dir_ / "u10");
  EXPECT_EQ(nothing_near.status, 2);
  EXPECT_EQ(nothing_near.err.find("did you mean"), std::string::npos) << nothing_near.err;
  EXPECT_NE(nothing_near.err.find("unknown command 'xyzzy'"), std::string::npos);
}

}  // namespace
}  // namespace startrack
