// `startrack --help` lists every subcommand; the helper executables answer through
// `startrack CMD`; and the shared objects a `startrack` or `startrackd` process loads
// (LD_DEBUG=files: ld.so's own account, dlopen included) are only what its work needs.

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <string>

namespace startrack::testing {
namespace {

struct ProcessRun {
  int status = -1;
  std::string output;  // stdout and stderr
};

ProcessRun run(const std::string& command) {
  ProcessRun r;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), static_cast<int>(buffer.size()), pipe) != nullptr) {
    r.output += buffer.data();
  }
  r.status = ::pclose(pipe);
  return r;
}

TEST(CliExecutables, HelpListsEverySubcommand) {
  const ProcessRun help = run(std::string(STARTRACK_BIN) + " --help");
  ASSERT_EQ(help.status, 0) << help.output;
  for (const char* command : {"catalog", "simulate", "extract", "db", "solve", "calibrate",
                              "monitor", "fakecam", "status", "calibration", "navsim"}) {
    EXPECT_NE(help.output.find(std::string("  ") + command + " "), std::string::npos)
        << command << " missing from:\n"
        << help.output;
  }
}

TEST(CliExecutables, HelperCommandsRunThroughStartrack) {
  // Each helper's own --help, reached through `startrack CMD` (its options, not the summary).
  const std::pair<const char*, const char*> expected[] = {{"calibrate", "--remote"},
                                                          {"monitor", "--count"},
                                                          {"fakecam", "--frames-from"},
                                                          {"status", "--max-age"},
                                                          {"calibration", "rollback"}};
  for (const auto& [command, option] : expected) {
    const ProcessRun r = run(std::string(STARTRACK_BIN) + " " + command + " --help");
    EXPECT_EQ(r.status, 0) << command << ":\n" << r.output;
    EXPECT_NE(r.output.find(option), std::string::npos) << command << ":\n" << r.output;
  }
  // A bad option is the helper's own usage error naming the option, not a crash.
  const ProcessRun bad = run(std::string(STARTRACK_BIN) + " monitor --no-such-option");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("no-such-option"), std::string::npos) << bad.output;
}

// The names of the shared objects ld.so loaded for `command`.
std::string loaded_objects(const std::string& command) {
  return run("LD_DEBUG=files " + command + " 2>&1 >/dev/null | grep 'generating link map'").output;
}

TEST(CliExecutables, OneImageProcessLoadsNoDdsCeresAravisOpenCv) {
  const std::string objects = loaded_objects(std::string(STARTRACK_BIN) + " --version");
  ASSERT_NE(objects.find("libstdc++"), std::string::npos) << objects;  // LD_DEBUG works
  for (const char* name : {"libopencv", "libX11", "libGLX", "libtbb", "libicu", "libddsc",
                           "libceres", "libaravis", "libglib", "libcfitsio", "libtiff"}) {
    EXPECT_EQ(objects.find(name), std::string::npos) << name << " loaded:\n" << objects;
  }
}

TEST(CliExecutables, DaemonLoadsNoX11OrOpenCv) {
  const std::string objects = loaded_objects(std::string(STARTRACKD_BIN) + " --version");
  ASSERT_NE(objects.find("libddsc"), std::string::npos) << objects;
  for (const char* name : {"libopencv", "libX11", "libGLX", "libGLdispatch", "libtbb"}) {
    EXPECT_EQ(objects.find(name), std::string::npos) << name << " loaded:\n" << objects;
  }
}

}  // namespace
}  // namespace startrack::testing
