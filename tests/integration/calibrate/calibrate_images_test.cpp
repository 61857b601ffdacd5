// `startrack calibrate` on image files, end to end with real processes: `startrack simulate`
// renders leading-mode zenith FITS frames (a leveled, north-aligned base at a site, 20 min
// apart, so the sky drifts through the field) of a 10 deg sensor whose lens has a known
// distortion and whose detector is mounted a few arcminutes off; `startrack calibrate --mode
// leading --model physical` solves every frame (pattern database, nominal model), takes
// time, site and weather from the FITS keywords, fits and reports. Checked against the
// simulator's truth:
//   - the installation (gauge-free centre-ray tilt and roll, validation.hpp) within 4 sigma
//     of the reported uncertainty (+ 0.05" for the millisecond rounding of DATE-AVG: 15"/s
//     of sky rotation x 0.5 ms = 0.008");
//   - the held-out total RMS within 20 % of the noise floor: the centroid error of the
//     held-out stars, MEASURED here (the solver's extracted centroids, from --write-frames,
//     against the truth positions), times the plate scale; the simulation's catalog is the
//     database's, so there is no catalog error;
//   - the report files; `startrack solve --calibration` on a held-out frame reads the base
//     as leveled and north-aligned within 3 sigma (its own and the calibration's);
//   - bad input: a frame whose site keyword contradicts its stars, a malformed DATE-OBS,
//     --time with several images; a frame without stars is named and skipped, and too few
//     solved frames for the hold-out is an error listing them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <opencv2/core.hpp>

#include "adapters/fits/image_io.hpp"
#include "core/calib/sensor_model.hpp"
#include "core/calib/validation.hpp"
#include "core/common/units.hpp"
#include "core/image/opencv_interop.hpp"
#include "tests/integration/support/child_process.hpp"

namespace startrack::testing {
namespace {

using namespace std::chrono_literals;

constexpr int kFrames = 24;
constexpr int kHoldout = 4;  // frames 3, 7, 11, ... held out
constexpr const char* kLon = "121.394444";
constexpr const char* kLat = "38.522222";

// A 10 x 10 deg sensor (the daemon tests' wide-10deg detector and optics, so the
// wide-10deg.stpdb fixture identifies it) with barrel distortion (k1 = -0.05: 1.3 px at the
// corners), a little decentring, and a 150"/-100" tilt and 200" rotation of the detector on
// the base.
constexpr const char* kSensorYaml = R"(name: it-calibrate-10deg
detector:
  width_px: 1024
  height_px: 1024
  pixel_pitch_um: 5.5
  bit_depth: 16
  gain_e_per_adu: 0.5
  read_noise_e: 5.0
  dark_current_e_per_s: 2.0
  full_well_e: 30000
  bias_adu: 200
  psf_sigma_px: 1.0
  hot_pixel_fraction: 2.0e-5
optics:
  fov_deg: 10.0
  zero_point_e_per_s: 2.0e6
  magnitude_limit: 7.0
sky:
  mag_per_arcsec2: 20.5
exposure_s: 0.1
true_model:
  type: physical
  k1: -0.05
  p1: 1.0e-5
  rx_arcsec: 150.0
  ry_arcsec: -100.0
  rz_arcsec: 200.0
)";

std::filesystem::path scratch_dir(const std::string& name) {
  std::string pattern =
      (std::filesystem::temp_directory_path() / ("startrack-" + name + "-XXXXXX")).string();
  if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  return pattern;
}

std::string catalog() {
  return std::string(STARTRACK_STATE_DIR) + "/catalog.stcat";
}
std::string database() {
  return std::string(STARTRACK_STATE_DIR) + "/wide-10deg.stpdb";
}

nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

std::string frame_name(int i) {
  char s[32];
  std::snprintf(s, sizeof s, "frame_%04d", i);
  return s;
}

// Runs a command to its end; exit code (-1 on timeout), stdout and stderr.
struct RunResult {
  int code = -1;
  std::string out, err;
};
RunResult run(const std::vector<std::string>& argv, const std::filesystem::path& log,
              std::chrono::milliseconds timeout = 120s) {
  ChildProcess p(argv, {}, log);
  RunResult r;
  r.code = p.wait(timeout).value_or(-1);
  r.out = p.stdout_text();
  r.err = p.stderr_text();
  return r;
}

// Replaces the value of header card `key` of a FITS file in place (same 80-character card).
void set_fits_card(const std::filesystem::path& file, const std::string& key,
                   const std::string& value) {
  std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
  std::string header(2880 * 4, '\0');
  f.read(header.data(), static_cast<std::streamsize>(header.size()));
  for (std::size_t at = 0; at + 80 <= header.size(); at += 80) {
    std::string name = header.substr(at, 8);
    while (!name.empty() && name.back() == ' ') name.pop_back();
    if (name != key) continue;
    char card[81];
    std::snprintf(card, sizeof card, "%-8.8s= %-70.70s", key.c_str(), value.c_str());
    f.clear();
    f.seekp(static_cast<std::streamoff>(at));
    f.write(card, 80);
    ASSERT_TRUE(f.good());
    return;
  }
  FAIL() << key << " not found in " << file;
}

// The simulated frames, rendered once for all tests (a fixed sky: the same frames every run).
class CalibrateImages : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::filesystem::path(scratch_dir("calibrate-images"));
    std::ofstream(*dir_ / "sensor.yaml") << kSensorYaml;
    const RunResult sim = run({STARTRACK_BIN,
                               "simulate",
                               "--sensor",
                               (*dir_ / "sensor.yaml").string(),
                               "--out",
                               (*dir_ / "sim").string(),
                               "--zenith",
                               "--lon",
                               kLon,
                               "--lat",
                               kLat,
                               "--height",
                               "50",
                               "--time",
                               "2026-12-13T10:00:00Z",
                               "--count",
                               std::to_string(kFrames),
                               "--interval",
                               "1200",
                               "--seed",
                               "7",
                               "--catalog",
                               catalog(),
                               "--no-png"},
                              *dir_ / "simulate");
    simulated_ = sim.code == 0;
    if (!simulated_) std::fprintf(stderr, "simulate failed: %s\n", sim.err.c_str());
  }
  static void TearDownTestSuite() {
    std::error_code ignored;
    std::filesystem::remove_all(*dir_, ignored);
    delete dir_;
  }
  void SetUp() override { ASSERT_TRUE(simulated_) << "startrack simulate failed"; }

  static std::string fits(int i) { return (*dir_ / "sim" / (frame_name(i) + ".fits")).string(); }
  static std::vector<std::string> all_fits() {
    std::vector<std::string> v;
    for (int i = 0; i < kFrames; ++i) v.push_back(fits(i));
    return v;
  }
  static std::vector<std::string> calibrate_argv(const std::vector<std::string>& inputs) {
    std::vector<std::string> a{
        STARTRACK_BIN, "calibrate", "--mode",   "leading",
        "--model",     "physical",  "--sensor", (*dir_ / "sensor.yaml").string(),
        "--db",        database()};
    a.insert(a.end(), inputs.begin(), inputs.end());
    return a;
  }

  // The text summary and the report figures of a calibration from the frames the first run
  // wrote (--write-frames), same options, without --json. `st`: the first run's statistics.
  // Text: no raw radians (no *_rad name, every angle with its arcsec unit), its figures those
  // of the report's JSON to the printed digits. Figures: valid XML with a title, panels
  // titled before/after, ticks on both axes, axis labels with units, and the residual field's
  // scale arrow labelled in px and arcsec.
  static void check_text_report_and_figures(const nlohmann::json& st) {
    const auto report = *dir_ / "report-text";
    const RunResult cal =
        run({STARTRACK_BIN, "calibrate", "--mode", "leading", "--model", "physical", "--holdout",
             std::to_string(kHoldout), "--report", report.string(), "--out",
             (*dir_ / "cal-text" / "c.json").string(), (*dir_ / "frames.json").string()},
            *dir_ / "calibrate-text");
    ASSERT_EQ(cal.code, 0) << cal.err;
    const std::string& text = cal.out;
    std::printf("%s", text.c_str());
    EXPECT_EQ(text.find("_rad"), std::string::npos) << text;
    EXPECT_FALSE(std::regex_search(text, std::regex(R"(\brad(ians?)?\b)"))) << text;
    // The physical model's rotation vector, in arcsec.
    for (const char* name : {"rx_arcsec", "ry_arcsec", "rz_arcsec"}) {
      const auto at = text.find(name);
      ASSERT_NE(at, std::string::npos) << name << "\n" << text;
      const std::string line = text.substr(at, text.find('\n', at) - at);
      EXPECT_NE(line.find('"'), std::string::npos) << line;
    }
    // The same data, the same fit: the printed statistics are the report's JSON.
    const nlohmann::json rj = nlohmann::json::parse(std::ifstream(report / "report.json"));
    const nlohmann::json& rs = rj.at("statistics");
    double ra_rms = NAN, dec_rms = NAN, rms_px = NAN, rms_arcsec = NAN;
    const auto in = text.find("IN-SAMPLE");
    ASSERT_NE(in, std::string::npos) << text;
    ASSERT_EQ(std::sscanf(text.c_str() + text.find("RA rms", in), "RA rms %lf\"", &ra_rms), 1);
    ASSERT_EQ(std::sscanf(text.c_str() + text.find("Dec rms", in), "Dec rms %lf\"", &dec_rms), 1);
    ASSERT_EQ(std::sscanf(text.c_str() + text.find("rms ", text.find("outliers rejected")),
                          "rms %lf px (%lf\")", &rms_px, &rms_arcsec),
              2)
        << text;
    EXPECT_NEAR(ra_rms, rs.at("in_sample").at("ra").at("rms_arcsec").get<double>(), 6e-4);
    EXPECT_NEAR(dec_rms, rs.at("in_sample").at("dec").at("rms_arcsec").get<double>(), 6e-4);
    EXPECT_NEAR(rms_px, rs.at("rms_px").get<double>(), 6e-5);
    // px -> arcsec through the nominal focal length; and the fit is the first run's.
    const double f = rj.at("model").at("geometry").at("focal_length_px").get<double>();
    EXPECT_NEAR(rms_arcsec, rms_px * rad_to_arcsec(1.0 / f), 1e-3 + 1e-3 * rms_arcsec);
    EXPECT_NEAR(rs.at("rms_px").get<double>(), st.at("rms_px").get<double>(),
                1e-6 + 1e-3 * st.at("rms_px").get<double>());

    const std::vector<std::string> figures{"residuals.svg", "radius.svg", "frames.svg",
                                           "histograms.svg"};
    std::vector<std::string> argv{
        "/usr/bin/python3",
        std::string(STARTRACK_SOURCE_DIR) + "/tests/integration/calibrate/check_report_svg.py",
        report.string()};
    argv.insert(argv.end(), figures.begin(), figures.end());
    const RunResult py = run(argv, *dir_ / "check-svg", 60s);
    ASSERT_EQ(py.code, 0) << py.err;
    const nlohmann::json j = nlohmann::json::parse(py.out);
    for (const std::string& name : figures) {
      const nlohmann::json& fig = j.at(name);
      ASSERT_FALSE(fig.contains("error")) << name << ": " << fig.dump();
      EXPECT_FALSE(fig.at("title").get<std::string>().empty()) << name;
      EXPECT_EQ(fig.at("panels").get<int>(), 2) << name;
      EXPECT_GE(fig.at("x_ticks").get<int>(), 3) << name;
      EXPECT_GE(fig.at("y_ticks").get<int>(), 3) << name;
      const auto labels = fig.at("axis_labels").get<std::vector<std::string>>();
      EXPECT_EQ(labels.size(), 4u) << name;
      for (const std::string& l : labels) {
        EXPECT_TRUE(l.find("(px") != std::string::npos || l.find("(arcsec)") != std::string::npos ||
                    l.find("(index)") != std::string::npos || l == "stars per bin")
            << name << ": axis label without a unit: " << l;
      }
      if (name != "histograms.svg") {
        const auto titles = fig.at("panel_titles").get<std::vector<std::string>>();
        ASSERT_EQ(titles.size(), 2u) << name;
        EXPECT_EQ(titles[0].rfind("before", 0), 0u) << name;
        EXPECT_EQ(titles[1].rfind("after", 0), 0u) << name;
      }
    }
    const auto arrows = j.at("residuals.svg").at("scale_arrows").get<std::vector<std::string>>();
    ASSERT_EQ(arrows.size(), 2u);
    for (const std::string& a : arrows) {
      EXPECT_NE(a.find(" px = "), std::string::npos) << a;
      EXPECT_NE(a.find(" arcsec"), std::string::npos) << a;
    }
  }

  static std::filesystem::path* dir_;
  static bool simulated_;
};
std::filesystem::path* CalibrateImages::dir_ = nullptr;
bool CalibrateImages::simulated_ = false;

// Centroid error per axis, px, of the stars the calibration scored out of sample: the
// solver's extracted centroids (as written by --write-frames) against the truth positions of
// the same catalog stars, over the held-out frames.
double held_out_centroid_sigma_px(const nlohmann::json& frames_doc,
                                  const std::filesystem::path& sim_dir) {
  double sum2 = 0.0;
  int n = 0;
  const nlohmann::json& frames = frames_doc.at("frames");
  for (std::size_t k = 0; k < frames.size(); ++k) {
    if (k % kHoldout != kHoldout - 1) continue;
    std::filesystem::path name = frames[k].at("name").get<std::string>();
    const nlohmann::json truth =
        read_json(sim_dir / name.filename().replace_extension(".truth.json"));
    std::map<std::uint32_t, std::pair<double, double>> true_px;
    for (const auto& t : truth.at("stars")) {
      true_px[t.at("id").get<std::uint32_t>()] = {t.at("x_px").get<double>(),
                                                  t.at("y_px").get<double>()};
    }
    for (const auto& m : frames[k].at("stars")) {
      const auto t = true_px.find(m.at("id").get<std::uint32_t>());
      EXPECT_NE(t, true_px.end()) << "a matched star the simulator did not render";
      if (t == true_px.end()) continue;
      const double dx = m.at("x_px").get<double>() - t->second.first;
      const double dy = m.at("y_px").get<double>() - t->second.second;
      sum2 += dx * dx + dy * dy;
      n += 2;
    }
  }
  EXPECT_GT(n, 200);
  return std::sqrt(sum2 / std::max(1, n));
}

TEST_F(CalibrateImages, LeadingPhysicalFromFitsKeywordsRecoversTheInstallation) {
  const auto out = *dir_ / "cal" / "calibration.json";
  const auto report = *dir_ / "report";
  std::vector<std::string> argv = calibrate_argv(all_fits());
  for (const std::string& s :
       {std::string("--holdout"), std::to_string(kHoldout), std::string("--report"),
        report.string(), std::string("--out"), out.string(), std::string("--json"),
        std::string("--write-frames"), (*dir_ / "frames.json").string()}) {
    argv.push_back(s);
  }
  const RunResult cal = run(argv, *dir_ / "calibrate");
  ASSERT_EQ(cal.code, 0) << cal.err;
  EXPECT_NE(cal.err.find("24 images, 24 solved, 0 skipped"), std::string::npos) << cal.err;
  const nlohmann::json j = nlohmann::json::parse(cal.out);
  const nlohmann::json& st = j.at("statistics");

  // Truth: the installation of the true model relative to the nominal one, from the truth
  // sidecar of any frame.
  const nlohmann::json truth = read_json(*dir_ / "sim" / "frame_0000.truth.json");
  const nlohmann::json& tm = truth.at("sensor_model");
  const calib::NominalGeometry g{tm.at("width_px").get<int>(), tm.at("height_px").get<int>(),
                                 tm.at("focal_length_px").get<double>()};
  const calib::SensorModel true_model(calib::SensorModelType::kPhysical, g,
                                      tm.at("param_vector").get<std::vector<double>>());
  const calib::InstallationAngles want = calib::installation_difference(
      true_model, calib::SensorModel::nominal(calib::SensorModelType::kPhysical, g));
  const nlohmann::json& inst = st.at("installation_vs_nominal_arcsec");
  const double got[3] = {inst.at("tilt_x").get<double>(), inst.at("tilt_y").get<double>(),
                         inst.at("roll").get<double>()};
  const double truth_arcsec[3] = {rad_to_arcsec(want.tilt_x_rad), rad_to_arcsec(want.tilt_y_rad),
                                  rad_to_arcsec(want.roll_rad)};
  const char* names[3] = {"tilt_x", "tilt_y", "roll"};
  for (int k = 0; k < 3; ++k) {
    const double sigma = inst.at("sigma").at(static_cast<std::size_t>(k)).get<double>();
    std::printf("installation %-6s fitted %9.3f\" truth %9.3f\" error %+7.3f\" sigma %.3f\"\n",
                names[k], got[k], truth_arcsec[k], got[k] - truth_arcsec[k], sigma);
    EXPECT_GT(sigma, 0.0);
    EXPECT_LE(std::abs(got[k] - truth_arcsec[k]), 4.0 * sigma + 0.05) << names[k];
  }
  // The tilt is pinned far better than the arcminutes it started from.
  EXPECT_LT(inst.at("sigma").at(0).get<double>(), 1.0);
  EXPECT_LT(inst.at("sigma").at(1).get<double>(), 1.0);

  // Out-of-sample RMS against the noise floor measured by extraction.
  const double sigma_px =
      held_out_centroid_sigma_px(read_json(*dir_ / "frames.json"), *dir_ / "sim");
  const double scale_arcsec = rad_to_arcsec(1.0 / g.focal_length_px);
  const double floor_total = std::sqrt(2.0) * sigma_px * scale_arcsec;
  const double oos = st.at("out_of_sample").at("total_true_rms_arcsec").get<double>();
  const int oos_stars = st.at("out_of_sample").at("count").get<int>();
  std::printf(
      "centroid sigma %.4f px (held-out stars' centroids vs truth) x %.3f\"/px: floor %.3f\" "
      "total; held-out "
      "total %.3f\" over %d stars (ratio %.3f); in-sample %.3f\"\n",
      sigma_px, scale_arcsec, floor_total, oos, oos_stars, oos / floor_total,
      st.at("in_sample").at("total_true_rms_arcsec").get<double>());
  EXPECT_GT(oos_stars, 100);
  EXPECT_LE(std::abs(oos / floor_total - 1.0), 0.2);

  // Provenance: the time, site and weather came from the keywords.
  const nlohmann::json& frames = j.at("provenance").at("frames");
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(kFrames));
  const nlohmann::json& src = frames.at(0).at("source");
  EXPECT_NE(src.at("time_source").get<std::string>().find("DATE-AVG"), std::string::npos);
  EXPECT_NE(src.at("site_source").get<std::string>().find("OBSGEO"), std::string::npos);
  EXPECT_NE(src.at("weather_source").get<std::string>().find("PRESSURE"), std::string::npos);

  // Report files.
  for (const char* f : {"report.json", "residuals.svg", "histograms.svg"}) {
    EXPECT_GT(std::filesystem::file_size(report / f), 100u) << f;
  }
  EXPECT_TRUE(std::filesystem::exists(*dir_ / "frames.json"));
  check_text_report_and_figures(st);

  // A held-out frame solved through the calibration: the base is leveled and north-aligned.
  const int held = kHoldout - 1;
  const nlohmann::json held_truth = read_json(*dir_ / "sim" / (frame_name(held) + ".truth.json"));
  const RunResult solve =
      run({STARTRACK_BIN, "solve", fits(held), "--db", database(), "--calibration", out.string(),
           "--time", held_truth.at("utc").get<std::string>(), "--lon", kLon, "--lat", kLat,
           "--height", "50", "--json"},
          *dir_ / "solve");
  ASSERT_EQ(solve.code, 0) << solve.err;
  const nlohmann::json s = nlohmann::json::parse(solve.out);
  EXPECT_EQ(s.at("calibration_id").get<std::string>(), j.at("id").get<std::string>());
  EXPECT_EQ(s.at("status").get<std::string>(), "valid");
  const double tilt_sigma_cal =
      std::hypot(inst.at("sigma").at(0).get<double>(), inst.at("sigma").at(1).get<double>());
  const double cross =
      std::hypot(s.at("attitude_sigma_arcsec").at("cross_boresight").get<double>(), tilt_sigma_cal);
  const double roll_sigma = std::hypot(s.at("attitude_sigma_arcsec").at("roll").get<double>(),
                                       inst.at("sigma").at(2).get<double>());
  const double yaw = 3600.0 * std::remainder(s.at("yaw_deg").get<double>(), 360.0);
  const double pitch = 3600.0 * s.at("pitch_deg").get<double>();
  const double roll = 3600.0 * s.at("roll_base_deg").get<double>();
  std::printf(
      "held-out %s solved: yaw %+.2f\" pitch %+.2f\" roll %+.2f\" (3 sigma %.2f\"/%.2f\")\n",
      frame_name(held).c_str(), yaw, pitch, roll, 3.0 * cross, 3.0 * roll_sigma);
  EXPECT_LE(std::abs(pitch), 3.0 * cross);
  EXPECT_LE(std::abs(roll), 3.0 * cross);
  EXPECT_LE(std::abs(yaw), 3.0 * roll_sigma);
}

TEST_F(CalibrateImages, ASiteKeywordThatContradictsTheStarsIsAnErrorNamingTheFrame) {
  const auto bad = *dir_ / "bad-site.fits";
  std::filesystem::copy_file(fits(5), bad, std::filesystem::copy_options::overwrite_existing);
  set_fits_card(bad, "OBSGEO-L", "-178.605556");  // 60 deg west of where the frame was taken
  const RunResult r = run(calibrate_argv({fits(0), fits(1), bad.string(), fits(2), "--out",
                                          (*dir_ / "bad-site-cal.json").string()}),
                          *dir_ / "bad-site");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find(bad.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("zenith is not in the field"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(*dir_ / "bad-site-cal.json"));
}

TEST_F(CalibrateImages, AMalformedDateObsIsAnErrorNamingFileKeywordAndValue) {
  const auto bad = *dir_ / "bad-date.fits";
  std::filesystem::copy_file(fits(6), bad, std::filesystem::copy_options::overwrite_existing);
  set_fits_card(bad, "DATE-OBS", "'2026-13-45T25:00:00'");
  const RunResult r =
      run(calibrate_argv({fits(0), bad.string(), "--out", (*dir_ / "bad-date-cal.json").string()}),
          *dir_ / "bad-date");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find(bad.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("DATE-OBS"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("2026-13-45T25:00:00"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(*dir_ / "bad-date-cal.json"));
}

TEST_F(CalibrateImages, AFrameThatDoesNotSolveIsNamedAndSkipped) {
  // A flat frame (bias only) with the keywords of a real one: no stars to solve.
  const auto blank = *dir_ / "blank.fits";
  const cv::Mat flat(1024, 1024, CV_16UC1, cv::Scalar(200));
  const std::vector<adapters::FitsKeyword> keywords = {
      {"DATE-AVG", std::string("2026-12-13T10:10:00.000"), ""},
      {"OBSGEO-B", 38.522222, ""},
      {"OBSGEO-L", 121.394444, ""},
      {"OBSGEO-H", 50.0, ""},
      {"PRESSURE", 1013.25, ""}};
  adapters::write_fits(blank, image::view_of(flat), keywords);
  const RunResult ok = run(calibrate_argv({fits(0), fits(1), blank.string(), fits(2), fits(4),
                                           "--json", "--out", (*dir_ / "skip-cal.json").string()}),
                           *dir_ / "skip");
  ASSERT_EQ(ok.code, 0) << ok.err;
  EXPECT_NE(ok.err.find(blank.string() + " not solved, skipped"), std::string::npos) << ok.err;
  EXPECT_NE(ok.err.find("5 images, 4 solved, 1 skipped"), std::string::npos) << ok.err;
  const nlohmann::json j = nlohmann::json::parse(ok.out);
  ASSERT_EQ(j.at("provenance").at("images_skipped").size(), 1u);
  EXPECT_EQ(j.at("provenance").at("images_skipped").at(0).at("file").get<std::string>(),
            blank.string());
  EXPECT_EQ(j.at("provenance").at("frames").size(), 4u);

  // --holdout 4 needs at least 4 usable frames: 2 solved of 3 is an error naming the blank.
  const RunResult few = run(calibrate_argv({fits(0), blank.string(), fits(1), "--holdout", "4",
                                            "--out", (*dir_ / "few-cal.json").string()}),
                            *dir_ / "few");
  EXPECT_NE(few.code, 0);
  EXPECT_NE(few.err.find("only 2 usable frames"), std::string::npos) << few.err;
  EXPECT_NE(few.err.find(blank.string()), std::string::npos) << few.err;
  EXPECT_NE(few.err.find("at least 4"), std::string::npos) << few.err;
  EXPECT_FALSE(std::filesystem::exists(*dir_ / "few-cal.json"));
}

TEST_F(CalibrateImages, OneTimeForSeveralImagesIsRefused) {
  const RunResult r = run(calibrate_argv({fits(0), fits(1), "--time", "2026-12-13T10:00:00Z",
                                          "--out", (*dir_ / "time-cal.json").string()}),
                          *dir_ / "time");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("--time"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("one image"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace startrack::testing
