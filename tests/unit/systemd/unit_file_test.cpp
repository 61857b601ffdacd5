// deploy/startrackd.service and the template deploy/startrackd@.service pass `systemd-analyze
// verify` (where the tool exists) with no output on stderr at all: the tool exits 0 on unknown
// keys and bad values and only says so on stderr (docs: /work/shared/docs/platform-notes.md
// "systemd without systemd").
//
// The units' binary (/usr/sbin/startrackd, in ExecStartPre= and ExecStart=) is not installed
// on a build machine and the tool refuses a unit whose command is missing, so the test
// verifies a COPY whose binary is rewritten to /bin/true (same arguments); everything else is
// verified as shipped. A copy with a misspelt key shows that the check itself can fail here.
// The installed units are verified as installed by tests/package.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

const char* kBinary = "/usr/sbin/startrackd ";
const char* kExecStart = "ExecStart=/usr/sbin/startrackd --config /etc/startrack/startrackd.yaml";
const char* kTemplateExecStart =
    "ExecStart=/usr/sbin/startrackd --config /etc/startrack/%i.yaml --state-dir "
    "/var/lib/startrack/%i";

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
    template_text_ = read_text(fs::path(STARTRACK_SOURCE_DIR) / "deploy" / "startrackd@.service");
  }
  void TearDown() override {
    std::error_code ignored;
    if (!dir_.empty()) fs::remove_all(dir_, ignored);
  }

  // Writes `text` as <dir>/<name>/<unit_name> and verifies it.
  Verified verify(const std::string& name, const std::string& text,
                  const std::string& unit_name = "startrackd.service") const {
    const fs::path folder = dir_ / name;
    fs::create_directories(folder);
    const fs::path unit = folder / unit_name;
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

  // A shipped unit with every startrackd command (ExecStartPre=, ExecStart=) replaced by one
  // that exists.
  static std::string runnable_copy(std::string text) {
    const std::string binary = kBinary;
    for (std::size_t at = text.find("=" + binary); at != std::string::npos;
         at = text.find("=" + binary, at)) {
      text.replace(at + 1, binary.size(), "/bin/true ");
    }
    return text;
  }
  std::string runnable_copy() const { return runnable_copy(unit_text_); }

  std::string tool_;
  fs::path dir_;
  std::string unit_text_;
  std::string template_text_;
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
  // First start's needs are made by the service itself, never silently skipped.
  EXPECT_NE(unit_text_.find("\nExecStartPre=/usr/sbin/startrackd --prepare --config "
                            "/etc/startrack/startrackd.yaml\n"),
            std::string::npos);
  // Documentation= names what the package installs (man page, operations.md).
  EXPECT_NE(unit_text_.find("\nDocumentation=man:startrackd(8) "
                            "file:/usr/share/doc/startrack/operations.md\n"),
            std::string::npos);
}

// The template: per instance its configuration and state directory; the rest as the unit.
TEST_F(UnitFile, TemplateHasOneConfigAndStateDirectoryPerInstance) {
  EXPECT_NE(template_text_.find(std::string(kTemplateExecStart) + "\n"), std::string::npos);
  for (const char* line :
       {"ExecStartPre=/usr/sbin/startrackd --prepare --config /etc/startrack/%i.yaml "
        "--state-dir /var/lib/startrack/%i\n",
        "StateDirectory=startrack/%i\n", "ReadWritePaths=/var/lib/startrack/%i\n",
        "SyslogIdentifier=startrackd-%i\n"}) {
    EXPECT_NE(template_text_.find(line), std::string::npos) << "missing: " << line;
  }
  // The hardening section is startrackd.service's, line for line, but for the writable path.
  const auto hardening = [](const std::string& text, const std::string& writable) {
    std::string section = text.substr(text.find("# Hardening"));
    section.replace(section.find(writable), writable.size(), "WRITABLE");
    return section;
  };
  EXPECT_EQ(hardening(template_text_, "ReadWritePaths=/var/lib/startrack/%i\n"),
            hardening(unit_text_, "ReadWritePaths=/var/lib/startrack\n"));
}

TEST_F(UnitFile, TemplateVerifiesWithoutAnyComplaint) {
  const std::string copy = runnable_copy(template_text_);
  ASSERT_NE(copy, template_text_) << "the startrackd commands to rewrite were not found";
  const Verified v = verify("template", copy, "startrackd@.service");
  EXPECT_EQ(v.exit_code, 0) << v.stderr_text;
  EXPECT_EQ(v.stderr_text, "") << "systemd-analyze verify complained";
}

TEST_F(UnitFile, VerifiesWithoutAnyComplaint) {
  const std::string copy = runnable_copy();
  ASSERT_NE(copy, unit_text_) << "the startrackd commands to rewrite were not found";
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
