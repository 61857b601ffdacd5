#pragma once
// SensorHealth: the pipeline's and the source's counters, rates and latency percentiles over
// the last reporting interval. record() runs on the publisher thread, report() on the main
// thread; a mutex keeps them apart.

#include <array>
#include <chrono>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <vector>

#include "adapters/dds/topic_traits.hpp"
#include "daemon/pipeline/pipeline.hpp"
#include "plugins/frame_source.hpp"

namespace startrack::daemon {

struct LatencyPercentiles {
  double p50_s = 0.0, p95_s = 0.0, p99_s = 0.0, max_s = 0.0;
  std::size_t samples = 0;
};

// Percentiles by the nearest-rank method of `samples_s` (sorted in place). Zeros when empty.
LatencyPercentiles latency_percentiles(std::vector<double>& samples_s);

// p50 and p99 of each stage (daemon/pipeline StageTimes) over a window of frames.
struct StagePercentiles {
  std::size_t frames = 0;
  LatencyPercentiles copy, receive, conditions, extraction, identification, solve, handoff, publish;
};

// The stage times of the frames published in the last `window` (at most `max_frames` of
// them): the bounded window SensorHealth's stage_* fields report.
class StageWindow {
 public:
  explicit StageWindow(std::chrono::steady_clock::duration window = std::chrono::seconds(10),
                       std::size_t max_frames = 1024);
  void add(std::chrono::steady_clock::time_point when, const StageTimes& stages);
  StagePercentiles percentiles(std::chrono::steady_clock::time_point now);

 private:
  void prune(std::chrono::steady_clock::time_point now);
  std::chrono::steady_clock::duration window_;
  std::size_t max_frames_;
  std::deque<std::pair<std::chrono::steady_clock::time_point, StageTimes>> frames_;
};

class HealthReport {
 public:
  explicit HealthReport(std::string sensor_id);

  // One published frame (the pipeline's sink), after the sink's writes took `publish_s`:
  // latency, validity, stage times and star minus INS.
  void record(const ProcessedFrame& frame, double publish_s);

  // The SensorHealth of the interval since the previous report (main thread).
  dds::SensorHealth report(const std::string& source_name, const plugins::SourceHealth& source,
                           const PipelineCounters& pipeline);

  // Latency percentiles over the whole run so far (for the exit log and the benchmark).
  LatencyPercentiles run_latency();

 private:
  const std::string sensor_id_;
  std::mutex mutex_;
  std::vector<double> interval_latency_s_;
  std::vector<double> run_latency_s_;
  StageWindow stages_;
  std::uint64_t interval_valid_ = 0;
  std::uint64_t last_received_ = 0;
  // Star minus INS (yaw, pitch, roll) of the last kStarMinusBaseWindow frames that had both.
  static constexpr std::size_t kStarMinusBaseWindow = 300;
  std::deque<std::array<double, 3>> star_minus_base_;
  std::chrono::steady_clock::time_point last_report_ = std::chrono::steady_clock::now();
};

}  // namespace startrack::daemon
