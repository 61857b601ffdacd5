#include "core/common/version.hpp"

namespace startrack {

const char* project_version() {
  return STARTRACK_PROJECT_VERSION;
}

const char* git_revision() {
  return
#include "startrack_git_revision.inc"
      ;
}

std::string software_version() {
  return std::string(project_version()) + " (git " + git_revision() + ")";
}

}  // namespace startrack
