#include "daemon/pipeline/pipeline.hpp"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <limits>
#include <utility>

#include "core/common/input_error.hpp"
#include "core/image/image_view.hpp"
#include "daemon/pipeline/reorder_buffer.hpp"

namespace startrack::daemon {

namespace {

int worker_count_of(int requested) {
  if (requested > 0) return requested;
  const unsigned cores = std::thread::hardware_concurrency();
  return cores == 0 ? 1 : static_cast<int>(cores);
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

constexpr std::chrono::milliseconds kSignalledGrace{200};

std::int64_t steady_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

double seconds_since_ns(std::int64_t then_ns) {
  return 1e-9 * static_cast<double>(steady_now_ns() - then_ns);
}

}  // namespace

Pipeline::Pipeline(plugins::FrameSource& source, solve::SolveSession& session,
                   PipelineOptions options, ConditionsProvider conditions, FrameSink sink,
                   DropSink drops)
    : source_(source),
      session_(session),
      options_(options),
      conditions_(std::move(conditions)),
      sink_(std::move(sink)),
      drops_(std::move(drops)),
      queue_(options.queue_capacity),
      worker_count_(worker_count_of(options.workers)),
      worker_busy_since_ns_(
          std::make_unique<std::atomic<std::int64_t>[]>(static_cast<std::size_t>(worker_count_))) {
  if (!(options_.max_frame_age_s > 0.0)) {
    throw_bad_value("max frame age", options_.max_frame_age_s, "pipeline options", "must be > 0 s");
  }
}

Pipeline::~Pipeline() {
  stop();
  // A thread abandoned by a bounded stop() still uses the members: wait for it (a daemon
  // ends the process instead of getting here).
  acquisition_.wait_forever();
  for (auto& w : workers_) w.wait_forever();
}

void Pipeline::start() {
  if (started_) return;
  started_ = true;
  acquisition_beat_ns_ = steady_now_ns();
  for (int i = 0; i < worker_count_; ++i) {
    workers_.emplace_back("worker " + std::to_string(i + 1), [this, i] { worker_loop(i); });
  }
  acquisition_ = BoundedThread("acquisition", [this] { acquisition_loop(); });
}

std::vector<std::string> Pipeline::stop(std::chrono::steady_clock::time_point deadline) {
  if (!started_ || stopped_) return {};
  stopped_ = true;
  stopping_ = true;
  source_.stop();
  // A thread told to end only after the deadline (the one before it was stuck) still gets
  // a moment to wake and end.
  const auto signalled = [&] {
    return std::max(deadline, std::chrono::steady_clock::now() + kSignalledGrace);
  };
  std::vector<std::string> abandoned;
  if (!acquisition_.join_until(deadline)) abandoned.push_back(acquisition_.name());
  queue_.close();  // the workers drain what is queued, then end
  const auto workers_deadline = signalled();
  for (auto& w : workers_) {
    if (!w.join_until(workers_deadline)) abandoned.push_back(w.name());
  }
  return abandoned;
}

std::optional<std::string> Pipeline::stalled(double bound_s) const {
  if (!started_ || stopped_) return std::nullopt;
  char text[160];
  const double acquisition_s = seconds_since_ns(acquisition_beat_ns_);
  if (acquisition_s > bound_s) {
    std::snprintf(text, sizeof text,
                  "acquisition thread: source.next_frame() has not returned for %.1f s (bound "
                  "%.1f s)",
                  acquisition_s, bound_s);
    return std::string(text);
  }
  for (int i = 0; i < worker_count_; ++i) {
    const std::int64_t since = worker_busy_since_ns_[static_cast<std::size_t>(i)];
    if (since != 0 && seconds_since_ns(since) > bound_s) {
      std::snprintf(text, sizeof text, "worker %d: one frame for %.1f s (bound %.1f s)", i + 1,
                    seconds_since_ns(since), bound_s);
      return std::string(text);
    }
  }
  const std::int64_t publishing = publisher_busy_since_ns_;
  if (publishing != 0 && seconds_since_ns(publishing) > bound_s) {
    std::snprintf(text, sizeof text, "publication: one frame's sink for %.1f s (bound %.1f s)",
                  seconds_since_ns(publishing), bound_s);
    return std::string(text);
  }
  return std::nullopt;
}

PipelineCounters Pipeline::counters() const {
  PipelineCounters c;
  c.received = received_;
  c.processed = processed_;
  c.valid = valid_;
  c.degraded = degraded_;
  c.dropped_queue_full = dropped_queue_full_;
  c.dropped_stale = dropped_stale_;
  c.solver_errors = solver_errors_;
  c.queue_depth = queue_.size();
  c.queue_capacity = queue_.capacity();
  c.workers = worker_count_;
  return c;
}

void Pipeline::acquisition_loop() {
  std::uint64_t sequence = 0;
  while (!stopping_) {
    std::optional<plugins::Frame> frame = source_.next_frame(options_.acquisition_poll);
    acquisition_beat_ns_ = steady_now_ns();
    if (!frame) continue;
    ++received_;
    QueuedFrame queued{sequence++, std::move(*frame)};
    if (std::optional<QueuedFrame> dropped = queue_.push(std::move(queued))) {
      ++dropped_queue_full_;
      post_outcome(
          {dropped->sequence, std::chrono::steady_clock::now(), std::nullopt, "queue_full"});
    }
  }
}

void Pipeline::worker_loop(int index) {
  std::atomic<std::int64_t>& busy_since = worker_busy_since_ns_[static_cast<std::size_t>(index)];
  while (true) {
    // Between frames: help a busy worker with its extraction's pieces.
    std::optional<QueuedFrame> item =
        queue_.pop_unless([this] { return options_.tile_helpers && tile_helpers_.pending(); });
    if (!item) {
      if (tile_helpers_.help() || !queue_.finished()) continue;
      break;
    }
    busy_since = steady_now_ns();
    struct Idle {
      std::atomic<std::int64_t>& b;
      ~Idle() { b = 0; }
    } idle{busy_since};
    if (seconds_since(item->frame.received) > options_.max_frame_age_s) {
      ++dropped_stale_;
      post_outcome({item->sequence, std::chrono::steady_clock::now(), std::nullopt, "stale"});
      continue;
    }
    ProcessedFrame out;
    out.stages.receive_s = seconds_since(item->frame.received);
    solve_frame(*item, out);
    post_outcome({item->sequence, std::chrono::steady_clock::now(), std::move(out), {}});
    // After the hand-off: freeing a large frame (munmap) is not on its latency path.
    item->frame.pixels.release();
  }
}

void Pipeline::solve_frame(const QueuedFrame& item, ProcessedFrame& out) {
  const plugins::Frame& frame = item.frame;
  out.sequence = item.sequence;
  out.info = frame.info();
  out.stages.copy_s = frame.copy_s;
  try {
    const auto t0 = std::chrono::steady_clock::now();
    out.conditions =
        conditions_ ? conditions_(frame.utc_mid_exposure_ns) : solve::FrameConditions{};
    out.stages.conditions_s = seconds_since(t0);
    solve::SessionResult result = session_.solve(
        image::view_of(frame.pixels), frame.bit_depth, item.sequence, frame.utc_mid_exposure_ns,
        *out.conditions,
        options_.tile_helpers && worker_count_ > 1 ? tile_helpers_.runner() : image::TileRunner{});
    out.solution = std::move(result.solution);
    out.stages.extraction_s = 1e-3 * out.solution.t_extract_ms;
    out.stages.identification_s = 1e-3 * out.solution.t_identify_ms;
    out.stages.solve_s = 1e-3 * out.solution.t_attitude_ms;
    out.calibration_id = std::move(result.model.calibration_id);
    out.model_name = result.model.model ? result.model.model->name() : "uncalibrated";
  } catch (const std::exception& e) {
    ++solver_errors_;
    const solve::ModelInUse model = session_.model();
    out.calibration_id = model.calibration_id;
    out.model_name = model.model ? model.model->name() : "uncalibrated";
    out.solution = solve::FrameSolution{};
    out.solution.status = solve::SolveStatus::kNotIdentified;
    out.solution.reason = std::string("frame refused: ") + e.what();
  }
}

void Pipeline::post_outcome(Outcome outcome) {
  std::lock_guard lock(order_mutex_);
  const std::uint64_t sequence = outcome.sequence;
  reorder_.offer(sequence, std::move(outcome),
                 [this](std::uint64_t s, std::optional<Outcome>& o) { emit(s, o); });
}

// Under order_mutex_, in sequence order.
void Pipeline::emit(std::uint64_t sequence, std::optional<Outcome>& outcome) {
  if (!outcome || !outcome->processed) {
    if (drops_) drops_(sequence, outcome ? outcome->drop_cause : std::string("unknown"));
    return;
  }
  ProcessedFrame& p = *outcome->processed;
  p.stages.handoff_s = seconds_since(outcome->done);
  p.latency_s = seconds_since(p.info.received) + 0.5 * std::max(0.0, p.info.exposure_s);
  ++processed_;
  if (p.solution.status == solve::SolveStatus::kValid) ++valid_;
  if (p.solution.status == solve::SolveStatus::kDegraded) ++degraded_;
  publisher_busy_since_ns_ = steady_now_ns();
  if (sink_) sink_(p);
  publisher_busy_since_ns_ = 0;
}

}  // namespace startrack::daemon
