#pragma once
// Signals for startrackd: SIGTERM, SIGINT and SIGHUP are blocked in every thread and read on
// one thread through a signalfd, so no handler ever runs asynchronously and the daemon's main
// thread simply waits:
//
//   systemd::SignalWaiter signals;          // FIRST, before any thread is started
//   start_threads();                        // they inherit the blocked mask
//   while (auto signal = signals.wait_for_signal(watchdog_period)) { ... }
//
// Create it in the main thread before any other thread exists: a thread started earlier
// keeps its own mask and a SIGTERM delivered to it would kill the process.

#include <chrono>
#include <optional>
#include <string>

#include <csignal>

namespace startrack::systemd {

class SignalWaiter {
 public:
  // Blocks SIGTERM, SIGINT and SIGHUP in the calling thread (threads it starts later inherit
  // that) and opens the signalfd and a wake-up eventfd. Throws std::system_error on failure.
  SignalWaiter();
  // Closes the descriptors and restores the calling thread's previous signal mask (a signal
  // still pending is then delivered with its previous disposition).
  ~SignalWaiter();
  SignalWaiter(const SignalWaiter&) = delete;
  SignalWaiter& operator=(const SignalWaiter&) = delete;

  // Waits up to `timeout` for one of the signals and returns its number (SIGTERM, SIGINT or
  // SIGHUP), consuming it. nullopt on timeout or after wake(). A negative timeout waits
  // forever. Call from one thread only.
  std::optional<int> wait_for_signal(std::chrono::milliseconds timeout);

  // Makes a current or the next wait_for_signal() return nullopt at once (e.g. the frame
  // source finished). Thread-safe and async-signal-safe.
  void wake();

 private:
  sigset_t previous_mask_{};
  int signal_fd_ = -1;
  int wake_fd_ = -1;
};

// "SIGTERM", "SIGINT", "SIGHUP", else "signal N".
std::string signal_name(int signal_number);

}  // namespace startrack::systemd
