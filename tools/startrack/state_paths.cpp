#include "tools/startrack/state_paths.hpp"

#include <cstdlib>

namespace startrack::cli {

std::filesystem::path state_dir() {
  const char* env = std::getenv("STARTRACK_STATE_DIR");
  return (env != nullptr && *env != '\0') ? std::filesystem::path(env)
                                          : std::filesystem::path(STARTRACK_STATE_DIR);
}

std::string default_database_path() {
  return (state_dir() / "patterns.stpdb").string();
}

}  // namespace startrack::cli
