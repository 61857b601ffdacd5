#include "adapters/systemd/signal_waiter.hpp"

#include <poll.h>
#include <pthread.h>
#include <sys/eventfd.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <system_error>

namespace startrack::systemd {
namespace {

sigset_t handled_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGHUP);
  return set;
}

[[noreturn]] void fail(int error, const char* what) {
  throw std::system_error(error, std::generic_category(), what);
}

}  // namespace

SignalWaiter::SignalWaiter() {
  const sigset_t set = handled_signals();
  if (const int error = pthread_sigmask(SIG_BLOCK, &set, &previous_mask_); error != 0) {
    fail(error, "pthread_sigmask");
  }
  signal_fd_ = signalfd(-1, &set, SFD_CLOEXEC | SFD_NONBLOCK);
  if (signal_fd_ < 0) {
    const int error = errno;
    pthread_sigmask(SIG_SETMASK, &previous_mask_, nullptr);
    fail(error, "signalfd");
  }
  wake_fd_ = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (wake_fd_ < 0) {
    const int error = errno;
    close(signal_fd_);
    pthread_sigmask(SIG_SETMASK, &previous_mask_, nullptr);
    fail(error, "eventfd");
  }
}

SignalWaiter::~SignalWaiter() {
  close(wake_fd_);
  close(signal_fd_);
  pthread_sigmask(SIG_SETMASK, &previous_mask_, nullptr);
}

std::optional<int> SignalWaiter::wait_for_signal(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    int timeout_ms = -1;
    if (timeout.count() >= 0) {
      const auto left =
          std::chrono::ceil<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      timeout_ms = static_cast<int>(std::max<std::chrono::milliseconds::rep>(0, left.count()));
    }
    pollfd fds[2] = {{signal_fd_, POLLIN, 0}, {wake_fd_, POLLIN, 0}};
    const int ready = poll(fds, 2, timeout_ms);
    if (ready < 0) {
      if (errno == EINTR) continue;
      fail(errno, "poll");
    }
    if (ready == 0) return std::nullopt;
    if ((fds[0].revents & POLLIN) != 0) {
      signalfd_siginfo info{};
      const ssize_t n = read(signal_fd_, &info, sizeof info);
      if (n == static_cast<ssize_t>(sizeof info)) return static_cast<int>(info.ssi_signo);
      if (n < 0 && errno != EAGAIN && errno != EINTR) fail(errno, "read(signalfd)");
    }
    if ((fds[1].revents & POLLIN) != 0) {
      std::uint64_t count = 0;
      if (read(wake_fd_, &count, sizeof count) < 0 && errno != EAGAIN) {
        fail(errno, "read(eventfd)");
      }
      return std::nullopt;
    }
  }
}

void SignalWaiter::wake() {
  const std::uint64_t one = 1;
  // Only fails when the counter would overflow: then a wake-up is pending anyway.
  [[maybe_unused]] const ssize_t n = write(wake_fd_, &one, sizeof one);
}

std::string signal_name(int signal_number) {
  switch (signal_number) {
    case SIGTERM:
      return "SIGTERM";
    case SIGINT:
      return "SIGINT";
    case SIGHUP:
      return "SIGHUP";
    default:
      return "signal " + std::to_string(signal_number);
  }
}

}  // namespace startrack::systemd
