#pragma once
// Puts the workers' results back into frame order. Every sequence number must be offered
// exactly once, either as a result or as a drop (a frame dropped before or after solving),
// so the output never waits for a frame that will not come.

#include <cstdint>
#include <functional>
#include <map>
#include <optional>

namespace startrack::daemon {

template <typename T>
class ReorderBuffer {
 public:
  explicit ReorderBuffer(std::uint64_t first_sequence = 0) : next_(first_sequence) {}

  // Offers the outcome of `sequence`: a result, or nullopt for a dropped frame. Calls
  // `emit(sequence, result)` for every outcome that is now in order (drops included, so the
  // caller can count them in order). Sequences below the next expected one are ignored.
  void offer(std::uint64_t sequence, std::optional<T> result,
             const std::function<void(std::uint64_t, std::optional<T>&)>& emit) {
    if (sequence < next_) return;
    pending_.emplace(sequence, std::move(result));
    for (auto it = pending_.find(next_); it != pending_.end(); it = pending_.find(next_)) {
      emit(it->first, it->second);
      pending_.erase(it);
      ++next_;
    }
  }

  std::uint64_t next_sequence() const { return next_; }
  std::size_t pending() const { return pending_.size(); }

 private:
  std::uint64_t next_;
  std::map<std::uint64_t, std::optional<T>> pending_;
};

}  // namespace startrack::daemon
