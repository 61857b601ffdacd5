#include "plugins/replay/replay_source.hpp"

#include <charconv>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <limits>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

#include "adapters/fits/image_io.hpp"
#include "core/astro/posix_time.hpp"
#include "core/common/input_error.hpp"
#include "core/sim/sky_sequence.hpp"
#include "plugins/replay/replay_settings.hpp"

namespace startrack::plugins {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::optional<double> card_number(const adapters::LoadedImage& image, std::string_view name) {
  const std::string text = image.card(name);
  double value = 0.0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || result.ec != std::errc() || !std::isfinite(value)) return std::nullopt;
  return value;
}

// A frame read from its file, with its time when the file (or the times file) gives one.
struct ReadFrame {
  Frame frame;
  bool has_time = false;
};

// Replays the files of a folder in name order (docs/frame-sources.md): paced at
// frame_rate_hz (0 = as fast as the consumer takes them), looped or finished at the end.
// Frame k (counting every file read, over all passes) is the file k mod N. Times: the times
// file, else FITS DATE-AVG (mid-exposure), else DATE-OBS (start) + EXPTIME / 2, else
// start_time + k / frame_rate_hz (k seconds when unpaced). A file that cannot be read is
// counted in dropped_other (its slot and sequence number are used up), never thrown.
//
// Each file is decoded once while the decoded frames fit in cache_mb: later passes copy the
// frame from memory (a memcpy, not a decode). When paced, a frame is prepared (copied or
// decoded) half a period before its due time, as a camera's DMA fills a buffer before the
// frame is received: that work is not in the latency the daemon measures, and it does not
// fall on the previous frame's processing.
//
// Each unreadable file is logged once (context.log, the first time it is skipped; a looped
// replay does not repeat it) with its reason; health() keeps the count and the last reason.
class ReplaySource final : public FrameSource {
 public:
  ReplaySource(ReplaySettings settings, LogSink log)
      : settings_(std::move(settings)),
        log_(std::move(log)),
        reported_(settings_.files.size(), false) {
    health_.state = CameraState::kConnecting;
    health_.detail = "not started";
    health_.exposure_s = kNaN;
    health_.gain = kNaN;
    health_.sensor_temperature_c = kNaN;
    health_.other["files"] = settings_.files.size();
    health_.other["passes"] = 0;
    health_.other["late_resyncs"] = 0;
    health_.other["cached_files"] = 0;
  }

  std::string name() const override { return "replay"; }

  std::optional<Frame> next_frame(std::chrono::milliseconds timeout) override {
    const Clock::time_point deadline = Clock::now() + timeout;
    if (stopped()) return std::nullopt;
    if (!started_) {
      if (!preload_until(deadline)) return std::nullopt;  // still loading: a timeout
      start();
    }
    while (true) {
      if (stopped()) return std::nullopt;
      if (!pending_) {
        if (finished()) return std::nullopt;
        if (settings_.frame_rate_hz > 0.0) {
          // Prepared half a period before it is due rather than at once: the copy (or the
          // decode) then stays clear of the previous frame's processing on the daemon's
          // cores while that takes less than half a period.
          const Clock::time_point prepare_at =
              due(next_index_) - std::chrono::duration_cast<Clock::duration>(0.5 * period());
          std::unique_lock lock(mutex_);
          wake_.wait_until(lock, std::min(prepare_at, deadline), [&] { return stopped_; });
          if (stopped_) return std::nullopt;
          if (Clock::now() < prepare_at) return std::nullopt;  // timeout
        }
        pending_ = read(next_index_);
        if (!pending_) {
          ++next_index_;  // counted in read(); the slot is used up
          mark_finished_if_done();
          continue;
        }
      }
      if (settings_.frame_rate_hz > 0.0) {
        const Clock::time_point now = Clock::now();
        if (now > due(next_index_) + period()) {
          // Late by more than a period: restart the schedule here rather than burst.
          start_steady_ = now - std::chrono::duration_cast<Clock::duration>(
                                    period() * static_cast<double>(next_index_));
          std::lock_guard lock(mutex_);
          ++health_.other["late_resyncs"];
        }
        const Clock::time_point due_at = due(next_index_);
        std::unique_lock lock(mutex_);
        wake_.wait_until(lock, std::min(due_at, deadline), [&] { return stopped_; });
        if (stopped_) return std::nullopt;
        if (Clock::now() < due_at) return std::nullopt;  // timeout: the frame waits
      }
      break;
    }
    Frame frame = std::move(pending_->frame);
    if (!pending_->has_time) {
      frame.utc_mid_exposure_ns =
          start_utc_ns_ + static_cast<std::int64_t>(
                              std::llround(static_cast<double>(next_index_) * 1e9 * interval_s()));
      frame.time_source = FrameTimeSource::kSimulated;
    }
    pending_.reset();
    frame.source_sequence = next_index_++;
    frame.received = Clock::now();
    std::lock_guard lock(mutex_);
    ++health_.frames_delivered;
    health_.exposure_s = frame.exposure_s;
    health_.gain = frame.gain;
    health_.detail = "replaying " + frame.origin;
    mark_finished_locked();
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
  std::size_t file_count() const { return settings_.files.size(); }
  bool finished() const { return !settings_.loop && next_index_ >= file_count(); }
  bool stopped() const {
    std::lock_guard lock(mutex_);
    return stopped_;
  }
  void mark_finished_locked() {
    health_.other["passes"] = next_index_ / file_count();
    if (finished()) {
      health_.state = CameraState::kFinished;
      health_.detail = "end of the replay: " + std::to_string(file_count()) + " files, " +
                       std::to_string(health_.frames_delivered) + " frames delivered, " +
                       std::to_string(health_.dropped_other) + " unreadable";
      if (!last_drop_.empty()) health_.detail += " (last: " + last_drop_ + ")";
    }
  }
  void mark_finished_if_done() {
    std::lock_guard lock(mutex_);
    mark_finished_locked();
  }

  std::chrono::duration<double> period() const {
    return std::chrono::duration<double>(1.0 / settings_.frame_rate_hz);
  }
  double interval_s() const {
    return settings_.frame_rate_hz > 0.0 ? 1.0 / settings_.frame_rate_hz : 1.0;
  }
  Clock::time_point due(std::uint64_t index) const {
    return start_steady_ +
           std::chrono::duration_cast<Clock::duration>(period() * static_cast<double>(index));
  }

  void start() {
    started_ = true;
    start_steady_ = Clock::now();
    start_utc_ns_ =
        settings_.start_utc_ns.value_or(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                            std::chrono::system_clock::now().time_since_epoch())
                                            .count());
    std::lock_guard lock(mutex_);
    health_.state = CameraState::kStreaming;
    health_.detail = "streaming";
  }

  // With preload, decodes the files into the cache, in order, until they are all there, the
  // cache is full or `deadline` passes (at least one file per call, so any timeout makes
  // progress); true when done.
  // Called again on each next_frame() until done, so the caller's thread keeps returning. A
  // file that cannot be read is left out here, and counted when its turn comes.
  bool preload_until(Clock::time_point deadline) {
    if (!settings_.preload) return true;
    if (cache_.empty()) cache_.resize(file_count());
    {
      std::lock_guard lock(mutex_);
      health_.detail = "preloading";
    }
    while (preload_next_ < file_count()) {
      if (stopped()) return false;
      const std::size_t file = preload_next_++;
      std::optional<ReadFrame> r;
      try {
        r = load(settings_.files[file]);
      } catch (const std::exception&) {
        r.reset();  // counted at its turn
      }
      if (r && !keep(file, *r)) break;  // the cache is full
      if (preload_next_ < file_count() && Clock::now() >= deadline) return false;
    }
    preload_next_ = file_count();
    return true;
  }

  // Caches `r` as file `file` when it fits; false when it does not.
  bool keep(std::size_t file, const ReadFrame& r) {
    const auto bytes = static_cast<double>(r.frame.pixels.size_bytes());
    if (cache_bytes_ + bytes > settings_.cache_mb * 1048576.0) return false;
    cache_bytes_ += bytes;
    cache_[file] = r;
    std::lock_guard lock(mutex_);
    ++health_.other["cached_files"];
    return true;
  }

  // Frame `index` from the cache, else read (and cached while the cache has room); nullopt
  // (counted, reason in detail) when the file is unusable (it is read again next pass).
  std::optional<ReadFrame> read(std::uint64_t index) {
    const std::size_t file = index % file_count();
    if (cache_.empty()) cache_.resize(file_count());
    if (cache_[file]) return *cache_[file];  // a copy: the frame owns its pixels
    std::optional<ReadFrame> r = decode(index);
    if (r) (void)keep(file, *r);
    return r;
  }

  // Decodes frame `index` from its file.
  std::optional<ReadFrame> decode(std::uint64_t index) {
    const std::filesystem::path& path = settings_.files[index % file_count()];
    const std::string name = path.filename().string();
    try {
      return load(path);
    } catch (const std::exception& e) {
      const std::size_t file = index % file_count();
      std::string reason = name + " skipped: " + e.what();
      if (log_ && !reported_[file]) {
        reported_[file] = true;
        log_(LogLevel::kWarn, "replay: " + reason);
      }
      std::lock_guard lock(mutex_);
      ++health_.dropped_other;
      last_drop_ = std::move(reason);
      health_.detail = last_drop_;
      return std::nullopt;
    }
  }

  // The frame of file `path`; throws for a file that cannot be read or has float pixels.
  ReadFrame load(const std::filesystem::path& path) const {
    const std::string name = path.filename().string();
    {
      adapters::LoadedImage image = adapters::read_image(path);
      if (image.pixels.type() == startrack::image::PixelType::kF32) {
        throw InputError(path.string() + ": " + std::to_string(image.bit_depth) +
                         "-bit floating-point pixels are not supported (8 or 16-bit only)");
      }
      ReadFrame r;
      r.frame.pixels = std::move(image.pixels);
      r.frame.bit_depth = image.bit_depth;
      r.frame.origin = name;
      r.frame.time_source = FrameTimeSource::kFile;
      r.frame.time_sigma_s = 0.0;  // the file does not say (docs/frame-sources.md)
      const std::optional<double> exposure = card_number(image, "EXPTIME");
      r.frame.exposure_s = exposure.value_or(kNaN);
      r.frame.gain =
          card_number(image, "EGAIN").value_or(card_number(image, "GAIN").value_or(kNaN));
      if (settings_.times_file) {
        r.frame.utc_mid_exposure_ns = settings_.file_times_ns.at(name);
        r.has_time = true;
      } else if (const std::string avg = image.card("DATE-AVG"); !avg.empty()) {
        r.frame.utc_mid_exposure_ns =
            astro::posix_ns_from_iso8601(avg, path.string() + " DATE-AVG");
        r.has_time = true;
      } else if (const std::string obs = image.card("DATE-OBS"); !obs.empty()) {
        r.frame.utc_mid_exposure_ns =
            astro::posix_ns_from_iso8601(obs, path.string() + " DATE-OBS") +
            (exposure ? static_cast<std::int64_t>(std::llround(*exposure * 0.5e9)) : 0);
        r.has_time = true;
      }
      return r;
    }
  }

  const ReplaySettings settings_;
  const LogSink log_;

  // Acquisition thread only.
  std::vector<bool> reported_;  // by file: its skip was logged
  bool started_ = false;
  Clock::time_point start_steady_;
  std::int64_t start_utc_ns_ = 0;
  std::uint64_t next_index_ = 0;
  std::optional<ReadFrame> pending_;
  std::vector<std::optional<ReadFrame>> cache_;  // by file: decoded once (settings_.cache_mb)
  double cache_bytes_ = 0.0;
  std::size_t preload_next_ = 0;  // the next file preload_until() decodes

  // Shared with stop() and health().
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stopped_ = false;
  SourceHealth health_;
  std::string last_drop_;
};

}  // namespace

std::unique_ptr<FrameSource> make_replay_source(const YAML::Node& section,
                                                const SourceContext& context) {
  return std::make_unique<ReplaySource>(parse_replay_settings(section, context), context.log);
}

}  // namespace startrack::plugins
