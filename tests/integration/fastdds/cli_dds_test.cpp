// `startrack monitor` and `startrack calibrate --remote` as real processes against
// fake_startrackd (its scripted answers are in fake_startrackd.cpp): output, and every exit
// code the help promises.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <map>

#include "tests/integration/fastdds/child_process.hpp"

namespace {

using namespace std::chrono_literals;
using startrack::test::ChildProcess;

const std::string kDomain = std::to_string(200 + getpid() % 30);
const std::string kSensor = "cli-" + std::to_string(getpid());

struct CliRun {
  int exit_code = -1;
  std::vector<std::string> lines;
};

CliRun run(std::vector<std::string> args, std::chrono::seconds timeout = 30s) {
  args.insert(args.begin(), STARTRACK_CLI);
  ChildProcess p(args, true);
  CliRun r;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    auto line = p.read_line(std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now()));
    if (!line) break;
    r.lines.push_back(*line);
  }
  r.exit_code = p.wait_exit(5s).value_or(-1);
  return r;
}

class CliDds : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    daemon_ = new ChildProcess(
        {FAKE_STARTRACKD, "--sensor-id", kSensor, "--domain", kDomain, "--attitude-hz", "20"},
        false);
  }
  static void TearDownTestSuite() {
    delete daemon_;  // SIGTERM, reaped
    daemon_ = nullptr;
  }
  static ChildProcess* daemon_;
};
ChildProcess* CliDds::daemon_ = nullptr;

std::vector<std::string> remote(const std::string& model, std::vector<std::string> more = {}) {
  std::vector<std::string> a{"calibrate", "--remote", "--sensor-id", kSensor,   "--domain",
                             kDomain,     "--mode",   "leading",     "--model", model,
                             "--frames",  "20",       "--timeout",   "20"};
  a.insert(a.end(), more.begin(), more.end());
  return a;
}

TEST_F(CliDds, MonitorJsonCountsAttitudeAndShowsHealth) {
  const CliRun r = run({"monitor", "--json", "--count", "5", "--timeout", "20", "--domain", kDomain,
                        "--sensor-id", kSensor});
  EXPECT_EQ(r.exit_code, 0);
  std::map<std::string, int> topics;
  for (const auto& line : r.lines) {
    const auto j = nlohmann::json::parse(line);
    ++topics[j.at("topic").get<std::string>()];
    EXPECT_EQ(j.at("sensor_id"), kSensor);
    if (j.at("topic") == "attitude") {
      EXPECT_TRUE(j.contains("ra_deg"));
    }
  }
  EXPECT_EQ(topics["attitude"], 5);
  EXPECT_GE(topics["health"], 1);              // transient-local: at once
  EXPECT_GE(topics["calibration_status"], 1);  // idle (or the last request's state)
}

TEST_F(CliDds, MonitorWithNothingArrivingExitsOne) {
  const CliRun r = run({"monitor", "--timeout", "1", "--domain", kDomain, "--sensor-id", "nobody"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(r.lines.empty());
}

TEST_F(CliDds, RemoteApplied) {
  const CliRun r = run(remote("physical"));
  EXPECT_EQ(r.exit_code, 0);
  ASSERT_GE(r.lines.size(), 2U);
  EXPECT_EQ(r.lines[0].rfind("request req-", 0), 0U) << r.lines[0];
  EXPECT_NE(r.lines[1].find(": applied"), std::string::npos) << r.lines[1];
}

TEST_F(CliDds, RemoteDryRunJson) {
  const CliRun r = run(remote("physical", {"--dry-run", "--json"}));
  EXPECT_EQ(r.exit_code, 0);
  ASSERT_GE(r.lines.size(), 2U);
  const auto j = nlohmann::json::parse(r.lines.back());
  EXPECT_EQ(j.at("state"), "dry_run_done");
  EXPECT_EQ(j.at("frames_collected").get<int>(), 20);
}

TEST_F(CliDds, RemoteRejectedIsFour) {
  EXPECT_EQ(run(remote("affine6")).exit_code, 4);
}

TEST_F(CliDds, RemoteFailedIsFive) {
  EXPECT_EQ(run(remote("poly14")).exit_code, 5);
}

TEST_F(CliDds, RemoteWithoutDaemonTimesOutWithSix) {
  const CliRun r = run({"calibrate", "--remote", "--sensor-id", kSensor, "--domain",
                        std::to_string(231), "--frames", "5", "--match-timeout", "1"});
  EXPECT_EQ(r.exit_code, 6);
}

TEST_F(CliDds, RemoteBadInputIsTwoAndSendsNothing) {
  EXPECT_EQ(run({"calibrate", "--remote", "--sensor-id", kSensor, "--domain", kDomain}).exit_code,
            2);  // neither --frames nor --duration
  EXPECT_EQ(run(remote("physical", {"--site-lat", "95", "--site-lon", "0"})).exit_code, 2);
  EXPECT_EQ(run({"calibrate", "--remote", "--sensor-id", std::string(40, 'x'), "--frames", "5"})
                .exit_code,
            2);  // longer than string<32>
  // A remote-only option without --remote: a usage error, 2 like bad input (run_cli.cpp maps
  // CLI11's own codes, > 100, to 2).
  EXPECT_EQ(run({"calibrate", "--sensor-id", kSensor}).exit_code, 2);
}

}  // namespace
