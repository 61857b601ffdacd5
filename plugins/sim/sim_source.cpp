#include "plugins/sim/sim_source.hpp"

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <limits>
#include <mutex>
#include <optional>
#include <utility>

#include "core/common/input_error.hpp"
#include "plugins/sim/sim_settings.hpp"
#include "plugins/sim/truth_lines.hpp"

namespace startrack::plugins {
namespace {

using Clock = std::chrono::steady_clock;

std::int64_t system_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Renders frames along the motion profile and hands them out at frame_rate_hz: frame i is
// due at start + i / rate on the steady clock and carries the simulated UTC
// start_utc + i / rate (mid-exposure). Frame i is rendered before its due time (while the
// caller waits), so it is delivered on time when rendering is faster than the frame period.
// A caller more than one period late does not get a burst: the slots it missed are skipped
// (a gap in source_sequence) and counted in other["late_frames"].
class SimSource final : public FrameSource {
 public:
  SimSource(SimSettings settings, sim::StarSource stars)
      : settings_(std::move(settings)),
        stars_(std::move(stars)),
        period_(std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(1.0 / settings_.frame_rate_hz))),
        // Built once here so that any inconsistency is refused at construction.
        sequence_(make_sky_sequence(settings_, stars_, settings_.start_utc_ns.value_or(0))) {
    health_.state = CameraState::kConnecting;
    health_.detail = "not started";
    health_.exposure_s = settings_.exposure_s;
    health_.gain = settings_.sensor.detector.gain_e_per_adu;
    health_.sensor_temperature_c = std::numeric_limits<double>::quiet_NaN();
    health_.other["late_frames"] = 0;
    health_.other["truth_write_errors"] = 0;
  }

  std::string name() const override { return "sim"; }

  std::optional<Frame> next_frame(std::chrono::milliseconds timeout) override {
    const Clock::time_point deadline = Clock::now() + timeout;
    if (stopped()) return std::nullopt;
    if (!started_) start();
    if (finished()) return std::nullopt;

    // Skip the slots a late caller missed: deliver the latest slot already due.
    const Clock::time_point now = Clock::now();
    if (now >= due(next_index_) + period_) {
      const auto behind = (now - due(next_index_)) / period_;
      std::uint64_t skip = static_cast<std::uint64_t>(behind);
      if (settings_.frames != 0) skip = std::min(skip, settings_.frames - 1 - next_index_);
      next_index_ += skip;
      std::lock_guard lock(mutex_);
      health_.other["late_frames"] += skip;
    }

    if (!pending_ || pending_->frame_index != next_index_) {
      try {
        pending_ = sequence_.render(next_index_, utc_of(next_index_), settings_.exposure_s);
      } catch (const std::exception& e) {
        // Not expected (the settings were validated); counted, never thrown.
        std::lock_guard lock(mutex_);
        ++health_.dropped_other;
        health_.detail =
            std::string("frame ") + std::to_string(next_index_) + " not rendered: " + e.what();
        pending_.reset();
        ++next_index_;
        return std::nullopt;
      }
    }

    const Clock::time_point due_at = due(next_index_);
    {
      std::unique_lock lock(mutex_);
      wake_.wait_until(lock, std::min(due_at, deadline), [&] { return stopped_; });
      if (stopped_) return std::nullopt;
    }
    if (Clock::now() < due_at) return std::nullopt;  // timeout; the frame waits for the next call

    sim::SequenceFrame rendered = std::move(*pending_);
    pending_.reset();
    const std::uint64_t sequence = next_index_++;
    write_truth(rendered, sequence);

    Frame frame;
    frame.source_sequence = sequence;
    frame.pixels = std::move(rendered.pixels);
    frame.bit_depth = rendered.bit_depth;
    frame.utc_mid_exposure_ns = rendered.utc_mid_exposure_ns;
    frame.time_source = FrameTimeSource::kSimulated;
    frame.time_sigma_s = 0.0;
    frame.received = Clock::now();
    frame.exposure_s = rendered.exposure_s;
    frame.gain = settings_.sensor.detector.gain_e_per_adu / rendered.gain_factor;
    frame.origin = "sim";
    std::lock_guard lock(mutex_);
    ++health_.frames_delivered;
    if (finished()) {
      health_.state = CameraState::kFinished;
      health_.detail = "all " + std::to_string(settings_.frames) + " frames delivered";
    }
    return frame;
  }

  void stop() override {
    {
      std::lock_guard lock(mutex_);
      stopped_ = true;
    }
    wake_.notify_all();
  }

  SourceHealth health() const override {
    std::lock_guard lock(mutex_);
    return health_;
  }

 private:
  bool stopped() const {
    std::lock_guard lock(mutex_);
    return stopped_;
  }
  bool finished() const { return settings_.frames != 0 && next_index_ >= settings_.frames; }

  void start() {
    started_ = true;
    start_steady_ = Clock::now();
    start_utc_ns_ = settings_.start_utc_ns.value_or(system_now_ns());
    if (!settings_.start_utc_ns) sequence_ = make_sky_sequence(settings_, stars_, start_utc_ns_);
    // Opened at the start, not at construction, so that validating a configuration writes
    // nothing. The folder was checked by parse_sim_settings.
    std::optional<std::string> truth_error;
    if (!settings_.truth_file.empty()) {
      try {
        truth_.emplace(settings_.truth_file);
      } catch (const std::exception& e) {
        truth_error = e.what();
      }
    }
    std::lock_guard lock(mutex_);
    health_.state = CameraState::kStreaming;
    health_.detail = "streaming";
    if (truth_error) {
      ++health_.other["truth_write_errors"];
      health_.detail = *truth_error;
    }
  }

  Clock::time_point due(std::uint64_t index) const {
    return start_steady_ +
           std::chrono::duration_cast<Clock::duration>(
               std::chrono::duration<double>(static_cast<double>(index) / settings_.frame_rate_hz));
  }

  std::int64_t utc_of(std::uint64_t index) const {
    return start_utc_ns_ + static_cast<std::int64_t>(std::llround(static_cast<double>(index) * 1e9 /
                                                                  settings_.frame_rate_hz));
  }

  void write_truth(const sim::SequenceFrame& frame, std::uint64_t sequence) {
    if (!truth_) return;
    try {
      truth_->write(frame, sequence);
    } catch (const std::exception& e) {
      std::lock_guard lock(mutex_);
      ++health_.other["truth_write_errors"];
      health_.detail = e.what();
    }
  }

  const SimSettings settings_;
  const sim::StarSource stars_;
  const Clock::duration period_;
  sim::SkySequence sequence_;
  std::optional<TruthLineWriter> truth_;

  // Acquisition thread only.
  bool started_ = false;
  Clock::time_point start_steady_;
  std::int64_t start_utc_ns_ = 0;
  std::uint64_t next_index_ = 0;
  std::optional<sim::SequenceFrame> pending_;

  // Shared with stop() and health().
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stopped_ = false;
  SourceHealth health_;
};

}  // namespace

std::unique_ptr<FrameSource> make_sim_source(const YAML::Node& section,
                                             const SourceContext& context) {
  SimSettings settings = parse_sim_settings(section, context);
  sim::StarSource stars = make_star_source(settings, context);
  std::unique_ptr<FrameSource> source;
  try {
    source = std::make_unique<SimSource>(std::move(settings), std::move(stars));
  } catch (const InputError& e) {
    throw InputError(context.key_path + ": " + e.what());
  }
  return source;
}

}  // namespace startrack::plugins
