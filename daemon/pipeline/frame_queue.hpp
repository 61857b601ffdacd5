#pragma once
// The bounded queue between acquisition and the workers. When it is full, the OLDEST frame
// is dropped (a navigation consumer wants the newest attitude) and handed back to the caller
// so the drop is counted and reported, never silent.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <optional>

namespace startrack::daemon {

template <typename T>
class DropOldestQueue {
 public:
  explicit DropOldestQueue(std::size_t capacity) : capacity_(capacity == 0 ? 1 : capacity) {}

  // Adds `item`; returns the item dropped to make room, if any. After close(), push() returns
  // the item itself (the caller counts it as dropped).
  std::optional<T> push(T item) {
    std::optional<T> dropped;
    {
      std::lock_guard lock(mutex_);
      if (closed_) return std::optional<T>(std::move(item));
      if (items_.size() >= capacity_) {
        dropped = std::move(items_.front());
        items_.pop_front();
      }
      items_.push_back(std::move(item));
    }
    ready_.notify_one();
    return dropped;
  }

  // Waits for an item. nullopt when closed and empty (the workers then end): closing drains.
  std::optional<T> pop() {
    std::unique_lock lock(mutex_);
    ready_.wait(lock, [&] { return closed_ || !items_.empty(); });
    if (items_.empty()) return std::nullopt;
    T item = std::move(items_.front());
    items_.pop_front();
    return item;
  }

  // pop(), but also returns nullopt, when no item is queued, as soon as `other_work()` is
  // true (a queued item comes first): it is evaluated under the queue's lock on entry and
  // after every wake, so whoever makes it true must call notify_waiters() afterwards.
  template <typename Predicate>
  std::optional<T> pop_unless(Predicate other_work) {
    std::unique_lock lock(mutex_);
    ready_.wait(lock, [&] { return closed_ || !items_.empty() || other_work(); });
    if (items_.empty()) return std::nullopt;
    T item = std::move(items_.front());
    items_.pop_front();
    return item;
  }

  // Wakes every waiting pop_unless() to look at its predicate again.
  void notify_waiters() {
    { std::lock_guard lock(mutex_); }
    ready_.notify_all();
  }

  // Closed and drained: the workers end.
  bool finished() const {
    std::lock_guard lock(mutex_);
    return closed_ && items_.empty();
  }

  void close() {
    {
      std::lock_guard lock(mutex_);
      closed_ = true;
    }
    ready_.notify_all();
  }

  std::size_t size() const {
    std::lock_guard lock(mutex_);
    return items_.size();
  }
  std::size_t capacity() const { return capacity_; }

 private:
  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<T> items_;
  bool closed_ = false;
};

}  // namespace startrack::daemon
