// Operations (issue 14 item 3), end to end with real processes on loopback DDS:
//   - `startrack status` against a daemon on the sim source: the table and --json, exit
//     codes 0 healthy, 1 degraded (stale health), 4 no such sensor; the software version
//     in SensorHealth is startrackd's --version.
//   - `startrack calibration list / show / rollback`: a daemon starts on a wrong stored
//     calibration B (current.json) with a good one A kept beside it; a rollback of an unknown
//     id is refused by name, a rollback to A over DDS is validated on fresh frames and
//     applied (A becomes current.json and the model of the attitudes, whose error drops to
//     the noise floor), a rollback back to the worse B is refused by the validation.
//   - journald: the daemon logs through the journal's native protocol to a stand-in socket;
//     the warning of the refused rollback carries PRIORITY 4 and SENSOR_ID, a configuration
//     error PRIORITY 3, and neither also goes to stderr.
#include <signal.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "adapters/dds/bounded_string.hpp"
#include "core/calib/calibration_file.hpp"
#include "core/calib/sensor_model.hpp"
#include "tests/integration/daemon/daemon_test_support.hpp"
#include "tests/integration/support/journal_stand_in.hpp"

namespace startrack::testing {
namespace {

using namespace std::chrono_literals;

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// ChildProcess output is complete once the process has ended.
struct Ran {
  int code = -1;
  std::string out, err;
};
Ran run(std::vector<std::string> argv, const std::filesystem::path& log, int timeout_s = 120) {
  ChildProcess p(std::move(argv), loopback_env(), log);
  Ran r;
  r.code = p.wait(std::chrono::seconds(timeout_s)).value_or(-1);
  r.out = p.stdout_text();
  r.err = p.stderr_text();
  return r;
}

TEST(Operations, StatusReportsEachSensorAndExitsByState) {
  const auto dir = scratch_dir("status");
  DaemonConfig config;
  config.sensor_id = "it-ops-status";
  const auto config_file = write_config(dir, config);
  Subscriber subscriber(config.sensor_id);
  ChildProcess daemon(daemon_argv(config_file), loopback_env(), dir / "startrackd");
  ASSERT_TRUE(subscriber.wait_until(
      [](const auto& r) { return r.health.size() >= 2 && r.attitudes.size() >= 4; }, 90s))
      << daemon.stderr_text();

  const Ran version = run({STARTRACKD_BIN, "--version"}, dir / "version", 30);
  ASSERT_EQ(version.code, 0);
  std::string daemon_version = version.out.substr(std::string("startrackd ").size());
  daemon_version.erase(daemon_version.find_last_not_of("\n") + 1);
  EXPECT_NE(daemon_version.find(" (git "), std::string::npos) << version.out;
  const Ran cli_version = run({STARTRACK_BIN, "--version"}, dir / "cli-version", 30);
  EXPECT_EQ(cli_version.out, "startrack " + daemon_version + "\n");

  // Every sensor on the domain: `status` returns once it has heard from one, and other tests'
  // daemons may share this loopback domain under ctest -j, so ask again (bounded) until this
  // test's sensor is among those heard.
  Ran json;
  nlohmann::json j;
  const nlohmann::json* mine = nullptr;
  for (int attempt = 0; attempt < 20 && mine == nullptr; ++attempt) {
    json = run({STARTRACK_BIN, "status", "--json", "--wait", "30"}, dir / "status-json");
    ASSERT_EQ(json.code, 0) << json.out << json.err;
    j = nlohmann::json::parse(json.out);
    for (const auto& s : j.at("sensors")) {
      if (s.at("sensor_id") == config.sensor_id) mine = &s;
    }
  }
  ASSERT_NE(mine, nullptr) << json.out;
  EXPECT_EQ(mine->at("state"), "healthy") << mine->dump();
  EXPECT_EQ(mine->at("health").at("camera_state"), "streaming");
  EXPECT_EQ(mine->at("health").at("software_version"), daemon_version);
  EXPECT_EQ(mine->at("calibration").at("calibration_id_in_use"), "configured-physical");
  EXPECT_EQ(mine->at("calibration").at("state"), "idle");
  EXPECT_LT(mine->at("health_age_s").get<double>(), 5.0);
  const double elapsed_s = j.at("elapsed_s").get<double>();
  std::printf("startrack status: discovery and both samples in %.3f s on loopback\n", elapsed_s);
  EXPECT_LT(elapsed_s, 30.0);

  const Ran table = run({STARTRACK_BIN, "status", "--sensor-id", config.sensor_id, "--wait", "30"},
                        dir / "status-table");
  EXPECT_EQ(table.code, 0) << table.out << table.err;
  EXPECT_NE(table.out.find("SENSOR"), std::string::npos) << table.out;
  const std::size_t row = table.out.find("\n" + config.sensor_id + " ");
  ASSERT_NE(row, std::string::npos) << table.out;
  const std::string line = table.out.substr(row + 1, table.out.find('\n', row + 1) - row - 1);
  EXPECT_NE(line.find("healthy"), std::string::npos) << line;
  EXPECT_NE(line.find("streaming"), std::string::npos) << line;
  EXPECT_NE(line.find("configured-physical"), std::string::npos) << line;
  EXPECT_NE(line.find(daemon_version), std::string::npos) << line;

  // Health is published every 0.5 s: older than 1 ms is stale, the sensor degraded, exit 1.
  const Ran stale = run({STARTRACK_BIN, "status", "--sensor-id", config.sensor_id, "--wait", "30",
                         "--max-age", "0.001"},
                        dir / "status-stale");
  EXPECT_EQ(stale.code, 1) << stale.out << stale.err;
  EXPECT_NE(stale.out.find("degraded"), std::string::npos) << stale.out;
  EXPECT_NE(stale.out.find("s old (--max-age 0.0 s)"), std::string::npos) << stale.out;

  const Ran none =
      run({STARTRACK_BIN, "status", "--sensor-id", "it-ops-nobody", "--wait", "1.5"}, dir / "none");
  EXPECT_EQ(none.code, 4) << none.out << none.err;
  EXPECT_NE(none.err.find("no sensor 'it-ops-nobody' seen"), std::string::npos) << none.err;

  const Ran bad = run({STARTRACK_BIN, "status", "--wait", "-1"}, dir / "bad");
  EXPECT_EQ(bad.code, 2) << bad.err;

  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(10s).value_or(-1), 0) << daemon.stderr_text();
}

// The 10 deg sensor (config/sensors/wide-10deg.yaml) as a stored calibration: `truth` the
// simulator's true lens and mounting (DaemonConfig's default model_params), else nominal.
std::string write_calibration(const std::filesystem::path& dir, const std::string& created_utc,
                              bool truth) {
  calib::CalibrationRecord r;
  r.created_utc = created_utc;
  r.software_version = "test";
  r.mode = "leading";
  const calib::NominalGeometry geometry{1024, 1024, 512.0 / std::tan(deg_to_rad(5.0))};
  const calib::SensorModel nominal =
      calib::SensorModel::nominal(calib::SensorModelType::kPhysical, geometry);
  std::vector<double> p(nominal.params().begin(), nominal.params().end());
  if (truth) {
    // fx fy cx cy k1 k2 k3 p1 p2 rx ry rz
    p[4] = -0.05;
    p[7] = 1.0e-5;
    p[9] = arcsec_to_rad(60.0);
    p[10] = arcsec_to_rad(30.0);
    p[11] = arcsec_to_rad(-90.0);
  }
  r.model = calib::SensorModel(calib::SensorModelType::kPhysical, geometry, p, "test");
  const int n = calib::num_params(r.model.type());
  r.param_free.assign(static_cast<std::size_t>(n), false);
  r.covariance = Eigen::MatrixXd::Zero(n, n);
  r.provenance = {{"source", "operations test"}, {"requester", truth ? "truth" : "nominal"}};
  calib::finalize_record(r);
  calib::write_calibration_file(r, dir / (r.id + ".json"));
  return r.id;
}

std::string current_link(const std::filesystem::path& calibrations) {
  return std::filesystem::read_symlink(calibrations / "current.json").string();
}

TEST(Operations, CalibrationListShowAndRollbackOverDds) {
  const auto dir = scratch_dir("rollback");
  const auto calibrations = dir / "calibrations";
  std::filesystem::create_directories(calibrations);
  const std::string good = write_calibration(calibrations, "2026-12-01T10:00:00.000Z", true);
  const std::string wrong = write_calibration(calibrations, "2026-12-02T10:00:00.000Z", false);
  std::filesystem::create_symlink(wrong + ".json", calibrations / "current.json");
  std::ofstream(calibrations / "current.history") << good << ".json\n" << wrong << ".json\n";

  JournalRecorder journal(dir / "journal.sock");
  DaemonConfig config;
  config.sensor_id = "it-ops-rollback";
  config.profile = "leading";  // leveled, north-aligned: the held-out check sees the mounting
  config.frame_rate_hz = 2.0;
  // The held-out RMS of a per-star check in leading mode is the centroid noise itself (about
  // 0.1 px of 35"/px per axis: 4-5" total), so the bound is set above it; the nominal model's
  // 67" mounting tilt is far beyond.
  config.extra =
      "log_target: journal\n"
      "calibration: {accept_max_rms_out_of_sample_arcsec: 12.0}\n";
  const auto config_file = write_config(dir, config);
  auto env = loopback_env();
  env["STARTRACK_JOURNAL_SOCKET"] = journal.path().string();
  Subscriber subscriber(config.sensor_id);
  ChildProcess daemon(daemon_argv(config_file), env, dir / "startrackd");
  ASSERT_TRUE(subscriber.wait_until(
      [&](const auto& r) {
        return std::count_if(r.attitudes.begin(), r.attitudes.end(), [&](const auto& a) {
                 return dds::to_string(a.calibration_id) == wrong;
               }) >= 4;
      },
      90s))
      << daemon.stderr_text();

  // list / show, read from the state directory.
  const Ran list =
      run({STARTRACK_BIN, "calibration", "list", "--state-dir", dir.string()}, dir / "list", 30);
  ASSERT_EQ(list.code, 0) << list.err;
  const std::size_t good_at = list.out.find("  " + good + " ");
  const std::size_t wrong_at = list.out.find("* " + wrong + " ");
  EXPECT_NE(good_at, std::string::npos) << list.out;
  EXPECT_NE(wrong_at, std::string::npos) << "the current one is marked: " << list.out;
  EXPECT_LT(good_at, wrong_at) << "oldest first: " << list.out;
  EXPECT_NE(list.out.find("operations test (truth)"), std::string::npos) << list.out;
  const Ran list_json =
      run({STARTRACK_BIN, "calibration", "list", "--json", "--state-dir", dir.string()}, dir / "lj",
          30);
  ASSERT_EQ(list_json.code, 0) << list_json.err;
  const nlohmann::json lj = nlohmann::json::parse(list_json.out);
  EXPECT_EQ(lj.at("current"), wrong + ".json");
  ASSERT_EQ(lj.at("calibrations").size(), 2u);
  EXPECT_EQ(lj.at("calibrations")[0].at("id"), good);
  EXPECT_EQ(lj.at("calibrations")[1].at("current"), true);
  const Ran show = run({STARTRACK_BIN, "calibration", "show", good, "--state-dir", dir.string()},
                       dir / "show", 30);
  ASSERT_EQ(show.code, 0) << show.err;
  EXPECT_NE(show.out.find("calibration " + good + "\n"), std::string::npos) << show.out;
  EXPECT_NE(show.out.find("k1             -0.05"), std::string::npos) << show.out;
  EXPECT_NE(show.out.find("made current      1 time(s)"), std::string::npos) << show.out;
  const Ran show_unknown = run(
      {STARTRACK_BIN, "calibration", "show", "cal-0000000000000000", "--state-dir", dir.string()},
      dir / "show-unknown", 30);
  EXPECT_EQ(show_unknown.code, 2);
  EXPECT_NE(show_unknown.err.find("calibration 'cal-0000000000000000' is not in"),
            std::string::npos)
      << show_unknown.err;

  // An id the daemon does not keep: refused by name, nothing changes.
  const Ran unknown =
      run({STARTRACK_BIN, "calibration", "rollback", "cal-0000000000000000", "--sensor-id",
           config.sensor_id, "--frames", "8", "--timeout", "60", "--requester", "ops-test"},
          dir / "rollback-unknown");
  EXPECT_EQ(unknown.code, 4) << unknown.out << unknown.err;
  EXPECT_NE(unknown.out.find("rollback: no calibration 'cal-0000000000000000' in"),
            std::string::npos)
      << unknown.out;
  EXPECT_EQ(current_link(calibrations), wrong + ".json");

  // Back to the good one: validated on 12 fresh frames, applied, reported.
  const auto t0 = std::chrono::steady_clock::now();
  const Ran back =
      run({STARTRACK_BIN, "calibration", "rollback", good, "--sensor-id", config.sensor_id,
           "--frames", "12", "--timeout", "150", "--requester", "ops-test", "--json"},
          dir / "rollback-good", 180);
  const double rollback_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(back.code, 0) << back.out << back.err << daemon.stderr_text();
  const std::string final_line = back.out.substr(back.out.rfind("\n{") + 1);
  const nlohmann::json final_status = nlohmann::json::parse(final_line);
  EXPECT_EQ(final_status.at("state"), "applied");
  EXPECT_EQ(final_status.at("calibration_id_in_use"), good);
  EXPECT_EQ(final_status.at("calibration_id_new"), good);
  const double rms_good = final_status.at("rms_out_of_sample_arcsec").get<double>();
  const double rms_wrong = final_status.at("rms_before_arcsec").get<double>();
  std::printf("rollback to %s in %.1f s: held-out RMS %.2f\" (the wrong model in use %.2f\")\n",
              good.c_str(), rollback_s, rms_good, rms_wrong);
  // The true model sits at the centroid noise (~0.1 px of 35"/px per axis); the nominal one
  // carries the 67" mounting tilt and the k1 distortion.
  EXPECT_LT(rms_good, 12.0);
  EXPECT_GT(rms_wrong, 30.0);
  EXPECT_EQ(current_link(calibrations), good + ".json");
  EXPECT_NE(read_text(calibrations / "current.history")
                .find(good + ".json\n" + wrong + ".json\n" + good + ".json\n"),
            std::string::npos);

  // The attitudes follow: with A, at the noise floor.
  const std::size_t n_before = subscriber.attitude_count();
  ASSERT_TRUE(subscriber.wait_until(
      [&](const auto& r) { return r.attitudes.size() >= n_before + 6; }, 60s));
  const auto received = subscriber.snapshot();
  const auto truth = read_truth(dir / "truth.jsonl");
  std::vector<double> error_wrong, error_good;
  for (const auto& a : received.attitudes) {
    if (a.status != startrack_ATTITUDE_VALID && a.status != startrack_ATTITUDE_DEGRADED) continue;
    const auto t = truth.find(a.frame_time.utc_posix_ns);
    ASSERT_NE(t, truth.end());
    const std::string id = dds::to_string(a.calibration_id);
    (id == good ? error_good : error_wrong).push_back(cross_boresight_error_arcsec(a, t->second));
  }
  ASSERT_GE(error_good.size(), 4u);
  ASSERT_GE(error_wrong.size(), 4u);
  std::sort(error_good.begin(), error_good.end());
  std::sort(error_wrong.begin(), error_wrong.end());
  const double median_good = error_good[error_good.size() / 2];
  const double median_wrong = error_wrong[error_wrong.size() / 2];
  std::printf("cross-boresight error vs truth: median %.2f\" with %s, %.2f\" with %s\n",
              median_wrong, wrong.c_str(), median_good, good.c_str());
  EXPECT_GT(median_wrong, 30.0);
  EXPECT_LT(median_good, 3.0);

  // Back to the wrong one: it exists and reads back, but fails the refit's acceptance.
  const Ran worse =
      run({STARTRACK_BIN, "calibration", "rollback", wrong, "--sensor-id", config.sensor_id,
           "--frames", "8", "--timeout", "150", "--requester", "ops-test"},
          dir / "rollback-wrong", 180);
  EXPECT_EQ(worse.code, 4) << worse.out << worse.err;
  EXPECT_NE(worse.out.find("rollback validation: held-out RMS"), std::string::npos) << worse.out;
  EXPECT_EQ(current_link(calibrations), good + ".json");

  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(10s).value_or(-1), 0) << daemon.stderr_text();

  // The journal got each message once, with its priority and the sensor id; stderr none.
  const std::vector<JournalEntry> entries = journal.entries();
  ASSERT_FALSE(entries.empty());
  bool ready = false, refused = false;
  for (const JournalEntry& e : entries) {
    EXPECT_EQ(e.field("SYSLOG_IDENTIFIER"), "startrackd");
    EXPECT_EQ(e.field("SENSOR_ID"), config.sensor_id) << e.field("MESSAGE");
    const std::string m = e.field("MESSAGE");
    if (m.rfind("startrackd ready", 0) == 0) {
      ready = true;
      EXPECT_EQ(e.field("PRIORITY"), "6");
    }
    if (m.find("rollback: no calibration 'cal-0000000000000000'") != std::string::npos) {
      EXPECT_FALSE(refused) << "sent twice: " << m;
      refused = true;
      EXPECT_EQ(e.field("PRIORITY"), "4") << m;  // journalctl -p warning shows it
    }
  }
  EXPECT_TRUE(ready);
  EXPECT_TRUE(refused);
  const std::string err = daemon.stderr_text();
  EXPECT_EQ(err.find("startrackd ready"), std::string::npos) << err;
  EXPECT_EQ(err.find("cal-0000000000000000"), std::string::npos) << err;
}

TEST(Operations, UnderSystemdAConfigurationErrorGoesToTheJournalOnceAsAnError) {
  const auto dir = scratch_dir("journal-error");
  JournalStandIn journal(dir / "journal.sock");
  std::ofstream(dir / "bad.yaml") << "sensor_id: it-ops-bad\nlog_level: loud\n";
  auto env = loopback_env();
  env["STARTRACK_JOURNAL_SOCKET"] = journal.path().string();
  env["INVOCATION_ID"] = "0123456789abcdef0123456789abcdef";  // as systemd sets it
  ChildProcess p({STARTRACKD_BIN, "--check-config", "-c", (dir / "bad.yaml").string()}, env,
                 dir / "check");
  EXPECT_EQ(p.wait(30s).value_or(-1), 2);
  const std::vector<JournalEntry> entries = journal.drain();
  ASSERT_EQ(entries.size(), 1u);
  EXPECT_EQ(entries[0].field("PRIORITY"), "3");  // LOG_ERR
  EXPECT_NE(entries[0].field("MESSAGE").find("log_level"), std::string::npos)
      << entries[0].field("MESSAGE");
  EXPECT_EQ(p.stderr_text(), "") << "the error went to the journal only";
}

}  // namespace
}  // namespace startrack::testing
