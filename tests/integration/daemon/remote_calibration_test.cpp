// Remote calibration: the daemon starts with a deliberately wrong sensor model (the nominal
// physical model of a lens that really has k1 = -0.05 and a 60"/30"/-90" mounting rotation);
// `startrack calibrate --remote --mode leading` is sent; the status goes collecting ->
// fitting -> validating -> applied; the attitude error against the simulator's truth drops
// from the wrong model's bias to the noise floor; attitude kept flowing during the fit.
// Also: bad requests on the wire are rejected with a reason while attitude keeps flowing.
#include <signal.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <set>

#include "adapters/dds/bounded_string.hpp"
#include "tests/integration/daemon/daemon_test_support.hpp"

namespace startrack::testing {
namespace {

using namespace std::chrono_literals;

std::vector<startrack_CalibrationState> states_of(const Subscriber::Received& r,
                                                  const std::string& request_id) {
  std::vector<startrack_CalibrationState> states;
  for (const auto& s : r.statuses) {
    if (dds::to_string(s.request_id) == request_id &&
        (states.empty() || states.back() != s.state)) {
      states.push_back(s.state);
    }
  }
  return states;
}

TEST(DaemonRemoteCalibration, LeadingRefitBringsTheWrongModelToTheNoiseFloor) {
  const auto dir = scratch_dir("remotecal");
  DaemonConfig config;
  config.sensor_id = "it-calibration";
  config.profile = "leading";
  config.frame_rate_hz =
      1.5;  // a 1024 x 1024 render takes 0.1-0.4 s here, the fit shares the cores
  config.model_params = "{}";  // the nominal model: wrong
  const auto config_file = write_config(dir, config);
  Subscriber subscriber(config.sensor_id);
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

  // Attitude with the new model.
  const std::size_t n_before = subscriber.attitude_count();
  ASSERT_TRUE(subscriber.wait_until(
      [&](const auto& r) { return r.attitudes.size() >= n_before + 9; }, 30s));
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(5s).value_or(-1), 0) << daemon.stderr_text();

  const auto received = subscriber.snapshot();
  const auto truth = read_truth(dir / "truth.jsonl");
  // The request id: the one status stream that reached APPLIED.
  std::string request_id, new_id;
  for (const auto& s : received.statuses) {
    if (s.state == startrack_CALIBRATION_APPLIED) {
      request_id = dds::to_string(s.request_id);
      new_id = dds::to_string(s.calibration_id_new);
    }
  }
  ASSERT_FALSE(request_id.empty()) << "no APPLIED status";
  const auto states = states_of(received, request_id);
  const std::vector<startrack_CalibrationState> expected{
      startrack_CALIBRATION_COLLECTING, startrack_CALIBRATION_FITTING,
      startrack_CALIBRATION_VALIDATING, startrack_CALIBRATION_APPLIED};
  EXPECT_EQ(states, expected);

  std::vector<double> error_before, error_after;
  int after_total = 0;
  SigmaTally after_tally;
  for (const auto& a : received.attitudes) {
    if (a.status != startrack_ATTITUDE_VALID && a.status != startrack_ATTITUDE_DEGRADED) continue;
    const auto t = truth.find(a.frame_time.utc_posix_ns);
    ASSERT_NE(t, truth.end());
    const double e = cross_boresight_error_arcsec(a, t->second);
    if (dds::to_string(a.calibration_id) == new_id) {
      error_after.push_back(e);
      ++after_total;
      EXPECT_EQ(a.status, startrack_ATTITUDE_VALID) << dds::to_string(a.reason);
      after_tally.add(worst_three_sigma_ratio(a, t->second));
    } else {
      error_before.push_back(e);
    }
  }
  ASSERT_GE(error_before.size(), 6u);
  ASSERT_GE(error_after.size(), 6u);
  std::sort(error_before.begin(), error_before.end());
  std::sort(error_after.begin(), error_after.end());
  const double median_before = error_before[error_before.size() / 2];
  const double median_after = error_after[error_after.size() / 2];
  std::printf("cross-boresight error vs truth: median %.2f\" before, %.2f\" after (%s)\n",
              median_before, median_after, new_id.c_str());
  // The wrong model is biased by the 67" mounting tilt; the calibrated one sits at the noise
  // floor (sub-arcsecond for ~40 stars at 35"/px with 0.05-0.1 px centroids).
  EXPECT_GT(median_before, 30.0);
  EXPECT_LT(median_after, 3.0);
  EXPECT_TRUE(after_tally.ok()) << "with the new model: " << after_tally.summary() << " ("
                                << after_total << " frames)";

  // Attitude never stopped: consecutive frames at most two frame periods apart.
  const double period_s = 1.0 / config.frame_rate_hz;
  double worst_gap_s = 0.0;
  for (std::size_t i = 1; i < received.attitudes.size(); ++i) {
    const double gap_s =
        1e-9 * static_cast<double>(received.attitudes[i].frame_time.utc_posix_ns -
                                   received.attitudes[i - 1].frame_time.utc_posix_ns);
    worst_gap_s = std::max(worst_gap_s, gap_s);
  }
  EXPECT_LE(worst_gap_s, 2.0 * period_s + 1e-6) << "a gap in the attitude stream";

  // The calibration the daemon wrote serves `startrack solve --calibration` offline: a
  // leveled, north-aligned frame of the same sensor reads yaw/pitch/roll 0 within 3 sigma.
  const auto current = dir / "calibrations" / "current.json";
  ASSERT_TRUE(std::filesystem::exists(current));
  ChildProcess simulate(
      {STARTRACK_BIN, "simulate", "--sensor",
       std::string(STARTRACK_SOURCE_DIR) + "/config/sensors/wide-10deg.yaml", "--out",
       (dir / "offline").string(), "--zenith", "--lon", "121.394444", "--lat", "38.522222",
       "--height", "50", "--time", "2026-12-13T20:00:00Z", "--catalog",
       std::string(STARTRACK_STATE_DIR) + "/catalog.stcat", "--no-png"},
      {}, dir / "simulate");
  ASSERT_EQ(simulate.wait(60s).value_or(-1), 0) << simulate.stderr_text();
  ChildProcess solve({STARTRACK_BIN, "solve", (dir / "offline" / "frame_0000.fits").string(),
                      "--db", std::string(STARTRACK_STATE_DIR) + "/wide-10deg.stpdb",
                      "--calibration", current.string(), "--time", "2026-12-13T20:00:00Z", "--lon",
                      "121.394444", "--lat", "38.522222", "--height", "50", "--json"},
                     {}, dir / "solve");
  ASSERT_EQ(solve.wait(60s).value_or(-1), 0) << solve.stderr_text();
  const nlohmann::json j = nlohmann::json::parse(solve.stdout_text());
  EXPECT_EQ(j.at("calibration_id").get<std::string>(), new_id);
  EXPECT_EQ(j.at("status").get<std::string>(), "valid");
  const double cross_arcsec = j.at("attitude_sigma_arcsec").at("cross_boresight").get<double>();
  const double roll_arcsec = j.at("attitude_sigma_arcsec").at("roll").get<double>();
  const double yaw_deg = std::remainder(j.at("yaw_deg").get<double>(), 360.0);
  std::printf("offline solve with %s: yaw %.2f\" pitch %.2f\" roll %.2f\" (sigma %.2f\"/%.2f\")\n",
              new_id.c_str(), 3600.0 * yaw_deg, 3600.0 * j.at("pitch_deg").get<double>(),
              3600.0 * j.at("roll_base_deg").get<double>(), cross_arcsec, roll_arcsec);
  EXPECT_LE(std::abs(3600.0 * j.at("pitch_deg").get<double>()), 3.0 * cross_arcsec + 0.3);
  EXPECT_LE(std::abs(3600.0 * j.at("roll_base_deg").get<double>()), 3.0 * cross_arcsec + 0.3);
  EXPECT_LE(std::abs(3600.0 * yaw_deg), 3.0 * roll_arcsec + 0.3);
}

dds::CalibrationRequest request(const std::string& sensor, const std::string& id) {
  dds::CalibrationRequest r{};
  dds::copy_bounded(r.sensor_id, sensor);
  dds::copy_bounded(r.request_id, id);
  dds::copy_bounded(r.requester, "integration-test");
  r.mode = startrack_CALIBRATION_LEADING;
  dds::copy_bounded(r.model, "physical");
  r.frames = 20;
  return r;
}

TEST(DaemonRemoteCalibration, BadRequestsOnTheWireAreRejectedWithReasons) {
  const auto dir = scratch_dir("badrequests");
  DaemonConfig config;
  config.sensor_id = "it-badreq";
  const auto config_file = write_config(dir, config);
  Subscriber subscriber(config.sensor_id);
  dds::Topic<dds::CalibrationRequest> topic(subscriber.participant());
  dds::Writer<dds::CalibrationRequest> writer(subscriber.participant(), topic);
  ChildProcess daemon(daemon_argv(config_file), loopback_env(), dir / "startrackd");
  ASSERT_TRUE(subscriber.wait_until([](const auto& r) { return r.attitudes.size() >= 4; }, 60s))
      << daemon.stderr_text();
  ASSERT_TRUE(writer.wait_for_readers(1, 5000ms));

  std::map<std::string, std::string> expect_reason_contains;
  auto r1 = request(config.sensor_id, "bad-site");
  r1.site_override = true;
  r1.site_lat_rad = 3.0;  // > pi/2
  r1.site_lon_rad = 0.5;
  writer.write(r1);
  expect_reason_contains["bad-site"] = "lat";
  auto r2 = request(config.sensor_id, "bad-model");
  dds::copy_bounded(r2.model, "zernike37");
  writer.write(r2);
  expect_reason_contains["bad-model"] = "zernike37";
  auto r3 = request(config.sensor_id, "huge-frames");
  r3.frames = 4000000000u;
  writer.write(r3);
  expect_reason_contains["huge-frames"] = "4000000000";
  // (An out-of-range mode enum cannot be sent at all: Cyclone's writer refuses it with
  // "Bad Parameter", and its reader drops such a sample from a foreign writer.)
  auto r5 = request(config.sensor_id, "nan-weather");
  r5.weather_override = true;
  r5.pressure_hpa = std::nan("");
  writer.write(r5);
  expect_reason_contains["nan-weather"] = "pressure";
  // A flood: 30 requests at once. Every one gets a state; beyond the first accepted one they
  // are rejected (busy or flood).
  for (int i = 0; i < 30; ++i) {
    auto r = request(config.sensor_id, "flood-" + std::to_string(i));
    r.dry_run = true;
    writer.write(r);
  }
  const auto all_answered = [&](const Subscriber::Received& r) {
    std::set<std::string> answered;
    for (const auto& s : r.statuses) answered.insert(dds::to_string(s.request_id));
    for (const auto& [id, _] : expect_reason_contains) {
      if (answered.count(id) == 0) return false;
    }
    for (int i = 0; i < 30; ++i) {
      if (answered.count("flood-" + std::to_string(i)) == 0) return false;
    }
    return true;
  };
  EXPECT_TRUE(subscriber.wait_until(all_answered, 20s)) << daemon.stderr_text();
  const std::size_t n_after_flood = subscriber.attitude_count();
  // Attitude keeps flowing.
  EXPECT_TRUE(subscriber.wait_until(
      [&](const auto& r) { return r.attitudes.size() >= n_after_flood + 8; }, 10s));
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(5s).value_or(-1), 0) << daemon.stderr_text();

  const auto received = subscriber.snapshot();
  for (const auto& [id, fragment] : expect_reason_contains) {
    bool rejected = false;
    for (const auto& s : received.statuses) {
      if (dds::to_string(s.request_id) != id) continue;
      EXPECT_EQ(s.state, startrack_CALIBRATION_REJECTED) << id;
      const std::string reason = dds::to_string(s.reason);
      EXPECT_NE(reason.find(fragment), std::string::npos) << id << ": " << reason;
      rejected = rejected || s.state == startrack_CALIBRATION_REJECTED;
    }
    EXPECT_TRUE(rejected) << id;
  }
  int flood_rejected = 0, flood_accepted = 0;
  for (int i = 0; i < 30; ++i) {
    const auto states = states_of(received, "flood-" + std::to_string(i));
    ASSERT_FALSE(states.empty());
    if (states.front() == startrack_CALIBRATION_REJECTED) ++flood_rejected;
    if (states.front() == startrack_CALIBRATION_COLLECTING) ++flood_accepted;
  }
  EXPECT_LE(flood_accepted, 1);
  EXPECT_GE(flood_rejected, 29);
}

}  // namespace
}  // namespace startrack::testing
