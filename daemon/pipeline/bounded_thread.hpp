#pragma once
// A thread whose end can be waited for until a deadline. One that has not ended by then is
// detached (abandoned): the caller names it in its report and exits the process, because a
// thread stuck in a camera driver or a blocking open(2) cannot be stopped from outside.
//
// The end is signalled through state shared with the thread, so wait_forever() stays safe
// after the thread was detached (the owner's destructor uses it before freeing what the
// thread touches).

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>

namespace startrack::daemon {

class BoundedThread {
 public:
  BoundedThread() = default;
  template <typename Body>
  BoundedThread(std::string name, Body body)
      : name_(std::move(name)), state_(std::make_shared<State>()) {
    thread_ = std::thread([state = state_, body = std::move(body)]() mutable {
      // Marks the end even when `body` throws (std::thread then terminates the process).
      struct EndMark {
        State& s;
        ~EndMark() {
          std::lock_guard lock(s.mutex);
          s.ended = true;
          s.ended_cv.notify_all();
        }
      } mark{*state};
      body();
    });
  }
  BoundedThread(BoundedThread&&) = default;
  BoundedThread& operator=(BoundedThread&&) = default;
  ~BoundedThread() { wait_forever(); }

  const std::string& name() const { return name_; }

  // Joins the thread if it ends by `deadline` and returns true; otherwise detaches it and
  // returns false. True at once when there is no thread (or it was joined before).
  bool join_until(std::chrono::steady_clock::time_point deadline) {
    if (!state_) return true;
    bool ended = false;
    {
      std::unique_lock lock(state_->mutex);
      ended = state_->ended_cv.wait_until(lock, deadline, [&] { return state_->ended; });
    }
    if (ended) {
      if (thread_.joinable()) thread_.join();
      return true;
    }
    if (thread_.joinable()) thread_.detach();
    return false;
  }

  // Waits for the end without a bound (joined, or the detached thread's end mark).
  void wait_forever() {
    if (!state_) return;
    if (thread_.joinable()) {
      thread_.join();
      return;
    }
    std::unique_lock lock(state_->mutex);
    state_->ended_cv.wait(lock, [&] { return state_->ended; });
  }

 private:
  struct State {
    std::mutex mutex;
    std::condition_variable ended_cv;
    bool ended = false;
  };
  std::string name_;
  std::shared_ptr<State> state_;
  std::thread thread_;
};

}  // namespace startrack::daemon
