// deploy/startrackd.service passes `systemd-analyze verify` (where the tool exists) with no
// output on stderr at all: the tool exits 0 on unknown keys and bad values and only says so
// on stderr (docs: /work/shared/docs/platform-notes.md "systemd without systemd").
//
// The unit's ExecStart binary (/usr/bin/startrackd) is not installed on a build machine and
// the tool refuses a unit whose command is missing, so the test verifies a COPY whose
// ExecStart binary is rewritten to /bin/true (same arguments); everything else is verified as
// shipped. A copy with a misspelt key shows that the check itself can fail here.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

const char* kExecStart = "ExecStart=/usr/bin/startrackd --config /etc/startrack/startrackd.yaml";

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string find_systemd_analyze() {
  for (const char* candidate : {"/usr/bin/systemd-analyze", "/bin/systemd-analyze"}) {
    if (access(candidate, X_OK) == 0) return candidate;
  }
  return "";
}

struct Verified {
  int exit_code = -1;
  std::string stderr_text;
};

class UnitFile : public ::testing::Test {
 protected:
  void SetUp() override {
    tool_ = find_systemd_analyze();
    if (tool_.empty()) {
      GTEST_SKIP() << "systemd-analyze is not installed (Debian package systemd): the unit "
                      "file is not verified";
    }
    dir_ = fs::temp_directory_path() / ("startrack-unit-test-" + std::to_string(getpid()));
    fs::create_directories(dir_);
    unit_text_ = read_text(fs::path(STARTRACK_SOURCE_DIR) / "deploy" / "startrackd.service");
  }
  void TearDown() override {
    std::error_code ignored;
    if (!dir_.empty()) fs::remove_all(dir_, ignored);
  }

  // Writes `text` as <dir>/<name>/startrackd.service and verifies it.
  Verified verify(const std::string& name, const std::string& text) const {
    const fs::path folder = dir_ / name;
    fs::create_directories(folder);
    const fs::path unit = folder / "startrackd.service";
    std::ofstream(unit) << text;
    const fs::path err = folder / "stderr.txt";
    const std::string command = "'" + tool_ + "' verify --man=no '" + unit.string() +
                                "' >/dev/null 2>'" + err.string() + "'";
    const int status = std::system(command.c_str());
    Verified v;
    v.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    v.stderr_text = read_text(err);
    return v;
  }

  // The shipped unit with its ExecStart binary replaced by one that exists.
  std::string runnable_copy() const {
    std::string text = unit_text_;
    const std::size_t at = text.find(kExecStart);
    if (at == std::string::npos) return text;
    text.replace(at, std::string("ExecStart=/usr/bin/startrackd").size(), "ExecStart=/bin/true");
    return text;
  }

  std::string tool_;
  fs::path dir_;
  std::string unit_text_;
};

TEST_F(UnitFile, HasTheServiceContract) {
  EXPECT_NE(unit_text_.find(std::string(kExecStart) + "\n"), std::string::npos);
  for (const char* line :
       {"Type=notify\n", "Restart=on-failure\n", "StateDirectory=startrack\n", "User=startrack\n",
        "ProtectSystem=strict\n", "ReadWritePaths=/var/lib/startrack\n", "NoNewPrivileges=yes\n",
        "Environment=CYCLONEDDS_URI=file:///etc/startrack/cyclonedds.xml\n"}) {
    EXPECT_NE(unit_text_.find(line), std::string::npos) << "missing: " << line;
  }
  EXPECT_NE(unit_text_.find("\nWatchdogSec="), std::string::npos);
  EXPECT_NE(unit_text_.find("\nTimeoutStopSec="), std::string::npos);
}

TEST_F(UnitFile, VerifiesWithoutAnyComplaint) {
  const std::string copy = runnable_copy();
  ASSERT_NE(copy, unit_text_) << "the ExecStart line to rewrite was not found";
  const Verified v = verify("shipped", copy);
  EXPECT_EQ(v.exit_code, 0) << v.stderr_text;
  EXPECT_EQ(v.stderr_text, "") << "systemd-analyze verify complained";
}

TEST_F(UnitFile, AMisspeltKeyIsCaughtByTheCheck) {
  std::string copy = runnable_copy();
  copy.replace(copy.find("WatchdogSec="), std::string("WatchdogSec=").size(), "WatchDogSec=");
  const Verified v = verify("misspelt", copy);
  EXPECT_NE(v.stderr_text.find("WatchDogSec"), std::string::npos)
      << "exit " << v.exit_code << ", stderr: " << v.stderr_text;
}

}  // namespace
