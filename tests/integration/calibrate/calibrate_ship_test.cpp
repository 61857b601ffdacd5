// `startrack calibrate --mode leading` on simulated FITS images of a head on a ship plus an
// INS file, end to end with real processes: `startrack simulate --motion ship` renders frames
// of a 10 deg sensor mounted at boresight elevation 60, azimuth 135, rotated 37 deg about the
// boresight (its sensor file's `mounting`), with a few arcminutes of installation error, on a
// ship rolling +-10 deg and pitching +-3 deg; the INS file holds the ship's attitude (two
// samples bracketing each frame's mid-exposure, from the truth: the interpolation then gives
// the truth); `startrack calibrate --mounting sensor.yaml --base-attitude ins.jsonl` solves
// every frame lost-in-space, takes each frame's base attitude from the file, fits and
// reports. Checked against the simulator's truth: the installation (gauge-free centre-ray
// tilt and roll) within 4 sigma of the reported uncertainty (+ 0.1" for the millisecond
// rounding of the times: 15"/s of sky rotation x 0.5 ms, and the roll rate of 6 deg/s x the
// INS's 1 us time stamps); the configured mounting kept; each frame's base attitude taken
// from the file. And the same frames with the head declared at the nominal mounting: the
// bootstrap replaces it with the one the frames imply, and the warning names both.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/astro/posix_time.hpp"
#include "core/attitude/frames.hpp"
#include "core/calib/sensor_model.hpp"
#include "core/calib/validation.hpp"
#include "core/common/units.hpp"
#include "tests/integration/support/child_process.hpp"

namespace startrack::testing {
namespace {

using namespace std::chrono_literals;

constexpr int kFrames = 12;
constexpr const char* kLon = "121.394444";
constexpr const char* kLat = "38.522222";

// The wide-10deg detector and optics (the wide_database fixture identifies it), distortion
// and a 150"/-100"/200" installation error, mounted 60 deg up, 135 deg from the bow, 37 deg
// about the boresight.
constexpr const char* kSensorYaml = R"(name: it-calibrate-ship-10deg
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
mounting:
  boresight_elevation_deg: 60
  boresight_azimuth_deg: 135
  rotation_deg: 37
)";

std::filesystem::path scratch_dir(const std::string& name) {
  std::string pattern =
      (std::filesystem::temp_directory_path() / ("startrack-" + name + "-XXXXXX")).string();
  if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  return pattern;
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

// `startrack simulate` of this file's ship: the sensor above at the zenith of the site, heading
// 30 deg, rolling +-10 deg over 9 s and pitching +-3 deg over 7 s, `count` frames `interval_s`
// apart from 2026-12-13T10:00:00Z, into dir/sim; `extra` adds options (turns, the INS).
RunResult simulate_ship(const std::filesystem::path& dir, int count, const std::string& interval_s,
                        const std::string& seed, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> argv{STARTRACK_BIN,
                                "simulate",
                                "--sensor",
                                (dir / "sensor.yaml").string(),
                                "--out",
                                (dir / "sim").string(),
                                "--zenith",
                                "--motion",
                                "ship",
                                "--lon",
                                kLon,
                                "--lat",
                                kLat,
                                "--height",
                                "50",
                                "--time",
                                "2026-12-13T10:00:00Z",
                                "--count",
                                std::to_string(count),
                                "--interval",
                                interval_s,
                                "--yaw",
                                "30",
                                "--roll-amplitude",
                                "10",
                                "--roll-period",
                                "9",
                                "--pitch-amplitude",
                                "3",
                                "--pitch-period",
                                "7",
                                "--seed",
                                seed,
                                "--catalog",
                                std::string(STARTRACK_STATE_DIR) + "/catalog.stcat",
                                "--no-png"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return run(argv, dir / "simulate");
}

// The installation of the fit (gauge-free, arcsec) against the true model's, within 4 sigma.
void expect_installation(const nlohmann::json& statistics, const nlohmann::json& truth) {
  const nlohmann::json& tm = truth.at("sensor_model");
  const calib::NominalGeometry g{tm.at("width_px").get<int>(), tm.at("height_px").get<int>(),
                                 tm.at("focal_length_px").get<double>()};
  const calib::SensorModel true_model(calib::SensorModelType::kPhysical, g,
                                      tm.at("param_vector").get<std::vector<double>>());
  const calib::InstallationAngles want = calib::installation_difference(
      true_model, calib::SensorModel::nominal(calib::SensorModelType::kPhysical, g));
  const nlohmann::json& inst = statistics.at("installation_vs_nominal_arcsec");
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
    EXPECT_LE(std::abs(got[k] - truth_arcsec[k]), 4.0 * sigma + 0.1) << names[k];
  }
}

TEST(CalibrateShip, MountedHeadOnARollingShipAgainstAnInsFile) {
  const std::filesystem::path dir = scratch_dir("calibrate-ship");
  std::ofstream(dir / "sensor.yaml") << kSensorYaml;
  const RunResult sim = simulate_ship(dir, kFrames, "600", "7");
  ASSERT_EQ(sim.code, 0) << sim.err;

  // The INS file: per frame two samples 5 ms either side of mid-exposure with the frame's
  // true attitude, stated to 1" (0.0003 deg) per axis: the frames' attitudes are fitted under
  // that prior, so the installation's sigma is the stars' and the 1" of each of 12 frames
  // (~0.5"), and an INS file that were not read (the FITS keywords taken, or the base
  // leveled) would put it tens of sigma off.
  std::vector<std::string> images;
  {
    std::ofstream ins(dir / "ins.jsonl");
    for (int i = 0; i < kFrames; ++i) {
      const nlohmann::json t = read_json(dir / "sim" / (frame_name(i) + ".truth.json"));
      const nlohmann::json& p = t.at("pointing");
      const frames::BaseAngles a{deg_to_rad(p.at("yaw_deg").get<double>()),
                                 deg_to_rad(p.at("pitch_deg").get<double>()),
                                 deg_to_rad(p.at("roll_base_deg").get<double>())};
      const Eigen::Quaterniond q(frames::ned_from_base_of(a));
      const std::int64_t mid =
          astro::posix_ns_from_iso8601(t.at("utc").get<std::string>(), "truth");
      for (const std::int64_t dt : {-5000000LL, 5000000LL}) {
        ins << nlohmann::json{{"utc_ns", mid + dt},
                              {"q_ned_from_base", {q.w(), q.x(), q.y(), q.z()}},
                              {"sigma_deg", {0.0003, 0.0003, 0.0003}},
                              {"source", "it-ins"}}
                   .dump()
            << "\n";
      }
      images.push_back((dir / "sim" / (frame_name(i) + ".fits")).string());
    }
  }
  const auto calibrate = [&](const std::string& mounting, const std::string& name) {
    std::vector<std::string> a{STARTRACK_BIN,
                               "calibrate",
                               "--mode",
                               "leading",
                               "--model",
                               "physical",
                               "--sensor",
                               (dir / "sensor.yaml").string(),
                               "--db",
                               std::string(STARTRACK_STATE_DIR) + "/wide-10deg.stpdb",
                               "--mounting",
                               mounting,
                               "--base-attitude",
                               (dir / "ins.jsonl").string(),
                               "--json",
                               "--out",
                               (dir / name / "c.json").string()};
    a.insert(a.end(), images.begin(), images.end());
    return run(a, dir / name);
  };
  const nlohmann::json truth = read_json(dir / "sim" / "frame_0000.truth.json");

  // The mounting as configured (the sensor file's `mounting` section).
  const RunResult cal = calibrate((dir / "sensor.yaml").string(), "configured");
  ASSERT_EQ(cal.code, 0) << cal.err;
  const nlohmann::json j = nlohmann::json::parse(cal.out);
  const nlohmann::json& st = j.at("statistics");
  EXPECT_FALSE(st.at("mounting").at("configured_replaced").get<bool>());
  EXPECT_NEAR(st.at("mounting").at("fitted_with").at("boresight_elevation_deg").get<double>(), 60.0,
              1e-9);
  // The frames imply the mounting plus the installation error (~270"): well inside 1 deg.
  EXPECT_LT(st.at("mounting").at("measured_vs_configured_deg").get<double>(), 0.2);
  for (const auto& f : j.at("provenance").at("frames")) {
    EXPECT_EQ(f.at("source").at("base_attitude_source").get<std::string>(),
              (dir / "ins.jsonl").string());
  }
  expect_installation(st, truth);

  // The head declared turned 90 deg about its boresight from where it is: the bootstrap takes
  // the frames' mounting (and says so).
  const RunResult boot = calibrate("60,135,127", "bootstrapped");
  ASSERT_EQ(boot.code, 0) << boot.err;
  const nlohmann::json jb = nlohmann::json::parse(boot.out);
  EXPECT_TRUE(jb.at("statistics").at("mounting").at("configured_replaced").get<bool>());
  bool warned = false;
  for (const auto& w : jb.at("warnings")) {
    warned |= w.get<std::string>().find("contradicts the frames") != std::string::npos;
  }
  EXPECT_TRUE(warned) << jb.at("warnings").dump();

  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
}

// The issue's INS (50 Hz, 0.01 deg roll/pitch and 0.05 deg heading white noise, 20 ms
// latency) as `startrack simulate --ins-*` writes it, and `startrack calibrate --time-offset`
// with the base references smoothed over the samples (the default --base-smoothing-s).
//
// Bounds, from the noise: a frame's smoothed reference keeps ~1.5 / sqrt(26) = 0.3 of a
// sample's noise (core/attitude/base_attitude_series smoothed_at): 11" roll/pitch, 53"
// heading. The heading's part projects on a 60-deg-elevation head as cos 60 = 0.5 of tilt and
// sin 60 = 0.87 of rotation about the boresight, so over kNoisyFrames = 30 frames the
// installation's sigma is ~sqrt(26^2 + 11^2) / sqrt(30) = 5" of tilt per axis and
// ~46 / sqrt(30) = 8.5" of rotation: the reported sigma must be no more than twice that (an
// interpolated reference, 0.05 deg whole per frame, gives 3x), and the error within 4
// reported sigma (+ 0.1", the times' rounding, above). The latency: dt moves a frame's stars
// by dt x rate (a few deg/s on this ship), so each frame pins it to ~(11..53") / (3 deg/s) ~
// 1-5 ms, 30 frames to well under the issue's 2 ms; within 4 sigma of 20 ms as well.
TEST(CalibrateShip, NoisyLateInsFileWithTheTimeOffsetFitted) {
  constexpr int kNoisyFrames = 30;
  const std::filesystem::path dir = scratch_dir("calibrate-ship-ins");
  std::ofstream(dir / "sensor.yaml") << kSensorYaml;
  const RunResult sim = simulate_ship(
      dir, kNoisyFrames, "1.3", "11",
      {"--turn", "5,12,90", "--turn", "22,12,90", "--ins-rate", "50", "--ins-roll-pitch-noise",
       "0.01", "--ins-heading-noise", "0.05", "--ins-latency", "20"});
  ASSERT_EQ(sim.code, 0) << sim.err;
  ASSERT_TRUE(std::filesystem::exists(dir / "sim" / "ins.jsonl"));
  std::vector<std::string> a{STARTRACK_BIN,
                             "calibrate",
                             "--mode",
                             "leading",
                             "--model",
                             "physical",
                             "--sensor",
                             (dir / "sensor.yaml").string(),
                             "--db",
                             std::string(STARTRACK_STATE_DIR) + "/wide-10deg.stpdb",
                             "--mounting",
                             (dir / "sensor.yaml").string(),
                             "--base-attitude",
                             (dir / "sim" / "ins.jsonl").string(),
                             "--time-offset",
                             "--json",
                             "--out",
                             (dir / "cal" / "c.json").string()};
  for (int i = 0; i < kNoisyFrames; ++i) {
    a.push_back((dir / "sim" / (frame_name(i) + ".fits")).string());
  }
  const RunResult cal = run(a, dir / "cal");
  ASSERT_EQ(cal.code, 0) << cal.err;
  const nlohmann::json j = nlohmann::json::parse(cal.out);
  const nlohmann::json& st = j.at("statistics");
  EXPECT_FALSE(st.at("mounting").at("configured_replaced").get<bool>());
  EXPECT_GE(j.at("provenance").at("frames").size(), static_cast<std::size_t>(kNoisyFrames - 2));
  const nlohmann::json truth = read_json(dir / "sim" / "frame_0000.truth.json");
  expect_installation(st, truth);
  const nlohmann::json& sigma = st.at("installation_vs_nominal_arcsec").at("sigma");
  EXPECT_LT(sigma.at(0).get<double>(), 10.0);
  EXPECT_LT(sigma.at(1).get<double>(), 10.0);
  EXPECT_LT(sigma.at(2).get<double>(), 17.0);
  const double dt_ms = st.at("time_offset_ms").at("value").get<double>();
  const double dt_sigma_ms = st.at("time_offset_ms").at("sigma").get<double>();
  std::printf("time offset %.3f ms +- %.3f ms (truth 20 ms)\n", dt_ms, dt_sigma_ms);
  EXPECT_LE(std::abs(dt_ms - 20.0), 2.0);
  EXPECT_LE(std::abs(dt_ms - 20.0), 4.0 * dt_sigma_ms + 0.1);

  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
}

}  // namespace
}  // namespace startrack::testing
