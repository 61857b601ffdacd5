// The set calibration of two heads in startrackd (issue 16 item 3): one daemon with a
// `heads:` list of two sim heads of one leveled base and one truth (the wide 10 deg sensor;
// the zenith head at its nominal mounting, the side head at 45 deg elevation whose TRUE
// mounting is its configured one turned by a known 3'/-2'/4' misalignment), both configured
// with the nominal (wrong) lens. `startrack calibrate --remote --mode leading` without a head
// (after an unknown --head refused by name over the wire) asks for the SET: the daemon pairs the
// heads' simultaneous frames, runs the one set calibration, applies both heads' models as one unit
// and writes one set record. Checked: the side head's alignment relative to the zenith head as
// applied, against the truth, within 3 sigma of the record's own covariance (the centroid noise
// through the fit), and far from the configured (nominal) one; both heads' Attitudes switch to the
// one set id together and never back; after a restart both heads start with the set record's
// models. DDS domain 58 (this test's own).
#include <signal.h>

#include <algorithm>
#include <cstdio>
#include <fstream>

#include <Eigen/Geometry>

#include "adapters/dds/bounded_string.hpp"
#include "core/attitude/mounting.hpp"
#include "core/calib/head_set_fit.hpp"
#include "core/calib/sensor_model.hpp"
#include "tests/integration/daemon/daemon_test_support.hpp"

namespace startrack::testing {
namespace {

using namespace std::chrono_literals;

constexpr int kDomain = 58;
constexpr double kFrameRateHz = 1.0;  // per head: two 1024^2 renders a second on the cores
const char* const kSite = "{lon_deg: 121.394444, lat_deg: 38.522222, height_m: 50.0}";

Eigen::Matrix3d small_rotation_arcsec(double x, double y, double z) {
  const Eigen::Vector3d v(arcsec_to_rad(x), arcsec_to_rad(y), arcsec_to_rad(z));
  return Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix();
}

// The side head's configured (nominal) mounting.
Eigen::Matrix3d side_nominal() {
  frames::MountingAngles a;
  a.boresight_elevation_rad = deg_to_rad(45.0);
  a.boresight_azimuth_rad = deg_to_rad(90.0);
  return frames::base_from_head_of(a, "test");
}

// Its true mounting: nominal x misalignment (head frame), 3.0', -2.0', 4.0'.
Eigen::Matrix3d side_true() {
  return side_nominal() * small_rotation_arcsec(180.0, -120.0, 240.0);
}

// The wide sensor's file with a `mounting` section (the sim's true installation).
std::filesystem::path side_sensor_file(const std::filesystem::path& dir) {
  std::ifstream in(std::string(STARTRACK_SOURCE_DIR) + "/config/sensors/wide-10deg.yaml");
  std::ofstream out(dir / "side-sensor.yaml");
  out << in.rdbuf();
  const Eigen::Matrix3d m = side_true();
  char rows[512];
  std::snprintf(rows, sizeof rows,
                "\nmounting:\n  base_from_head:\n    - [%.17g, %.17g, %.17g]\n"
                "    - [%.17g, %.17g, %.17g]\n    - [%.17g, %.17g, %.17g]\n",
                m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2), m(2, 0), m(2, 1), m(2, 2));
  out << rows;
  return dir / "side-sensor.yaml";
}

std::filesystem::path two_head_config(const std::filesystem::path& dir) {
  const std::string state = STARTRACK_STATE_DIR;
  const auto sim = [&](const std::string& name, const std::string& sensor_file) {
    return "    source:\n      type: sim\n      sim:\n        sensor_file: " + sensor_file +
           "\n        catalog: " + state +
           "/catalog.stcat\n        frame_rate_hz: " + std::to_string(kFrameRateHz) +
           "\n        start_time: 2026-12-13T20:00:00Z\n        truth_file: " +
           (dir / ("truth-" + name + ".jsonl")).string() + "\n        site: " + kSite +
           "\n        motion: {profile: leading}\n";
  };
  const std::string model =
      "    sensor_model: {type: physical, width_px: 1024, height_px: 1024, fov_deg: 10.0, "
      "params: {}}\n";
  std::ofstream out(dir / "startrackd.yaml");
  out << "sensor_id: it-setcal\n"
      << "log_level: info\n"
      << "state_dir: " << dir.string() << "\n"
      << "catalog: " << state << "/catalog.stcat\n"
      << "database: " << state << "/wide-10deg.stpdb\n"
      << "site: " << kSite << "\n"
      << "dds: {domain_id: " << kDomain << "}\n"
      << "pipeline: {workers: 1, queue_capacity: 4}\n"
      << "health: {period_s: 0.5}\n"
      << "heads:\n"
      << "  - id: zenith\n"
      << model
      << sim("zenith", std::string(STARTRACK_SOURCE_DIR) + "/config/sensors/wide-10deg.yaml")
      << "  - id: side\n"
      << model
      << "    mounting: {boresight_elevation_deg: 45.0, boresight_azimuth_deg: 90.0, "
         "rotation_deg: 0.0}\n"
      << sim("side", side_sensor_file(dir).string());
  return dir / "startrackd.yaml";
}

// The sim's true lens (config/sensors/wide-10deg.yaml true_model).
calib::SensorModel true_lens() {
  calib::NominalGeometry g;
  g.width_px = 1024;
  g.height_px = 1024;
  g.focal_length_px = 512.0 / std::tan(deg_to_rad(5.0));
  const calib::SensorModel nominal =
      calib::SensorModel::nominal(calib::SensorModelType::kPhysical, g);
  std::vector<double> p(nominal.params().begin(), nominal.params().end());
  p[4] = -0.05;                  // k1
  p[7] = 1.0e-5;                 // p1
  p[9] = arcsec_to_rad(60.0);    // rx
  p[10] = arcsec_to_rad(30.0);   // ry
  p[11] = arcsec_to_rad(-90.0);  // rz
  return calib::SensorModel(calib::SensorModelType::kPhysical, g, p, "test truth");
}

TEST(DaemonRemoteSetCalibration, TheSetOfTwoHeadsIsCalibratedAndAppliedAsOneUnit) {
  const auto dir = scratch_dir("setcal");
  const auto config = two_head_config(dir);
  Subscriber subscriber("it-setcal", std::nullopt, kDomain);
  ChildProcess daemon(daemon_argv(config), loopback_env(), dir / "startrackd");
  const auto head_attitudes = [](const Subscriber::Received& r, const std::string& head) {
    std::size_t n = 0;
    for (const auto& a : r.attitudes) n += dds::to_string(a.head) == head;
    return n;
  };
  ASSERT_TRUE(subscriber.wait_until(
      [&](const auto& r) {
        return head_attitudes(r, "zenith") >= 2 && head_attitudes(r, "side") >= 2;
      },
      60s))
      << daemon.stderr_text();

  // Over the wire: an unknown head is refused by name with the configured ids (exit 4).
  ChildProcess unknown(
      {STARTRACK_BIN, "calibrate", "--remote", "--sensor-id", "it-setcal", "--mode", "leading",
       "--model", "physical", "--frames", "12", "--head", "nosuch", "--requester",
       "integration-test", "--domain", std::to_string(kDomain), "--timeout", "30"},
      loopback_env(), dir / "calibrate-unknown");
  const auto unknown_code = unknown.wait(60s);
  ASSERT_TRUE(unknown_code.has_value());
  EXPECT_EQ(*unknown_code, 4) << unknown.stdout_text() << unknown.stderr_text();
  EXPECT_NE(unknown.stdout_text().find("head 'nosuch' is not configured (heads: 'zenith', 'side')"),
            std::string::npos)
      << unknown.stdout_text();

  ChildProcess remote({STARTRACK_BIN, "calibrate", "--remote", "--sensor-id", "it-setcal", "--mode",
                       "leading", "--model", "physical", "--frames", "12", "--requester",
                       "integration-test", "--domain", std::to_string(kDomain), "--timeout", "100"},
                      loopback_env(), dir / "calibrate-remote");
  const auto code = remote.wait(120s);
  ASSERT_TRUE(code.has_value()) << "calibrate --remote did not finish";
  ASSERT_EQ(*code, 0) << remote.stdout_text() << remote.stderr_text() << daemon.stderr_text();

  // The one APPLIED status: of the set (head ""), the set id in use.
  std::string set_id;
  ASSERT_TRUE(subscriber.wait_until(
      [&](const auto& r) {
        for (const auto& s : r.statuses) {
          if (s.state == startrack_CALIBRATION_APPLIED) {
            EXPECT_EQ(dds::to_string(s.head), "");
            EXPECT_EQ(dds::to_string(s.calibration_id_in_use),
                      dds::to_string(s.calibration_id_new));
            set_id = dds::to_string(s.calibration_id_new);
            return true;
          }
        }
        return false;
      },
      10s));
  ASSERT_FALSE(set_id.empty());
  // Both heads' attitudes with the set's model.
  const auto with_set = [&](const Subscriber::Received& r, const std::string& head) {
    std::size_t n = 0;
    for (const auto& a : r.attitudes)
      n += dds::to_string(a.head) == head && dds::to_string(a.calibration_id) == set_id;
    return n;
  };
  ASSERT_TRUE(subscriber.wait_until(
      [&](const auto& r) { return with_set(r, "zenith") >= 3 && with_set(r, "side") >= 3; }, 30s))
      << daemon.stderr_text();
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(10s).value_or(-1), 0) << daemon.stderr_text();

  // Together and for good: each head's frames after its first with the set id all have it,
  // and the two heads' first such frames are at most two frame periods apart (a frame in
  // flight at the swap was solved before it).
  const auto received = subscriber.snapshot();
  std::map<std::string, std::int64_t> first_new;
  for (const auto& a : received.attitudes) {
    const std::string head = dds::to_string(a.head);
    if (head.empty()) continue;  // the fused sample
    const bool is_new = dds::to_string(a.calibration_id) == set_id;
    if (is_new && !first_new.count(head)) first_new[head] = a.frame_time.utc_posix_ns;
    if (first_new.count(head) && a.frame_time.utc_posix_ns > first_new[head]) {
      EXPECT_TRUE(is_new) << "head " << head << " went back to "
                          << dds::to_string(a.calibration_id);
    }
  }
  ASSERT_EQ(first_new.size(), 2u);
  EXPECT_LE(std::llabs(first_new["zenith"] - first_new["side"]),
            static_cast<long long>(2.0e9 / kFrameRateHz));

  // The set record, as applied: each head's model at its configured mounting.
  const auto path = dir / "calibrations" / "set.d" / (set_id + ".json");
  ASSERT_TRUE(std::filesystem::exists(path));
  const nlohmann::json doc = nlohmann::json::parse(std::ifstream(path));
  const calib::HeadSetRecord record = calib::head_set_record_from_json(doc, path.string());
  ASSERT_EQ(record.heads.size(), 2u);
  const Eigen::Matrix3d nominal[2] = {Eigen::Matrix3d::Identity(), side_nominal()};
  Eigen::Matrix3d ray[2];
  for (std::size_t h = 0; h < 2; ++h) {
    const calib::SensorModel applied = calib::model_with_mounting(record.heads[h].model, nominal[h],
                                                                  record.heads[h].base_from_head);
    ray[h] = calib::centre_ray_frame(applied, nominal[h]);
  }
  const Eigen::Matrix3d applied_rel = ray[0].transpose() * ray[1];
  const calib::SensorModel lens = true_lens();
  const Eigen::Matrix3d true_rel =
      calib::centre_ray_frame(lens, Eigen::Matrix3d::Identity()).transpose() *
      calib::centre_ray_frame(lens, side_true());
  const calib::SensorModel nominal_lens =
      calib::SensorModel::nominal(calib::SensorModelType::kPhysical, lens.geometry());
  const Eigen::Matrix3d configured_rel =
      calib::centre_ray_frame(nominal_lens, Eigen::Matrix3d::Identity()).transpose() *
      calib::centre_ray_frame(nominal_lens, side_nominal());
  const Eigen::Vector3d e = calib::alignment_error_rad(applied_rel, true_rel);
  const Eigen::Vector3d e_configured = calib::alignment_error_rad(configured_rel, true_rel);
  const auto& rel = doc.at("relative_alignment").at(0);
  ASSERT_EQ(rel.at("head"), "side");
  const std::vector<double> sigma = rel.at("sigma_arcsec").get<std::vector<double>>();
  std::printf(
      "set %s: side relative to zenith, applied - truth: tilt %.2f\" %.2f\" roll %.2f\" "
      "(1-sigma %.2f\" %.2f\" %.2f\"); configured - truth %.1f\" %.1f\" %.1f\"\n",
      set_id.c_str(), rad_to_arcsec(e.x()), rad_to_arcsec(e.y()), rad_to_arcsec(e.z()), sigma[0],
      sigma[1], sigma[2], rad_to_arcsec(e_configured.x()), rad_to_arcsec(e_configured.y()),
      rad_to_arcsec(e_configured.z()));
  for (int i = 0; i < 3; ++i) {
    // The record's 1-sigma is the centroid noise through the fit (scaled by its chi-square):
    // the recovered alignment within 3 sigma; the sigma itself a few arcseconds at most for
    // 9 fitted epochs of tens of stars at 35"/px.
    EXPECT_GT(sigma[static_cast<std::size_t>(i)], 0.0);
    EXPECT_LT(sigma[static_cast<std::size_t>(i)], 10.0);
    EXPECT_LE(std::fabs(rad_to_arcsec(e[i])), 3.0 * sigma[static_cast<std::size_t>(i)])
        << "axis " << i;
  }
  // The configured alignment is off by the misalignment (arcminutes): the set found it.
  EXPECT_GT(rad_to_arcsec(e_configured.norm()), 200.0);

  // The set survives a restart as a unit: both heads start with the set record's models
  // (set.d/current.json was made current after the heads' own, which they have none of).
  {
    Subscriber again("it-setcal", std::nullopt, kDomain);
    ChildProcess restarted(daemon_argv(config), loopback_env(), dir / "startrackd-2");
    const auto both_with_set = [&](const Subscriber::Received& r) {
      std::size_t zenith = 0, side = 0, other = 0;
      for (const auto& a : r.attitudes) {
        const std::string head = dds::to_string(a.head);
        if (head.empty()) continue;
        const bool is_set = dds::to_string(a.calibration_id) == set_id;
        other += !is_set;
        (head == "zenith" ? zenith : side) += is_set;
      }
      return zenith >= 2 && side >= 2 && other == 0;
    };
    EXPECT_TRUE(again.wait_until(both_with_set, 60s)) << restarted.stderr_text();
    restarted.signal(SIGTERM);
    EXPECT_EQ(restarted.wait(10s).value_or(-1), 0) << restarted.stderr_text();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace startrack::testing
