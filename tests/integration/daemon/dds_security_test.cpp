// DDS Security end to end (issue 14 item 1): startrackd on the sim source with its own
// identity, the files made by deploy/security/make-security.sh (governance: data and
// submessages encrypted), everything on loopback.
//   (a) identities whose permissions do not grant CalibrationRequest (monitor, navigation)
//       are refused at writer creation; an intruder with a valid certificate but permissions
//       signed by a CA the daemon does not trust never matches it; its request written anyway
//       is never answered, and the daemon's calibration state is unchanged;
//   (b) a participant with a tampered permissions file never matches;
//   (c) a participant with an expired certificate never matches;
//   (d) `startrack calibrate --remote --security <engineer>` is applied;
//   (e) a capture on lo (tcpdump) while attitude flows holds no copy of the sensor id, while
//       the same capture of an unsecured daemon of the same sensor id does.
// The identities are named independently of the sensor id (startrackd-lab1, engineer, ...): the
// id then appears on the wire only inside topic data, which is what (e) looks for.
#include <signal.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <regex>
#include <set>

#include "adapters/config/dds_security_yaml.hpp"
#include "adapters/dds/bounded_string.hpp"
#include "core/common/input_error.hpp"
#include "tests/integration/daemon/daemon_test_support.hpp"

namespace startrack::testing {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr const char* kSensor = "it-dds-sec";
constexpr int kExitBadInput = 2;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string make_security_script() {
  return std::string(STARTRACK_SOURCE_DIR) + "/deploy/security/make-security.sh";
}

// Runs make-security.sh with `args`; "" on success, else what went wrong.
std::string run_script(const std::vector<std::string>& args, const std::filesystem::path& log) {
  std::vector<std::string> argv{"/bin/bash", make_security_script()};
  argv.insert(argv.end(), args.begin(), args.end());
  ChildProcess script(argv, {}, log);
  const auto code = script.wait(180s);
  if (code == 0) return "";
  return "make-security.sh " + args.front() + " exited " +
         (code ? std::to_string(*code) : std::string("(timeout)")) + ": " + script.stderr_text();
}

std::set<std::string> files_in(const std::filesystem::path& dir) {
  std::set<std::string> names;
  std::error_code error;
  for (const auto& e : std::filesystem::directory_iterator(dir, error)) {
    names.insert(e.path().filename().string());
  }
  return names;
}

std::string read_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A classic pcap file (tcpdump -w): the packets, and how many contain `needle`.
struct Capture {
  int packets = 0;
  int packets_with_needle = 0;
  std::size_t bytes = 0;
};
Capture read_pcap(const std::filesystem::path& file, const std::string& needle) {
  const std::string data = read_file(file);
  Capture c;
  std::size_t at = 24;  // global header
  while (at + 16 <= data.size()) {
    std::uint32_t included = 0;
    std::memcpy(&included, data.data() + at + 8, 4);  // host byte order (written here)
    at += 16;
    if (at + included > data.size()) break;
    const std::string_view packet(data.data() + at, included);
    ++c.packets;
    c.bytes += included;
    if (packet.find(needle) != std::string_view::npos) ++c.packets_with_needle;
    at += included;
  }
  return c;
}

// tcpdump on lo, UDP, written to `file` packet by packet. Fails the test (not a skip) when
// the capture cannot be opened: the contrast below proves nothing without it.
class LoopbackCapture {
 public:
  explicit LoopbackCapture(const std::filesystem::path& file) : file_(file) {}
  // "" when listening; else why not.
  std::string start() {
    if (std::string(TCPDUMP_BIN).empty()) {
      return "tcpdump was not found at configure time (apt-get install tcpdump; "
             "scripts/debian-packages.txt): the wire capture cannot be made";
    }
    process_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{TCPDUMP_BIN, "-i", "lo", "-n", "--immediate-mode", "-U", "-B",
                                 "32768", "-Z", "root", "-w", file_.string(), "udp"},
        std::map<std::string, std::string>{}, file_.string() + ".tcpdump");
    const auto deadline = Clock::now() + 20s;
    while (Clock::now() < deadline) {
      if (process_->stderr_text().find("listening on lo") != std::string::npos) return "";
      if (!process_->running()) break;
      std::this_thread::sleep_for(20ms);
    }
    return "tcpdump could not open a capture on lo (root and CAP_NET_RAW needed): " +
           process_->stderr_text();
  }
  std::string stop() {
    process_->signal(SIGINT);
    const auto code = process_->wait(20s);
    return process_->stderr_text() + (code == 0 ? "" : " (tcpdump did not end cleanly)");
  }

 private:
  std::filesystem::path file_;
  std::unique_ptr<ChildProcess> process_;
};

dds::SecurityFiles identity(const std::filesystem::path& pki, const std::string& name) {
  return config::load_security_file(pki / "identities" / name / "security.yaml");
}

std::vector<std::string> remote_argv(const std::filesystem::path& security_yaml,
                                     std::vector<std::string> extra) {
  std::vector<std::string> argv{
      STARTRACK_BIN, "calibrate", "--remote",   "--sensor-id",         kSensor, "--mode", "leading",
      "--model",     "physical",  "--security", security_yaml.string()};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

class DdsSecurity : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = scratch_dir("ddssec");
    pki_ = dir_ / "pki";
    const auto t0 = Clock::now();
    for (const std::vector<std::string>& args :
         {std::vector<std::string>{"all", pki_.string(), "--sensor", "lab1", "--protection",
                                   "encrypt"},
          {"identity", pki_.string(), "intruder", "--role", "engineer", "--rogue"},
          {"identity", pki_.string(), "expired", "--role", "engineer", "--startdate",
           "20200101000000Z", "--enddate", "20200201000000Z"},
          {"tamper", pki_.string(), "monitor"}}) {
      setup_error_ = run_script(args, dir_ / ("script-" + args.front()));
      if (!setup_error_.empty()) return;
    }
    std::printf("make-security.sh: CAs, governance, 6 identities in %.1f s\n", seconds_since(t0));
    // The tampered permissions as a security file of its own (for `startrack monitor`).
    std::ofstream(pki_ / "identities" / "monitor" / "security-tampered.yaml")
        << "identity_ca: ../../ca/identity_ca.pem\nidentity_certificate: cert.pem\n"
        << "private_key: key.pem\npermissions_ca: ../../ca/permissions_ca.pem\n"
        << "governance: ../../governance.p7s\npermissions: permissions-tampered.p7s\n";

    DaemonConfig config;
    config.sensor_id = kSensor;
    config.profile = "leading";  // for the leading calibration of (d)
    config.frame_rate_hz = 2.0;
    config.model_params = "{}";  // the nominal model: (d)'s refit is accepted
    config.extra = "dds:\n  security_file: " +
                   (pki_ / "identities" / "startrackd-lab1" / "security.yaml").string() + "\n";
    const auto config_file = write_config(dir_, config);
    subscriber_ = std::make_unique<Subscriber>(kSensor, identity(pki_, "monitor"));
    const auto t_start = Clock::now();
    daemon_ = std::make_unique<ChildProcess>(daemon_argv(config_file), loopback_env(),
                                             dir_ / "startrackd");
    if (!subscriber_->wait_until([](const auto& r) { return r.attitudes.size() >= 4; }, 90s)) {
      setup_error_ = "no attitude through the secured subscriber: " + daemon_->stderr_text();
      return;
    }
    std::printf("secured daemon: first 4 attitudes at the secured monitor %.1f s after start\n",
                seconds_since(t_start));
  }
  static void TearDownTestSuite() {
    if (daemon_) {
      daemon_->signal(SIGTERM);
      daemon_->wait(10s);
    }
    subscriber_.reset();
    daemon_.reset();
  }
  void SetUp() override { ASSERT_TRUE(setup_error_.empty()) << setup_error_; }

  static std::string in_use_now() {
    const auto r = subscriber_->snapshot();
    return r.statuses.empty() ? "" : dds::to_string(r.statuses.back().calibration_id_in_use);
  }
  static bool has_status_of(const Subscriber::Received& r, const std::string& request_id) {
    for (const auto& s : r.statuses) {
      if (dds::to_string(s.request_id) == request_id) return true;
    }
    return false;
  }

  static inline std::filesystem::path dir_, pki_;
  static inline std::string setup_error_;
  static inline std::unique_ptr<Subscriber> subscriber_;  // the monitor identity
  static inline std::unique_ptr<ChildProcess> daemon_;
};

// One identity's participant in a process of its own (dds_security_probe.cpp says why).
struct Probe {
  int code = -1;  // 0 matched, 1 not matched, 2 refused, 3 other; -1 did not end
  std::optional<double> matched_s;
  std::string out, err;
};
Probe probe(const std::vector<std::string>& args, const std::filesystem::path& log) {
  std::vector<std::string> argv{DDS_SECURITY_PROBE};
  argv.insert(argv.end(), args.begin(), args.end());
  ChildProcess p(argv, loopback_env(), log);
  Probe r;
  r.code = p.wait(180s).value_or(-1);
  r.out = p.stdout_text();
  r.err = p.stderr_text();
  std::smatch m;
  static const std::regex matched("matched in ([0-9.]+) s");
  if (std::regex_search(r.out, m, matched) && r.out.find("not matched") == std::string::npos) {
    r.matched_s = std::stod(m[1]);
  }
  return r;
}

std::string security_yaml(const std::filesystem::path& pki, const std::string& name) {
  return (pki / "identities" / name / "security.yaml").string();
}

TEST_F(DdsSecurity, UnpermittedIdentitiesCalibrationRequestNeverReachesTheDaemon) {
  ASSERT_TRUE(subscriber_->wait_until([](const auto& r) { return !r.statuses.empty(); }, 30s))
      << "no CalibrationStatus from the secured daemon";
  const std::string in_use_before = in_use_now();
  const std::set<std::string> calibrations_before = files_in(dir_ / "calibrations");

  // The reference: a permitted identity's writer matches the daemon, in this long.
  const Probe permitted = probe({"--security", security_yaml(pki_, "engineer"), "--endpoint",
                                 "request-writer", "--wait", "60"},
                                dir_ / "probe-engineer");
  ASSERT_TRUE(permitted.matched_s.has_value())
      << "the engineer's writer never matched the daemon: " << permitted.out << permitted.err;
  std::printf(
      "secure discovery: engineer's CalibrationRequest writer matched %.2f s after "
      "its participant was created\n",
      *permitted.matched_s);

  // Identities without the grant: refused at writer creation, exit 2, the file named.
  for (const char* name : {"monitor", "navigation"}) {
    const auto yaml = pki_ / "identities" / name / "security.yaml";
    ChildProcess remote(remote_argv(yaml, {"--frames", "8", "--match-timeout", "20"}),
                        loopback_env(), dir_ / (std::string("remote-") + name));
    const auto code = remote.wait(60s);
    ASSERT_TRUE(code.has_value()) << name << ": calibrate --remote did not end";
    EXPECT_EQ(*code, kExitBadInput) << name << ": " << remote.stdout_text() << remote.stderr_text();
    const std::string err = remote.stderr_text();
    EXPECT_NE(err.find("not allowed by DDS Security"), std::string::npos) << name << ": " << err;
    EXPECT_NE(err.find((pki_ / "identities" / name / "permissions.p7s").string()),
              std::string::npos)
        << name << ": the message does not name the permissions file: " << err;
    EXPECT_EQ(remote.stdout_text().find("sent to"), std::string::npos) << name;
  }

  // The intruder: a valid certificate of the identity CA, permissions granting
  // CalibrationRequest but signed by a CA the daemon does not trust. Its participant starts;
  // the daemon refuses it: no match in 10x the permitted match time (at least 20 s); the
  // request it writes anyway goes to no one.
  const double window_s = std::max(20.0, 10.0 * *permitted.matched_s);
  const Probe intruder = probe(
      {"--security", security_yaml(pki_, "intruder"), "--endpoint", "request-writer", "--wait",
       std::to_string(window_s), "--write", "intruder-request-1", "--sensor-id", kSensor},
      dir_ / "probe-intruder");
  EXPECT_EQ(intruder.code, 1) << "expected: created, never matched: " << intruder.out
                              << intruder.err;
  EXPECT_NE(intruder.out.find("created in"), std::string::npos) << intruder.out << intruder.err;
  EXPECT_NE(intruder.out.find("wrote intruder-request-1"), std::string::npos) << intruder.out;
  // The daemon answers a request within a second (REJECTED or COLLECTING); nothing in 10 s.
  EXPECT_FALSE(subscriber_->wait_until(
      [](const auto& r) { return has_status_of(r, "intruder-request-1"); }, 10s))
      << "the daemon answered the intruder's request";
  EXPECT_EQ(in_use_now(), in_use_before);
  EXPECT_EQ(files_in(dir_ / "calibrations"), calibrations_before);
  EXPECT_EQ(daemon_->stderr_text().find("intruder-request-1"), std::string::npos)
      << "the daemon's log mentions the intruder's request";
}

TEST_F(DdsSecurity, TamperedPermissionsNeverMatch) {
  const std::string tampered =
      (pki_ / "identities" / "monitor" / "security-tampered.yaml").string();
  const Probe p = probe({"--security", tampered, "--endpoint", "attitude-reader", "--wait", "20"},
                        dir_ / "probe-tampered");
  EXPECT_NE(p.code, 0) << "a reader with tampered permissions matched the daemon's Attitude";
  EXPECT_EQ(p.code, 2) << "expected: refused at creation: " << p.out << p.err;
  std::printf("tampered permissions: exit %d: %s\n", p.code, p.err.c_str());

  // The same through `startrack monitor`: exit 2, the permissions file named.
  ChildProcess monitor(
      {STARTRACK_BIN, "monitor", "--sensor-id", kSensor, "--count", "1", "--timeout", "20",
       "--security", (pki_ / "identities" / "monitor" / "security-tampered.yaml").string()},
      loopback_env(), dir_ / "monitor-tampered");
  const auto code = monitor.wait(60s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, kExitBadInput) << monitor.stdout_text() << monitor.stderr_text();
  EXPECT_EQ(monitor.stdout_text().find(kSensor), std::string::npos) << monitor.stdout_text();
  EXPECT_NE(monitor.stderr_text().find("permissions-tampered.p7s"), std::string::npos)
      << monitor.stderr_text();
}

TEST_F(DdsSecurity, ExpiredCertificateNeverMatches) {
  // The engineer's grants, a certificate of January 2020.
  const Probe p = probe({"--security", security_yaml(pki_, "expired"), "--endpoint",
                         "request-writer", "--wait", "20"},
                        dir_ / "probe-expired");
  EXPECT_NE(p.code, 0) << "a writer with an expired certificate matched the daemon";
  EXPECT_EQ(p.code, 2) << "expected: refused at creation: " << p.out << p.err;
  std::printf("expired certificate: exit %d: %s\n", p.code, p.err.c_str());

  ChildProcess remote(
      remote_argv(pki_ / "identities" / "expired" / "security.yaml", {"--frames", "8"}),
      loopback_env(), dir_ / "remote-expired");
  const auto code = remote.wait(60s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, kExitBadInput) << remote.stdout_text() << remote.stderr_text();
  EXPECT_NE(remote.stderr_text().find((pki_ / "identities" / "expired" / "cert.pem").string()),
            std::string::npos)
      << remote.stderr_text();
}

TEST_F(DdsSecurity, PermittedEngineerRequestIsApplied) {
  const std::string in_use_before = in_use_now();
  const auto t0 = Clock::now();
  ChildProcess remote(remote_argv(pki_ / "identities" / "engineer" / "security.yaml",
                                  {"--frames", "16", "--requester", "dds-security-test",
                                   "--timeout", "200", "--match-timeout", "60"}),
                      loopback_env(), dir_ / "remote-engineer");
  const std::regex sent("request (\\S+) sent to");
  std::string request_id;
  double sent_s = 0.0;
  while (request_id.empty() && seconds_since(t0) < 90.0 && remote.running()) {
    std::smatch m;
    const std::string out = remote.stdout_text();
    if (std::regex_search(out, m, sent)) {
      request_id = m[1];
      sent_s = seconds_since(t0);
    }
    std::this_thread::sleep_for(20ms);
  }
  const auto code = remote.wait(240s);
  ASSERT_TRUE(code.has_value()) << "calibrate --remote did not finish";
  ASSERT_EQ(*code, 0) << remote.stdout_text() << remote.stderr_text() << daemon_->stderr_text();
  std::printf("calibrate --remote (engineer): request sent %.2f s after start, applied at %.1f s\n",
              sent_s, seconds_since(t0));
  if (request_id.empty()) {
    std::smatch m;
    const std::string out = remote.stdout_text();
    ASSERT_TRUE(std::regex_search(out, m, sent)) << out;
    request_id = m[1];
  }
  ASSERT_TRUE(subscriber_->wait_until(
      [&](const auto& r) {
        for (const auto& s : r.statuses) {
          if (dds::to_string(s.request_id) == request_id &&
              s.state == startrack_CALIBRATION_APPLIED)
            return true;
        }
        return false;
      },
      30s))
      << "the monitor did not see request " << request_id << " APPLIED";
  const std::string in_use_after = in_use_now();
  EXPECT_NE(in_use_after, in_use_before);
  EXPECT_TRUE(std::filesystem::exists(dir_ / "calibrations" / (in_use_after + ".json")))
      << in_use_after;
  EXPECT_NE(daemon_->stderr_text().find("dds-security-test"), std::string::npos);
}

// `startrackd --check-config`: the secured configuration passes and says so; an identity
// whose key is readable by every user is refused, the key and the file named, exit 2; an
// unsecured one passes with the warning.
TEST_F(DdsSecurity, CheckConfigChecksTheIdentityFiles) {
  const auto check = [&](const std::string& security_file, const std::string& name) {
    DaemonConfig config;
    config.sensor_id = kSensor;
    const auto d = dir_ / ("check-" + name);
    std::filesystem::create_directories(d);
    if (!security_file.empty()) config.extra = "dds:\n  security_file: " + security_file + "\n";
    std::vector<std::string> argv = daemon_argv(write_config(d, config));
    argv.push_back("--check-config");
    ChildProcess p(argv, loopback_env(), d / "check");
    const int code = p.wait(60s).value_or(-1);
    return std::make_pair(code, p.stdout_text() + p.stderr_text());
  };
  const auto ok = check(security_yaml(pki_, "startrackd-lab1"), "ok");
  EXPECT_EQ(ok.first, 0) << ok.second;
  EXPECT_NE(ok.second.find("DDS Security on"), std::string::npos) << ok.second;

  // The daemon's identity copied, its key made world-readable (the copy's security.yaml
  // names the same CA files: ../../ca).
  const auto loose = pki_ / "identities" / "loose";
  std::filesystem::copy(pki_ / "identities" / "startrackd-lab1", loose);
  std::filesystem::permissions(loose / "key.pem", std::filesystem::perms::others_read,
                               std::filesystem::perm_options::add);
  const auto bad = check((loose / "security.yaml").string(), "loose");
  EXPECT_EQ(bad.first, kExitBadInput) << bad.second;
  EXPECT_NE(bad.second.find("private_key " + (loose / "key.pem").string()), std::string::npos)
      << bad.second;
  EXPECT_NE(bad.second.find("readable by every user"), std::string::npos) << bad.second;

  const auto plain = check("", "plain");
  EXPECT_EQ(plain.first, 0) << plain.second;
  EXPECT_NE(plain.second.find("DDS Security OFF: UNSECURED"), std::string::npos) << plain.second;
}

// Captures lo until `done()` holds (at most 90 s).
template <typename Done>
Capture capture_until(const std::filesystem::path& file, Done done, std::string& error) {
  LoopbackCapture capture(file);
  error = capture.start();
  if (!error.empty()) return {};
  const auto deadline = Clock::now() + 90s;
  while (!done() && Clock::now() < deadline) std::this_thread::sleep_for(20ms);
  if (!done()) error = "the traffic to capture did not happen within 90 s";
  const std::string tcpdump = capture.stop();
  std::printf("tcpdump: %s\n", tcpdump.c_str());
  return read_pcap(file, kSensor);
}

TEST_F(DdsSecurity, AttitudeOnTheWireIsNotPlaintext) {
  std::string error;
  const std::size_t n0 = subscriber_->attitude_count();
  const Capture secured = capture_until(
      dir_ / "secured.pcap", [&] { return subscriber_->attitude_count() >= n0 + 8; }, error);
  ASSERT_TRUE(error.empty()) << error;
  std::printf("secured capture: %d UDP packets (%zu bytes), %d contain \"%s\"\n", secured.packets,
              secured.bytes, secured.packets_with_needle, kSensor);
  EXPECT_GE(secured.packets, 8) << "the capture saw less than the 8 attitude samples";
  EXPECT_EQ(secured.packets_with_needle, 0) << "the sensor id is in the clear on the wire";
  EXPECT_NE(daemon_->stderr_text().find("DDS Security on"), std::string::npos);

  // The contrast: an unsecured daemon of the same sensor id, the same capture.
  const auto plain_dir = dir_ / "unsecured";
  std::filesystem::create_directories(plain_dir);
  DaemonConfig config;
  config.sensor_id = kSensor;
  config.frame_rate_hz = 2.0;
  ChildProcess plain(daemon_argv(write_config(plain_dir, config)), loopback_env(),
                     plain_dir / "startrackd");
  // The same measure of discovery, unsecured (the secured participants do not see it).
  const Probe plain_probe = probe({"--unsecured", "--endpoint", "request-writer", "--wait", "90"},
                                  dir_ / "probe-unsecured");
  ASSERT_TRUE(plain_probe.matched_s.has_value()) << plain_probe.out << plain.stderr_text();
  std::printf("unsecured discovery: CalibrationRequest writer matched %.2f s after creation\n",
              *plain_probe.matched_s);
  // An unsecured monitor in a process of its own (a secured participant lives in this one).
  ChildProcess monitor(
      {STARTRACK_BIN, "monitor", "--sensor-id", kSensor, "--count", "8", "--timeout", "80"},
      loopback_env(), plain_dir / "monitor");
  const Capture unsecured = capture_until(
      dir_ / "unsecured.pcap", [&] { return !monitor.running(); }, error);
  ASSERT_TRUE(error.empty()) << error;
  EXPECT_EQ(monitor.wait(10s).value_or(-1), 0) << monitor.stderr_text();
  std::printf("unsecured capture: %d UDP packets (%zu bytes), %d contain \"%s\"\n",
              unsecured.packets, unsecured.bytes, unsecured.packets_with_needle, kSensor);
  EXPECT_GE(unsecured.packets_with_needle, 8) << "the capture does not see plain attitude";
  // The unsecured daemon says so, loudly.
  const std::string log = plain.stderr_text();
  EXPECT_NE(log.find("DDS Security OFF: UNSECURED"), std::string::npos) << log;
  plain.signal(SIGTERM);
  EXPECT_EQ(plain.wait(10s).value_or(-1), 0) << plain.stderr_text();
}

}  // namespace
}  // namespace startrack::testing
