#pragma once
// Idle workers helping the busy one: a worker solving a frame hands its extraction's
// independent pieces (image::TileRunner: detection strips, star measurements) to run();
// the pipeline's other workers, while they wait for a frame, take pieces of it through
// help(). The worker that posted the job claims pieces itself too, so a helper that wakes
// late (or never: every worker busy) costs nothing but the pieces it did not take; run()
// returns once every piece is done, with the first exception a piece threw rethrown.
//
// Threading: run() from any number of threads at once (each worker posts its own frame's
// job); help() and pending() from any thread. `wake` (given at construction) is called
// after a job is posted, without this object's lock held, to wake the waiting workers.

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <functional>
#include <list>
#include <mutex>
#include <utility>

namespace startrack::daemon {

class TileHelpers {
 public:
  explicit TileHelpers(std::function<void()> wake) : wake_(std::move(wake)) {}
  TileHelpers(const TileHelpers&) = delete;
  TileHelpers& operator=(const TileHelpers&) = delete;

  void run(int count, const std::function<void(int)>& job) {
    if (count <= 0) return;
    Job j{count, &job};
    std::list<Job*>::iterator at;
    {
      std::lock_guard lock(mutex_);
      at = jobs_.insert(jobs_.end(), &j);
    }
    if (count > 1 && wake_) wake_();
    work_on(j);
    std::unique_lock lock(mutex_);
    jobs_.erase(at);  // no helper finds it any more
    j.helpers_done.wait(lock, [&] { return j.helpers == 0; });
    if (j.error) std::rethrow_exception(j.error);
  }

  // Does pieces of a posted job that has pieces left; false when there was none.
  bool help() {
    Job* j = nullptr;
    {
      std::lock_guard lock(mutex_);
      for (Job* candidate : jobs_) {
        if (candidate->next.load() < candidate->count) {
          j = candidate;
          ++j->helpers;
          break;
        }
      }
    }
    if (j == nullptr) return false;
    work_on(*j);
    std::lock_guard lock(mutex_);
    --j->helpers;
    // Under the lock: once it is released, run() may return and the job is gone.
    j->helpers_done.notify_all();
    return true;
  }

  // A posted job has pieces nobody has claimed yet.
  bool pending() const {
    std::lock_guard lock(mutex_);
    return std::any_of(jobs_.begin(), jobs_.end(),
                       [](const Job* j) { return j->next.load() < j->count; });
  }

  // run() as an image::TileRunner.
  std::function<void(int, const std::function<void(int)>&)> runner() {
    return [this](int count, const std::function<void(int)>& job) { run(count, job); };
  }

 private:
  struct Job {
    Job(int n, const std::function<void(int)>* f) : count(n), job(f) {}
    const int count;
    const std::function<void(int)>* const job;
    std::atomic<int> next{0};  // the next unclaimed piece
    int helpers = 0;           // helpers inside work_on (under mutex_)
    std::condition_variable helpers_done;
    std::exception_ptr error;  // the first piece's exception (under error_mutex)
    std::mutex error_mutex;
  };

  // Claims and runs pieces until none is left; a piece that throws is recorded, the others
  // still run (run() must not return while one is running).
  static void work_on(Job& j) {
    for (int i = j.next++; i < j.count; i = j.next++) {
      try {
        (*j.job)(i);
      } catch (...) {
        std::lock_guard lock(j.error_mutex);
        if (!j.error) j.error = std::current_exception();
      }
    }
  }

  const std::function<void()> wake_;
  mutable std::mutex mutex_;
  std::list<Job*> jobs_;
};

}  // namespace startrack::daemon
