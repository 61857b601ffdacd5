#pragma once
// One startrackd per state directory: an exclusive flock(2) on <state_dir>/startrackd.lock,
// held for the life of the process (the kernel drops it when the process ends, however it
// ends, so a kill -9 leaves no stale lock). The file holds the holder's pid, for the refusal
// message of the next one.

#include <filesystem>
#include <optional>
#include <string>

namespace startrack::daemon {

inline constexpr const char* kInstanceLockName = "startrackd.lock";

class InstanceLock {
 public:
  // Takes the lock on `state_dir` (created when missing). Returns nullopt and sets `refusal`
  // to a sentence naming the directory and the holder's pid when another process holds it.
  // Throws InputError when the lock file cannot be created or locked for another reason.
  static std::optional<InstanceLock> acquire(const std::filesystem::path& state_dir,
                                             std::string& refusal);
  InstanceLock(InstanceLock&& other) noexcept;
  InstanceLock& operator=(InstanceLock&&) = delete;
  InstanceLock(const InstanceLock&) = delete;
  ~InstanceLock();

  const std::filesystem::path& path() const { return path_; }

 private:
  InstanceLock(std::filesystem::path path, int fd) : path_(std::move(path)), fd_(fd) {}
  std::filesystem::path path_;
  int fd_ = -1;
};

}  // namespace startrack::daemon
