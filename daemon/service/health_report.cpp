#include "daemon/service/health_report.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/timestamp.hpp"
#include "core/common/version.hpp"
#include "daemon/service/messages.hpp"

namespace startrack::daemon {

namespace {

startrack_CameraState camera_state_of(plugins::CameraState s) {
  switch (s) {
    case plugins::CameraState::kConnecting:
      return startrack_CAMERA_CONNECTING;
    case plugins::CameraState::kStreaming:
      return startrack_CAMERA_STREAMING;
    case plugins::CameraState::kLost:
      return startrack_CAMERA_LOST;
    case plugins::CameraState::kReconnecting:
      return startrack_CAMERA_RECONNECTING;
    case plugins::CameraState::kFinished:
      return startrack_CAMERA_FINISHED;
  }
  return startrack_CAMERA_LOST;
}

double nearest_rank(const std::vector<double>& sorted, double p) {
  const auto n = static_cast<double>(sorted.size());
  const auto rank = static_cast<std::size_t>(std::max(1.0, std::ceil(p * n)));
  return sorted[std::min(sorted.size(), rank) - 1];
}

}  // namespace

LatencyPercentiles latency_percentiles(std::vector<double>& samples_s) {
  LatencyPercentiles p;
  p.samples = samples_s.size();
  if (samples_s.empty()) return p;
  std::sort(samples_s.begin(), samples_s.end());
  p.p50_s = nearest_rank(samples_s, 0.50);
  p.p95_s = nearest_rank(samples_s, 0.95);
  p.p99_s = nearest_rank(samples_s, 0.99);
  p.max_s = samples_s.back();
  return p;
}

StageWindow::StageWindow(std::chrono::steady_clock::duration window, std::size_t max_frames)
    : window_(window), max_frames_(std::max<std::size_t>(1, max_frames)) {}

void StageWindow::prune(std::chrono::steady_clock::time_point now) {
  while (!frames_.empty() &&
         (frames_.size() > max_frames_ || now - frames_.front().first > window_)) {
    frames_.pop_front();
  }
}

void StageWindow::add(std::chrono::steady_clock::time_point when, const StageTimes& stages) {
  frames_.emplace_back(when, stages);
  prune(when);
}

StagePercentiles StageWindow::percentiles(std::chrono::steady_clock::time_point now) {
  prune(now);
  StagePercentiles p;
  p.frames = frames_.size();
  std::vector<double> v(frames_.size());
  const auto of = [&](double StageTimes::*field) {
    for (std::size_t i = 0; i < frames_.size(); ++i) v[i] = frames_[i].second.*field;
    return latency_percentiles(v);
  };
  p.copy = of(&StageTimes::copy_s);
  p.receive = of(&StageTimes::receive_s);
  p.conditions = of(&StageTimes::conditions_s);
  p.extraction = of(&StageTimes::extraction_s);
  p.identification = of(&StageTimes::identification_s);
  p.solve = of(&StageTimes::solve_s);
  p.handoff = of(&StageTimes::handoff_s);
  p.publish = of(&StageTimes::publish_s);
  return p;
}

HealthReport::HealthReport(std::string sensor_id) : sensor_id_(std::move(sensor_id)) {}

void HealthReport::record(const ProcessedFrame& frame, double publish_s) {
  std::lock_guard lock(mutex_);
  StageTimes stages = frame.stages;
  stages.publish_s = publish_s;
  stages_.add(std::chrono::steady_clock::now(), stages);
  interval_latency_s_.push_back(frame.latency_s);
  if (run_latency_s_.size() < 1'000'000) run_latency_s_.push_back(frame.latency_s);
  if (frame.solution.status == solve::SolveStatus::kValid) ++interval_valid_;
  if (const auto d = star_minus_base_of(frame)) {
    star_minus_base_.push_back(
        {d->yaw_pitch_roll_rad.x(), d->yaw_pitch_roll_rad.y(), d->yaw_pitch_roll_rad.z()});
    if (star_minus_base_.size() > kStarMinusBaseWindow) star_minus_base_.pop_front();
  }
}

dds::SensorHealth HealthReport::report(const std::string& source_name,
                                       const plugins::SourceHealth& source,
                                       const PipelineCounters& pipeline) {
  std::vector<double> latency;
  std::uint64_t valid = 0;
  const auto now = std::chrono::steady_clock::now();
  double interval_s = 0.0;
  StagePercentiles stages;
  std::array<double, 3> mean{}, spread{};
  std::size_t compared = 0;
  {
    std::lock_guard lock(mutex_);
    stages = stages_.percentiles(now);
    // Mean and sample standard deviation of star minus INS over the window.
    compared = star_minus_base_.size();
    for (const auto& d : star_minus_base_) {
      for (std::size_t i = 0; i < 3; ++i) mean[i] += d[i] / static_cast<double>(compared);
    }
    if (compared > 1) {
      for (const auto& d : star_minus_base_) {
        for (std::size_t i = 0; i < 3; ++i)
          spread[i] += (d[i] - mean[i]) * (d[i] - mean[i]) / static_cast<double>(compared - 1);
      }
      for (double& v : spread) v = std::sqrt(v);
    }
    latency.swap(interval_latency_s_);
    valid = interval_valid_;
    interval_valid_ = 0;
    interval_s = std::chrono::duration<double>(now - last_report_).count();
    last_report_ = now;
  }
  const LatencyPercentiles p = latency_percentiles(latency);
  dds::SensorHealth h{};
  dds::copy_bounded(h.sensor_id, sensor_id_);
  h.time = dds::timestamp_now();
  dds::copy_bounded(h.source, source_name);
  h.camera_state = camera_state_of(source.state);
  dds::copy_bounded(h.camera_detail, source.detail);
  h.frames_received = pipeline.received;
  h.frames_processed = pipeline.processed;
  h.frames_valid = pipeline.valid;
  h.dropped_queue_full = pipeline.dropped_queue_full;
  h.dropped_incomplete = source.dropped_incomplete;
  h.dropped_timeout = source.dropped_timeout;
  // Frames dropped as stale by the pipeline are "other" drops, with the source's own.
  h.dropped_other = source.dropped_other + pipeline.dropped_stale;
  h.camera_losses = source.camera_losses;
  h.reconnections = source.reconnections;
  const double safe_interval_s = interval_s > 1e-6 ? interval_s : 1e-6;
  h.frame_rate_hz =
      static_cast<double>(pipeline.received - std::min(pipeline.received, last_received_)) /
      safe_interval_s;
  last_received_ = pipeline.received;
  h.solve_rate_hz = static_cast<double>(valid) / safe_interval_s;
  h.latency_p50_s = p.p50_s;
  h.latency_p95_s = p.p95_s;
  h.latency_p99_s = p.p99_s;
  h.latency_max_s = p.max_s;
  h.exposure_s = source.exposure_s;
  h.gain = source.gain;
  h.sensor_temperature_c = source.sensor_temperature_c;
  h.workers = static_cast<std::uint32_t>(pipeline.workers);
  h.queue_depth = static_cast<std::uint32_t>(pipeline.queue_depth);
  h.queue_capacity = static_cast<std::uint32_t>(pipeline.queue_capacity);
  dds::copy_bounded(h.software_version, software_version());
  h.stage_window_frames = static_cast<std::uint32_t>(stages.frames);
  h.stage_copy_p50_s = stages.copy.p50_s;
  h.stage_copy_p99_s = stages.copy.p99_s;
  h.stage_receive_p50_s = stages.receive.p50_s;
  h.stage_receive_p99_s = stages.receive.p99_s;
  h.stage_conditions_p50_s = stages.conditions.p50_s;
  h.stage_conditions_p99_s = stages.conditions.p99_s;
  h.stage_extraction_p50_s = stages.extraction.p50_s;
  h.stage_extraction_p99_s = stages.extraction.p99_s;
  h.stage_identification_p50_s = stages.identification.p50_s;
  h.stage_identification_p99_s = stages.identification.p99_s;
  h.stage_solve_p50_s = stages.solve.p50_s;
  h.stage_solve_p99_s = stages.solve.p99_s;
  h.stage_handoff_p50_s = stages.handoff.p50_s;
  h.stage_handoff_p99_s = stages.handoff.p99_s;
  h.stage_publish_p50_s = stages.publish.p50_s;
  h.stage_publish_p99_s = stages.publish.p99_s;
  h.star_minus_base_count = static_cast<std::uint32_t>(compared);
  for (std::size_t i = 0; i < 3; ++i) {
    h.star_minus_base_mean_rad[i] = mean[i];
    h.star_minus_base_spread_rad[i] = spread[i];
  }
  return h;
}

LatencyPercentiles HealthReport::run_latency() {
  std::vector<double> copy;
  {
    std::lock_guard lock(mutex_);
    copy = run_latency_s_;
  }
  return latency_percentiles(copy);
}

}  // namespace startrack::daemon
