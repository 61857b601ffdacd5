#include "daemon/pipeline/pipeline.hpp"

#include <exception>

#include <Eigen/Geometry>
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

}  // namespace

Pipeline::Pipeline(plugins::FrameSource& source, const ident::PatternDatabase& db,
                   solve::SolverOptions solver_options, PipelineOptions options,
                   ActiveModel initial, ConditionsProvider conditions, FrameSink sink,
                   DropSink drops)
    : source_(source),
      solver_(db, std::move(solver_options)),
      options_(options),
      conditions_(std::move(conditions)),
      sink_(std::move(sink)),
      drops_(std::move(drops)),
      model_(std::move(initial)),
      queue_(options.queue_capacity),
      outcomes_(std::numeric_limits<std::size_t>::max() / 2),
      worker_count_(worker_count_of(options.workers)) {
  if (!model_.model) throw InputError("pipeline: no sensor model");
  if (!(options_.max_frame_age_s > 0.0)) {
    throw_bad_value("max frame age", options_.max_frame_age_s, "pipeline options", "must be > 0 s");
  }
}

Pipeline::~Pipeline() {
  stop();
}

void Pipeline::start() {
  if (started_) return;
  started_ = true;
  publisher_ = std::thread([this] { publisher_loop(); });
  for (int i = 0; i < worker_count_; ++i) workers_.emplace_back([this] { worker_loop(); });
  acquisition_ = std::thread([this] { acquisition_loop(); });
}

void Pipeline::stop() {
  if (!started_ || stopped_) return;
  stopped_ = true;
  stopping_ = true;
  source_.stop();
  if (acquisition_.joinable()) acquisition_.join();
  queue_.close();  // the workers drain what is queued, then end
  for (auto& w : workers_) {
    if (w.joinable()) w.join();
  }
  outcomes_.close();
  if (publisher_.joinable()) publisher_.join();
}

void Pipeline::set_model(ActiveModel model) {
  if (!model.model) return;
  std::lock_guard lock(model_mutex_);
  model_ = std::move(model);
}

ActiveModel Pipeline::model() const {
  std::lock_guard lock(model_mutex_);
  return model_;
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
    if (!frame) continue;
    ++received_;
    QueuedFrame queued{sequence++, std::move(*frame)};
    if (std::optional<QueuedFrame> dropped = queue_.push(std::move(queued))) {
      ++dropped_queue_full_;
      post_outcome({dropped->sequence, std::nullopt, "queue_full"});
    }
  }
}

void Pipeline::worker_loop() {
  while (std::optional<QueuedFrame> item = queue_.pop()) {
    const plugins::Frame& frame = item->frame;
    if (seconds_since(frame.received) > options_.max_frame_age_s) {
      ++dropped_stale_;
      post_outcome({item->sequence, std::nullopt, "stale"});
      continue;
    }
    const ActiveModel active = model();
    std::shared_ptr<const solve::FrameSolution> prior;
    {
      std::lock_guard lock(prior_mutex_);
      prior = prior_;
      // With two earlier solutions, the prior is propagated to this frame's time at their
      // body rate (a rolling ship moves tens of pixels between frames).
      if (prior && prior_before_ && prior_utc_ns_ > prior_before_utc_ns_ &&
          frame.utc_mid_exposure_ns > prior_utc_ns_) {
        const double dt_s = 1e-9 * static_cast<double>(prior_utc_ns_ - prior_before_utc_ns_);
        const double ahead_s =
            1e-9 * static_cast<double>(frame.utc_mid_exposure_ns - prior_utc_ns_);
        if (dt_s < 5.0 && ahead_s < 5.0) {
          const Eigen::Matrix3d& r1 = prior_before_->identification.sensor_from_icrs;
          const Eigen::Matrix3d& r2 = prior_->identification.sensor_from_icrs;
          // r2 = exp(-[w dt x]) r1 (core/ident/identifier.hpp): the angle-axis of r2 r1^T
          // is -w dt.
          const Eigen::AngleAxisd delta(Eigen::Matrix3d(r2 * r1.transpose()));
          const Eigen::Vector3d rate_rad_s = -delta.angle() * delta.axis() / dt_s;
          auto propagated = std::make_shared<solve::FrameSolution>(*prior_);
          propagated->identification.sensor_from_icrs =
              ident::propagate_attitude(r2, rate_rad_s, ahead_s);
          prior = std::move(propagated);
        }
      }
    }
    ProcessedFrame out;
    out.sequence = item->sequence;
    out.source_sequence = frame.source_sequence;
    out.utc_mid_exposure_ns = frame.utc_mid_exposure_ns;
    out.time_source = frame.time_source;
    out.time_sigma_s = frame.time_sigma_s;
    out.exposure_s = frame.exposure_s;
    out.origin = frame.origin;
    out.received = frame.received;
    out.calibration_id = active.calibration_id;
    out.model_name = active.model->name();
    try {
      const solve::FrameConditions conditions =
          conditions_ ? conditions_(frame.utc_mid_exposure_ns) : solve::FrameConditions{};
      out.solution = solver_.solve(image::view_of(frame.pixels), frame.bit_depth, *active.model,
                                   conditions, prior.get());
    } catch (const std::exception& e) {
      ++solver_errors_;
      out.solution = solve::FrameSolution{};
      out.solution.status = solve::SolveStatus::kNotIdentified;
      out.solution.reason = std::string("frame refused: ") + e.what();
    }
    if (out.solution.status == solve::SolveStatus::kValid ||
        out.solution.status == solve::SolveStatus::kDegraded) {
      std::lock_guard lock(prior_mutex_);
      if (!prior_ || item->sequence > prior_sequence_) {
        const bool consecutive = prior_ && item->sequence == prior_sequence_ + 1;
        prior_before_ = consecutive ? prior_ : nullptr;
        prior_before_utc_ns_ = prior_utc_ns_;
        prior_ = std::make_shared<const solve::FrameSolution>(out.solution);
        prior_sequence_ = item->sequence;
        prior_utc_ns_ = frame.utc_mid_exposure_ns;
      }
    }
    item->frame.pixels.release();
    post_outcome({item->sequence, std::move(out), {}});
  }
}

void Pipeline::post_outcome(Outcome outcome) {
  // The outcome queue is effectively unbounded: push() only returns an item after close().
  (void)outcomes_.push(std::move(outcome));
}

void Pipeline::publisher_loop() {
  ReorderBuffer<Outcome> reorder;
  const auto emit = [this](std::uint64_t sequence, std::optional<Outcome>& outcome) {
    if (!outcome || !outcome->processed) {
      if (drops_) drops_(sequence, outcome ? outcome->drop_cause : std::string("unknown"));
      return;
    }
    ProcessedFrame& p = *outcome->processed;
    p.latency_s = seconds_since(p.received) + 0.5 * std::max(0.0, p.exposure_s);
    ++processed_;
    if (p.solution.status == solve::SolveStatus::kValid) ++valid_;
    if (p.solution.status == solve::SolveStatus::kDegraded) ++degraded_;
    if (sink_) sink_(p);
  };
  while (std::optional<Outcome> outcome = outcomes_.pop()) {
    const std::uint64_t sequence = outcome->sequence;
    reorder.offer(sequence, std::move(outcome), emit);
  }
}

}  // namespace startrack::daemon
