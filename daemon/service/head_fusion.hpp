#pragma once
// The daemon's fusion stage for a sensor of two heads or more (docs/operations.md, "Several
// heads"): each head's publisher thread hands its solved frame here; the newest frame of
// every head is fused into one attitude of the base (core/attitude/fusion.hpp) at the time of
// the newest frame, the body rate for the time alignment coming from the track of the last
// fused attitudes (attitude::mean_rate_between). A head that is lost, late or blinded drops
// out with its reason; it rejoins with its next good frame.
//
// Threading: on_frame() from any head's publisher thread (one mutex, in arrival order);
// heads_status() from any thread.

#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "adapters/dds/topic_traits.hpp"
#include "core/attitude/fusion.hpp"
#include "daemon/config/settings.hpp"
#include "daemon/pipeline/pipeline.hpp"

namespace startrack::daemon {

class HeadFusion {
 public:
  explicit HeadFusion(const Settings& settings);

  struct Result {
    attitude::FusedAttitude fused;
    std::uint64_t sequence = 0;  // +1 per fused sample
  };
  // Head `head` (index into settings.heads) solved `frame`: fuses the newest frame of every
  // head at this frame's time (or the newest time seen, when the frame arrives late).
  Result on_frame(std::size_t head, const ProcessedFrame& frame);

  // Each head's outcome in the last fusion, "zenith used, port stale" ("" before the first).
  std::string heads_status() const;
  std::uint64_t fused_valid() const;  // fused samples with an attitude since start

 private:
  std::vector<std::string> ids_;
  attitude::FusionOptions options_;
  mutable std::mutex mutex_;
  std::vector<std::optional<attitude::HeadObservation>> latest_;
  std::deque<attitude::TimedAttitude> track_;  // the last valid fused attitudes, oldest first
  std::uint64_t sequence_ = 0;
  std::uint64_t valid_ = 0;
  std::string status_;
};

// The Attitude sample of a fusion ("" head, heads_used, reason naming every head that did
// not contribute); time source, calibration and latency from `trigger`, the frame that
// caused it.
dds::Attitude fused_attitude_message(const HeadFusion::Result& result,
                                     const ProcessedFrame& trigger, const std::string& sensor_id,
                                     std::size_t heads_configured);

}  // namespace startrack::daemon
