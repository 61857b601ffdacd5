#include "daemon/service/path_checks.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "core/common/input_error.hpp"

namespace startrack::daemon {

namespace {

// errno of creating (and removing) a probe file in `dir`; 0 when it could be created.
int probe_create(const std::filesystem::path& dir) {
  std::string name = (dir / ".startrackd-check-XXXXXX").string();
  const int fd = ::mkstemp(name.data());
  if (fd < 0) return errno;
  ::close(fd);
  ::unlink(name.c_str());
  return 0;
}

}  // namespace

void check_writable_directory(const std::filesystem::path& dir, const std::string& key,
                              const std::string& what, const std::string& source) {
  const std::string named = key + " '" + dir.string() + "' (" + what + ", from " + source + ")";
  std::error_code ec;
  std::filesystem::path existing = dir;
  while (!std::filesystem::exists(existing, ec)) {
    if (!existing.has_parent_path() || existing.parent_path() == existing) break;
    existing = existing.parent_path();
  }
  if (!std::filesystem::is_directory(existing, ec)) {
    throw InputError(named + (existing == dir ? " is not a directory"
                                              : " cannot be created: " + existing.string() +
                                                    " is not a directory"));
  }
  if (const int e = probe_create(existing); e != 0) {
    throw InputError(named + " is not writable: " +
                     (existing == dir ? std::string()
                                      : "it does not exist and cannot be created in " +
                                            existing.string() + ": ") +
                     "creating a file " + (existing == dir ? "in it" : "there") +
                     " failed: " + std::strerror(e));
  }
}

}  // namespace startrack::daemon
