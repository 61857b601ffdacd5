#pragma once
// The software version of this build: the project version (CMakeLists.txt project(VERSION))
// and the git revision the build was made from (cmake/Version.cmake: "unknown" outside a git
// work tree, "-dirty" appended when it had uncommitted changes). Printed by `startrack
// --version` and `startrackd --version`, published in SensorHealth.software_version and
// written into every calibration record.

#include <string>

namespace startrack {

// "0.1.0"
const char* project_version();

// "1a2b3c4d5e6f", "1a2b3c4d5e6f-dirty" or "unknown".
const char* git_revision();

// "0.1.0 (git 1a2b3c4d5e6f)": the one form every program shows.
std::string software_version();

}  // namespace startrack
