#include "tools/startrack/state_paths.hpp"

#include <cstdlib>

#include "generated/install_paths.hpp"

namespace startrack::cli {

std::filesystem::path state_dir() {
  const char* env = std::getenv("STARTRACK_STATE_DIR");
  return (env != nullptr && *env != '\0') ? std::filesystem::path(env)
                                          : std::filesystem::path(install_paths::kStateDir);
}

std::string default_catalog_path() {
  return (state_dir() / install_paths::kCatalogFileName).string();
}

std::string default_database_path() {
  return (state_dir() / install_paths::kDatabaseFileName).string();
}

}  // namespace startrack::cli
