// The daemon's signal handling: SIGTERM, SIGINT and SIGHUP are blocked and read from a
// signalfd by the waiting thread, whichever thread they were sent to; a timeout and wake()
// return without a signal.
#include <gtest/gtest.h>
#include <pthread.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <thread>

#include "adapters/systemd/signal_waiter.hpp"

namespace startrack::systemd {
namespace {

using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

TEST(SignalWaiter, ReadsAPendingSignal) {
  SignalWaiter signals;
  ASSERT_EQ(kill(getpid(), SIGHUP), 0);  // blocked: pending until read
  EXPECT_EQ(signals.wait_for_signal(milliseconds(2000)), SIGHUP);
  ASSERT_EQ(kill(getpid(), SIGINT), 0);
  EXPECT_EQ(signals.wait_for_signal(milliseconds(2000)), SIGINT);
  EXPECT_EQ(signals.wait_for_signal(milliseconds(0)), std::nullopt);  // consumed
}

TEST(SignalWaiter, SigtermFromAnotherThreadReachesTheWaiter) {
  SignalWaiter signals;  // before the thread: it inherits the blocked mask
  std::thread worker([] {
    std::this_thread::sleep_for(milliseconds(50));
    // As systemd sends it: to the process. No thread has it unblocked, so it stays pending
    // for the signalfd instead of killing the process.
    kill(getpid(), SIGTERM);
  });
  const auto start = Clock::now();
  const std::optional<int> received = signals.wait_for_signal(milliseconds(5000));
  worker.join();
  EXPECT_EQ(received, SIGTERM);
  EXPECT_LT(Clock::now() - start, milliseconds(4000));
}

TEST(SignalWaiter, TimesOutWithoutASignal) {
  SignalWaiter signals;
  const auto start = Clock::now();
  EXPECT_EQ(signals.wait_for_signal(milliseconds(150)), std::nullopt);
  const auto waited = Clock::now() - start;
  EXPECT_GE(waited, milliseconds(150));
  EXPECT_LT(waited, milliseconds(1500));  // generous: a loaded 2-core machine
}

TEST(SignalWaiter, WakeEndsAWaitEarly) {
  SignalWaiter signals;
  std::thread waker([&] {
    std::this_thread::sleep_for(milliseconds(50));
    signals.wake();
  });
  const auto start = Clock::now();
  EXPECT_EQ(signals.wait_for_signal(milliseconds(10000)), std::nullopt);
  EXPECT_LT(Clock::now() - start, milliseconds(5000));
  waker.join();
  // A wake-up before the wait also returns at once.
  signals.wake();
  EXPECT_EQ(signals.wait_for_signal(milliseconds(10000)), std::nullopt);
}

TEST(SignalWaiter, RestoresTheMaskAndNamesSignals) {
  sigset_t before;
  pthread_sigmask(SIG_SETMASK, nullptr, &before);
  ASSERT_EQ(sigismember(&before, SIGTERM), 0);
  {
    SignalWaiter signals;
    sigset_t during;
    pthread_sigmask(SIG_SETMASK, nullptr, &during);
    EXPECT_EQ(sigismember(&during, SIGTERM), 1);
    EXPECT_EQ(sigismember(&during, SIGINT), 1);
    EXPECT_EQ(sigismember(&during, SIGHUP), 1);
  }
  sigset_t after;
  pthread_sigmask(SIG_SETMASK, nullptr, &after);
  EXPECT_EQ(sigismember(&after, SIGTERM), 0);
  EXPECT_EQ(signal_name(SIGTERM), "SIGTERM");
  EXPECT_EQ(signal_name(SIGINT), "SIGINT");
  EXPECT_EQ(signal_name(SIGHUP), "SIGHUP");
  EXPECT_EQ(signal_name(SIGUSR1), "signal " + std::to_string(SIGUSR1));
}

}  // namespace
}  // namespace startrack::systemd
