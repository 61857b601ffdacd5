// Remote leading calibration with each frame's own conditions: startrackd on the sim source
// with `time.iers_file` (an IERS table whose UT1 - UTC is 0.8 s, as the simulator renders
// with, while time.dut1_s stays 0) and `position.from_dds` (the ship's navigation publishes
// the true site on ShipPosition, while the configured static site is 0.5 deg off). The
// leading fit must use the IERS UT1 and the ShipPosition of each frame, as the solver did:
// the applied installation then matches the simulator's true one (the sensor file's model)
// within the fit's own noise. With the configured site and DUT1 instead (the calibration
// before it took the frames' conditions) the daemon applied an installation 1400" / 1803" /
// 1100" (tilt x, tilt y, roll) off the truth, against sigmas of 0.19" / 0.20" / 2.0".
// A second case keeps the true static site and no ShipPosition: UT1 alone is at stake.
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <thread>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/timestamp.hpp"
#include "adapters/sim_output/sensor_file.hpp"
#include "core/calib/calibration_file.hpp"
#include "core/calib/validation.hpp"
#include "tests/integration/daemon/daemon_test_support.hpp"

namespace startrack::testing {
namespace {

using namespace std::chrono_literals;

constexpr double kLonDeg = 121.394444, kLatDeg = 38.522222, kHeightM = 50.0;  // the sim's site
constexpr double kDut1_s = 0.8;

// A finals2000A table (the fixed columns IersTable reads: MJD 8-15, PM-x 19-27, PM-y 38-46,
// UT1-UTC 59-68) holding UT1 - UTC = kDut1_s and no polar motion (the sim renders none) over
// the days around the sim's start, 2026-12-13 (MJD 61387).
void write_iers_table(const std::filesystem::path& path) {
  std::ofstream out(path);
  for (int mjd = 61380; mjd <= 61400; ++mjd) {
    std::string line(68, ' ');
    const auto put = [&](std::size_t first, std::size_t last, const std::string& text) {
      line.replace(last - text.size(), text.size(), text);
      (void)first;
    };
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", static_cast<double>(mjd));
    put(8, 15, buf);
    put(19, 27, "0.000000");
    put(38, 46, "0.000000");
    std::snprintf(buf, sizeof buf, "%.7f", kDut1_s);
    put(59, 68, buf);
    out << line << "\n";
  }
}

// Runs startrackd on the leading sim (UT1 - UTC kDut1_s) with `time.iers_file` (the table
// above) and time.dut1_s 0, the static `site` given, and with position_from_dds a ShipPosition
// publisher of the true site; sends `startrack calibrate --remote --mode leading` and checks
// the applied installation against the truth and the conditions recorded per frame.
void calibrate_and_check(const std::string& name, const std::string& static_site,
                         bool position_from_dds) {
  const auto dir = scratch_dir(name);
  write_iers_table(dir / "finals2000A.all");
  DaemonConfig config;
  config.sensor_id = "it-" + name;
  config.profile = "leading";
  config.frame_rate_hz = 1.5;  // as the other remote calibration test: the fit shares the cores
  config.model_params = "{}";  // the nominal model: wrong by the 67" mounting tilt
  config.site = static_site;
  config.sim_extra = "    dut1_s: " + std::to_string(kDut1_s) + "\n";
  config.extra =
      std::string(position_from_dds ? "position: {from_dds: true, max_age_s: 3.0}\n" : "") +
      "time: {dut1_s: 0.0, iers_file: " + (dir / "finals2000A.all").string() + "}\n";
  const auto config_file = write_config(dir, config);

  Subscriber subscriber(config.sensor_id);
  dds::Topic<dds::ShipPosition> topic(subscriber.participant());
  dds::Writer<dds::ShipPosition> writer(subscriber.participant(), topic);
  dds::ShipPosition p{};
  dds::copy_bounded(p.sensor_id, config.sensor_id);
  p.lon_rad = deg_to_rad(kLonDeg);
  p.lat_rad = deg_to_rad(kLatDeg);
  p.height_m = kHeightM;
  p.time = dds::timestamp_now();
  if (position_from_dds) writer.write(p);  // transient-local: the daemon gets it when it joins
  std::atomic<bool> stop{false};
  std::thread navigation([&] {
    while (!stop && position_from_dds) {
      std::this_thread::sleep_for(500ms);
      p.time = dds::timestamp_now();
      writer.write(p);
    }
  });
  struct JoinNavigation {
    std::atomic<bool>& stop;
    std::thread& thread;
    ~JoinNavigation() {
      stop = true;
      thread.join();
    }
  } join_navigation{stop, navigation};

  ChildProcess daemon(daemon_argv(config_file), loopback_env(), dir / "startrackd");
  ASSERT_TRUE(subscriber.wait_until([](const auto& r) { return r.attitudes.size() >= 6; }, 60s))
      << daemon.stderr_text();
  ChildProcess remote({STARTRACK_BIN, "calibrate", "--remote", "--sensor-id", config.sensor_id,
                       "--mode", "leading", "--model", "physical", "--frames", "24", "--requester",
                       "integration-test", "--timeout", "150"},
                      loopback_env(), dir / "calibrate-remote");
  const auto remote_code = remote.wait(180s);
  ASSERT_TRUE(remote_code.has_value()) << "calibrate --remote did not finish";
  EXPECT_EQ(*remote_code, 0) << remote.stdout_text() << remote.stderr_text()
                             << daemon.stderr_text();
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(5s).value_or(-1), 0) << daemon.stderr_text();

  const auto current = dir / "calibrations" / "current.json";
  ASSERT_TRUE(std::filesystem::exists(current)) << "no calibration applied";
  const calib::CalibrationRecord record = calib::read_calibration_file(current);

  // The applied installation against the simulator's truth (installation error 0), per
  // angle within 4 sigma of the fit's own covariance (from the centroid noise, inflated by
  // the reduced chi-square when above 1).
  const sim::SensorDescription sensor = sim_output::load_sensor_description(
      std::filesystem::path(STARTRACK_SOURCE_DIR) / "config/sensors/wide-10deg.yaml");
  const calib::InstallationAngles d =
      calib::installation_difference(record.model, sensor.true_model());
  const Eigen::Matrix3d cov = calib::installation_covariance(record.model, record.covariance);
  const double error_arcsec[3] = {rad_to_arcsec(d.tilt_x_rad), rad_to_arcsec(d.tilt_y_rad),
                                  rad_to_arcsec(d.roll_rad)};
  const char* names[3] = {"tilt_x", "tilt_y", "roll"};
  for (int k = 0; k < 3; ++k) {
    const double sigma_arcsec = rad_to_arcsec(std::sqrt(cov(k, k)));
    std::printf("installation %s: %.3f\" from the truth, sigma %.3f\" (%.1f sigma)\n", names[k],
                error_arcsec[k], sigma_arcsec, error_arcsec[k] / sigma_arcsec);
    EXPECT_LE(std::abs(error_arcsec[k]), 4.0 * sigma_arcsec) << names[k];
  }

  // Each frame was converted with the IERS UT1 and the true site (the ShipPosition's).
  const nlohmann::json& frames = record.provenance.at("frames");
  ASSERT_GE(frames.size(), 24u);
  for (const nlohmann::json& f : frames) {
    EXPECT_NEAR(f.at("dut1_s").get<double>(), kDut1_s, 1e-9) << f.at("name");
    EXPECT_NEAR(f.at("site").at("longitude_deg").get<double>(), kLonDeg, 1e-9) << f.at("name");
    EXPECT_NEAR(f.at("site").at("latitude_deg").get<double>(), kLatDeg, 1e-9) << f.at("name");
  }
}

TEST(DaemonRemoteCalibration, LeadingFitUsesTheIersTableAndTheShipPositionOfEachFrame) {
  // The static site 0.5 deg off (with it, the installation would be off by ~1800").
  calibrate_and_check("calconditions", "{lon_deg: 121.894444, lat_deg: 38.022222, height_m: 50.0}",
                      true);
}

TEST(DaemonRemoteCalibration, LeadingFitUsesTheIersUt1) {
  // The true static site, no ShipPosition: only UT1 is at stake (with time.dut1_s = 0 instead
  // of the table's 0.8 s, the Earth rotation error tilts the installation by ~10").
  calibrate_and_check("calut1", "{lon_deg: 121.394444, lat_deg: 38.522222, height_m: 50.0}", false);
}

}  // namespace
}  // namespace startrack::testing
