// `startrackd --check-config` refuses what a start would trip over, and says what the thing
// is: a state directory that cannot be written, a catalog or database path that does not
// exist or is a directory, an integer out of range (the range in the message). Exit 2 each.
#include <string>

#include "tests/integration/daemon/daemon_test_support.hpp"

namespace startrack::testing {
namespace {

using namespace std::chrono_literals;

struct CheckResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

// The test configuration (write_config) with its top-level line `key: ...` replaced by
// `key: value`.
CheckResult check_with(const std::string& name, const std::string& key, const std::string& value) {
  const auto dir = scratch_dir("check-" + name);
  const auto config_file = write_config(dir, DaemonConfig{});
  std::string text;
  {
    std::ifstream in(config_file);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::size_t at = text.find("\n" + key + ": ");
  if (at == std::string::npos) throw std::runtime_error("no top-level " + key + " in the config");
  const std::size_t end = text.find('\n', at + 1);
  text.replace(at + 1, end - at - 1, key + ": " + value);
  std::ofstream(config_file) << text;
  auto argv = daemon_argv(config_file);
  argv.push_back("--check-config");
  ChildProcess check(argv, loopback_env(), dir / "check");
  CheckResult r;
  r.exit_code = check.wait(60s).value_or(-1);
  r.output = check.stdout_text() + check.stderr_text();
  return r;
}

const std::string kState = STARTRACK_STATE_DIR;

TEST(DaemonCheckConfig, RefusesAStateDirectoryThatCannotBeWritten) {
  // /proc/self exists and is a directory, but no file can be created in it (not even by root).
  const CheckResult r = check_with("state", "state_dir", "/proc/self");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("state_dir"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("/proc/self"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("not writable"), std::string::npos) << r.output;
}

TEST(DaemonCheckConfig, RefusesACatalogThatDoesNotExist) {
  const CheckResult r = check_with("catalog", "catalog", kState + "/no-such-catalog.stcat");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("no-such-catalog.stcat"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("star catalog"), std::string::npos) << r.output;
}

TEST(DaemonCheckConfig, ADirectoryIsNotAPatternDatabase) {
  const CheckResult r = check_with("database", "database", kState);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("is a directory, not a pattern database"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("mmap"), std::string::npos) << r.output;
}

TEST(DaemonCheckConfig, ADirectoryIsNotAStarCatalog) {
  const CheckResult r = check_with("catalog-dir", "catalog", kState);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("is a directory, not a star catalog"), std::string::npos) << r.output;
}

TEST(DaemonCheckConfig, AnIntegerOutOfRangeStatesTheRange) {
  const CheckResult r = check_with("integer", "pipeline", "{workers: 1e23, queue_capacity: 4}");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("pipeline.workers '1e23'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("is outside [0, 64]"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace startrack::testing
