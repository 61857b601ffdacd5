#include "daemon/service/instance_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include "core/common/input_error.hpp"

namespace startrack::daemon {

namespace fs = std::filesystem;

std::optional<InstanceLock> InstanceLock::acquire(const fs::path& state_dir, std::string& refusal) {
  std::error_code ec;
  fs::create_directories(state_dir, ec);
  if (ec) {
    throw InputError("state directory " + state_dir.string() +
                     " cannot be created: " + ec.message());
  }
  const fs::path path = state_dir / kInstanceLockName;
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw InputError("instance lock " + path.string() +
                     " cannot be opened: " + std::strerror(errno));
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int saved = errno;
    ::close(fd);
    if (saved != EWOULDBLOCK) {
      throw InputError("instance lock " + path.string() +
                       " cannot be locked: " + std::strerror(saved));
    }
    std::ifstream in(path);
    std::string holder;
    std::getline(in, holder);
    refusal = "state directory " + state_dir.string() + " is in use by another startrackd (pid " +
              (holder.empty() ? "unknown" : holder) + ", lock " + path.string() + ")";
    return std::nullopt;
  }
  const std::string pid = std::to_string(static_cast<long>(::getpid())) + "\n";
  if (::ftruncate(fd, 0) != 0 ||
      ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    const int saved = errno;
    ::close(fd);
    throw InputError("instance lock " + path.string() +
                     ": the pid cannot be written: " + std::strerror(saved));
  }
  return InstanceLock(path, fd);
}

InstanceLock::InstanceLock(InstanceLock&& other) noexcept
    : path_(std::move(other.path_)), fd_(other.fd_) {
  other.fd_ = -1;
}

InstanceLock::~InstanceLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock; the file stays (its pid is then stale)
}

}  // namespace startrack::daemon
