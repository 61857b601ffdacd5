// The 'aravis' frame source: a GigE Vision camera through libaravis 0.8.
//
// Threads: next_frame() runs on the daemon's acquisition thread and only pops a buffer,
// copies it once into the frame and pushes it back. A supervisor thread opens the camera,
// retries with back-off while it is absent, and tears a lost camera's session down (which
// blocks for seconds in Aravis) so that the acquisition thread never waits on a dead camera.
#include "plugins/aravis/aravis_source.hpp"

#include <arv.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>

#include "core/astro/posix_time.hpp"
#include "core/common/input_error.hpp"
#include "plugins/aravis/aravis_settings.hpp"
#include "plugins/aravis/camera_session.hpp"
#include "plugins/aravis/frame_time.hpp"
#include "plugins/aravis/pixel_copy.hpp"

namespace startrack::plugins {
namespace {

using aravis::AravisSettings;
using aravis::CameraSession;
using aravis::CameraUnavailable;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const char* status_name(ArvBufferStatus status) {
  switch (status) {
    case ARV_BUFFER_STATUS_SUCCESS:
      return "success";
    case ARV_BUFFER_STATUS_CLEARED:
      return "cleared";
    case ARV_BUFFER_STATUS_TIMEOUT:
      return "timeout";
    case ARV_BUFFER_STATUS_MISSING_PACKETS:
      return "missing_packets";
    case ARV_BUFFER_STATUS_WRONG_PACKET_ID:
      return "wrong_packet_id";
    case ARV_BUFFER_STATUS_SIZE_MISMATCH:
      return "size_mismatch";
    case ARV_BUFFER_STATUS_FILLING:
      return "filling";
    case ARV_BUFFER_STATUS_ABORTED:
      return "aborted";
    default:
      return "unknown";
  }
}

std::string seconds(double value) {
  std::ostringstream text;
  text << value << " s";
  return text.str();
}

class AravisSource final : public FrameSource {
 public:
  AravisSource(AravisSettings settings, std::string key_path)
      : settings_(std::move(settings)), key_path_(std::move(key_path)) {
    // First attempt here, so that a camera that is present but cannot take the settings
    // fails the start with an InputError; an absent camera only means "keep trying".
    try {
      install(std::make_shared<CameraSession>(settings_, key_path_));
    } catch (const CameraUnavailable& e) {
      health_.state = CameraState::kConnecting;
      health_.detail = std::string("connecting: ") + e.what();
    }
    supervisor_ = std::thread([this] { supervise(); });
  }

  ~AravisSource() override {
    stop();
    if (supervisor_.joinable()) supervisor_.join();
    std::lock_guard lock(mutex_);
    // A session lost as the stop came (the supervisor ended before tearing it down): no
    // AcquisitionStop to a camera that is gone, whose GVCP retries would hold the exit.
    if (session_ && (lost_ || session_->control_lost())) session_->abandon();
    session_.reset();
  }

  std::string name() const override { return "aravis"; }

  std::optional<Frame> next_frame(std::chrono::milliseconds timeout) override {
    const auto deadline = Clock::now() + timeout;
    while (true) {
      std::shared_ptr<CameraSession> session;
      std::uint64_t generation = 0;
      {
        std::unique_lock lock(mutex_);
        cv_.wait_until(lock, deadline, [&] { return stopping_ || (session_ && !lost_); });
        if (stopping_ || !session_ || lost_) return std::nullopt;
        session = session_;
        generation = generation_;
      }
      if (generation != seen_generation_) {  // a new session: restart frame-id tracking
        seen_generation_ = generation;
        sequence_base_ = last_sequence_;
        last_frame_id_ = 0;
        last_buffer_ = Clock::now();
        next_trigger_ = Clock::now();
      }
      const auto now = Clock::now();
      if (settings_.trigger == aravis::TriggerMode::kSoftware && now >= next_trigger_) {
        session->software_trigger();
        next_trigger_ =
            now + (settings_.frame_rate_hz
                       ? std::chrono::duration_cast<Clock::duration>(
                             std::chrono::duration<double>(1.0 / *settings_.frame_rate_hz))
                       : Clock::duration::zero());
      }
      // Pop in slices of at most 100 ms so stop() and loss are noticed promptly.
      const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - now);
      const auto slice = std::clamp<std::int64_t>(left.count(), 1000, 100000);
      ArvBuffer* buffer = session->pop(static_cast<std::uint64_t>(slice));
      if (buffer == nullptr) {
        const double silent_s = std::chrono::duration<double>(Clock::now() - last_buffer_).count();
        if (silent_s > settings_.loss_timeout_s || session->control_lost()) {
          declare_lost(session, session->control_lost()
                                    ? std::string("GVCP control lost")
                                    : "no frame for " + seconds(silent_s) + " (loss_timeout_s " +
                                          seconds(settings_.loss_timeout_s) + ")");
          return std::nullopt;
        }
        if (Clock::now() >= deadline) return std::nullopt;
        continue;
      }
      last_buffer_ = Clock::now();
      auto frame = take(*session, buffer);
      session->push(buffer);
      if (frame) return frame;
      if (Clock::now() >= deadline) return std::nullopt;
    }
  }

  void stop() override {
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
      if (health_.state != CameraState::kLost) health_.state = CameraState::kFinished;
      health_.detail = "stopped";
    }
    cv_.notify_all();
  }

  SourceHealth health() const override {
    std::lock_guard lock(mutex_);
    SourceHealth copy = health_;
    if (session_ && !lost_) {
      for (const auto& [name, value] : session_->stream_statistics()) copy.other[name] = value;
    }
    return copy;
  }

 private:
  // Converts one popped buffer; nullopt (counted) when it carries no usable frame.
  std::optional<Frame> take(CameraSession& session, ArvBuffer* buffer) {
    const ArvBufferStatus status = arv_buffer_get_status(buffer);
    const auto frame_id = arv_buffer_get_frame_id(buffer);
    const auto tracked = track_sequence(frame_id);
    if (!tracked) return std::nullopt;  // a second buffer for a frame already counted
    const std::uint64_t sequence = *tracked;
    const auto& applied = session.applied();
    if (status != ARV_BUFFER_STATUS_SUCCESS) {
      std::lock_guard lock(mutex_);
      if (status == ARV_BUFFER_STATUS_MISSING_PACKETS) {
        ++health_.dropped_incomplete;
      } else if (status == ARV_BUFFER_STATUS_TIMEOUT) {
        ++health_.dropped_timeout;
      } else {
        ++health_.dropped_other;
      }
      ++health_.other[std::string("buffer_") + status_name(status)];
      return std::nullopt;
    }
    const ArvPixelFormat format = arv_buffer_get_image_pixel_format(buffer);
    const int width = arv_buffer_get_image_width(buffer);
    const int height = arv_buffer_get_image_height(buffer);
    size_t size = 0;
    const void* data = arv_buffer_get_image_data(buffer, &size);
    Frame frame;
    // The frame is on the host from here: the copy below is part of its latency.
    frame.received = Clock::now();
    frame.pixels = aravis::copy_pixels(data, size, width, height, format);
    frame.copy_s = std::chrono::duration<double>(Clock::now() - frame.received).count();
    if (frame.pixels.empty()) {
      std::lock_guard lock(mutex_);
      ++health_.dropped_other;
      ++health_.other[aravis::significant_bits_of(format) == 0 ? "unexpected_pixel_format"
                                                               : "short_payload"];
      return std::nullopt;
    }
    frame.source_sequence = sequence;
    frame.bit_depth = aravis::significant_bits_of(format);
    frame.exposure_s = applied.exposure_s;
    frame.gain = applied.gain;
    frame.origin = applied.camera_id;
    const double exposure = std::isnan(applied.exposure_s) ? 0.0 : applied.exposure_s;
    if (ptp_locked_.load()) {
      const auto device_ns = arv_buffer_get_timestamp(buffer);
      frame.utc_mid_exposure_ns =
          aravis::utc_mid_exposure_from_ptp(device_ns, exposure, tai_minus_utc_s_.load());
      frame.time_source = FrameTimeSource::kPtp;
      const double offset = ptp_offset_s_.load();
      frame.time_sigma_s = (std::isnan(offset) ? 0.0 : std::abs(offset)) + 1e-6;
    } else {
      frame.utc_mid_exposure_ns = aravis::utc_mid_exposure_from_host(
          arv_buffer_get_system_timestamp(buffer), exposure, settings_.transfer_delay_s);
      frame.time_source = FrameTimeSource::kHostCorrected;
      frame.time_sigma_s = settings_.host_time_sigma_s;
    }
    std::lock_guard lock(mutex_);
    ++health_.frames_delivered;
    return frame;
  }

  // Unwraps the 16-bit GVSP frame id (1..65535, then 1 again; any start) into the source
  // sequence and counts the ids that never arrived as any buffer (dropped_other,
  // "frame_id_gap"). A frame that completes late (waiting for its missing packets) arrives
  // after newer ones: it was counted as a gap when it was skipped, so it leaves the gaps
  // again. A second buffer for an id already seen (a stray late packet opens a new frame in
  // Aravis) is no frame of the camera: nullopt, counted as "duplicate_frame_id" only.
  std::optional<std::uint64_t> track_sequence(std::uint64_t frame_id) {
    std::lock_guard lock(mutex_);
    std::uint64_t sequence = 0;
    if (frame_id == 0 || frame_id > 65535) {
      sequence = ++last_sequence_;  // no usable id: count on
    } else if (last_frame_id_ == 0) {
      last_sequence_ = sequence_base_ + 1;  // first buffer of a session
      last_frame_id_ = frame_id;
      sequence = last_sequence_;
    } else {
      const auto diff =
          static_cast<std::int64_t>(frame_id) - static_cast<std::int64_t>(last_frame_id_);
      const auto forward = static_cast<std::uint64_t>(((diff % 65535) + 65535) % 65535);
      if (forward > 0 && forward < 32768) {
        add_gaps(forward - 1);
        last_sequence_ += forward;
        last_frame_id_ = frame_id;
        sequence = last_sequence_;
      } else {
        const std::uint64_t back = forward == 0 ? 0 : 65535 - forward;
        sequence = last_sequence_ - std::min(back, last_sequence_);
        if (back == 0 || std::find(recent_.begin(), recent_.end(), sequence) != recent_.end() ||
            sequence <= sequence_base_) {
          ++health_.other["duplicate_frame_id"];
          return std::nullopt;
        }
        auto& gaps = health_.other["frame_id_gap"];
        if (gaps > 0) {
          --gaps;
          --health_.dropped_other;
        }
        ++health_.other["late_frames"];
      }
    }
    recent_.push_back(sequence);
    if (recent_.size() > 256) recent_.pop_front();
    health_.other["last_sequence"] = last_sequence_;
    return sequence;
  }

  void add_gaps(std::uint64_t missing) {  // mutex_ held
    if (missing == 0) return;
    health_.dropped_other += missing;
    health_.other["frame_id_gap"] += missing;
  }

  void declare_lost(const std::shared_ptr<CameraSession>& session, const std::string& why) {
    {
      std::lock_guard lock(mutex_);
      if (session != session_ || lost_) return;
      lost_ = true;
      ++health_.camera_losses;
      if (!stopping_) health_.state = CameraState::kLost;
      health_.detail = "camera lost: " + why;
    }
    cv_.notify_all();
  }

  // Makes `session` the streaming one (caller: constructor or supervisor).
  void install(std::shared_ptr<CameraSession> session) {
    const auto& applied = session->applied();
    std::string detail = "streaming " + applied.camera_id + ": " + applied.pixel_format + " " +
                         std::to_string(applied.width) + "x" + std::to_string(applied.height);
    for (const auto& warning : applied.warnings) detail += "; warning: " + warning;
    update_ptp(*session);
    {
      std::lock_guard lock(mutex_);
      if (ever_connected_) ++health_.reconnections;
      ever_connected_ = true;
      session_ = std::move(session);
      lost_ = false;
      ++generation_;
      if (!stopping_) health_.state = CameraState::kStreaming;
      health_.detail = detail + time_detail_;
      health_.exposure_s = applied.exposure_s;
      health_.gain = applied.gain;
      health_.sensor_temperature_c = kNaN;
      health_.other["warnings"] = applied.warnings.size();
    }
    cv_.notify_all();
  }

  void update_ptp(CameraSession& session) {
    const auto& applied = session.applied();
    bool locked = false;
    std::string detail;
    if (settings_.time_mode != aravis::TimeMode::kHost && applied.ptp_enabled) {
      const std::string status = session.ptp_status();
      locked = status == "Slave";
      const auto now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                              std::chrono::system_clock::now().time_since_epoch())
                              .count();
      tai_minus_utc_s_ = astro::tai_minus_utc_s(astro::utc_from_posix_ns(now_ns));
      ptp_offset_s_ = session.ptp_offset_from_master_s();
      std::ostringstream text;
      text << "; time: PTP " << (status.empty() ? "status unknown" : status);
      if (locked) {
        text << ", utc = device timestamp - " << tai_minus_utc_s_.load()
             << " s (TAI-UTC) + exposure/2, sigma " << std::abs(ptp_offset_s_.load()) * 1e6 + 1.0
             << " us";
      } else {
        text << " (not a PTP slave): host time until it locks";
      }
      detail = text.str();
    } else {
      std::ostringstream text;
      text << "; time: host receive - " << settings_.transfer_delay_s
           << " s transfer - exposure/2, sigma " << settings_.host_time_sigma_s << " s";
      detail = text.str();
    }
    ptp_locked_ = locked;
    std::lock_guard lock(mutex_);
    time_detail_ = detail;
  }

  void supervise() {
    double backoff_s = settings_.reconnect_initial_s;
    auto next_ptp_check = Clock::now();
    std::unique_lock lock(mutex_);
    while (!stopping_) {
      if (session_ && !lost_) {
        cv_.wait_for(lock, std::chrono::milliseconds(200));
        if (session_ && !lost_ && session_->control_lost()) {
          // The heartbeat thread saw the camera go; let next_frame's pops end first.
          lost_ = true;
          ++health_.camera_losses;
          if (!stopping_) health_.state = CameraState::kLost;
          health_.detail = "camera lost: GVCP control lost";
        }
        if (session_ && !lost_ && Clock::now() >= next_ptp_check &&
            settings_.time_mode != aravis::TimeMode::kHost && session_->applied().ptp_enabled) {
          auto session = session_;
          lock.unlock();
          update_ptp(*session);
          lock.lock();
          next_ptp_check = Clock::now() + std::chrono::seconds(2);
        }
        continue;
      }
      if (session_) {
        // Lost: wait until the acquisition thread let go of it, then tear it down here.
        auto dead = std::move(session_);
        session_.reset();
        dead->abandon();  // no AcquisitionStop to a camera that is gone
        while (dead.use_count() > 1 && !stopping_)
          cv_.wait_for(lock, std::chrono::milliseconds(20));
        lock.unlock();
        dead.reset();  // blocks for seconds on a dead camera
        lock.lock();
        if (!stopping_) health_.state = CameraState::kReconnecting;
        backoff_s = settings_.reconnect_initial_s;
        continue;
      }
      lock.unlock();
      std::string failure;
      bool config_error = false;
      try {
        install(std::make_shared<CameraSession>(settings_, key_path_));
        backoff_s = settings_.reconnect_initial_s;
      } catch (const CameraUnavailable& e) {
        failure = e.what();
      } catch (const InputError& e) {
        failure = e.what();
        config_error = true;
      }
      lock.lock();
      if (failure.empty()) continue;
      if (config_error) ++health_.other["config_errors"];
      ++health_.other["connect_attempts_failed"];
      health_.detail = std::string(config_error ? "camera refuses the settings: " : "") + failure +
                       "; retry in " + seconds(backoff_s);
      cv_.wait_for(lock, std::chrono::duration<double>(backoff_s), [&] { return stopping_; });
      backoff_s = std::min(backoff_s * 2.0, settings_.reconnect_max_s);
    }
  }

  const AravisSettings settings_;
  const std::string key_path_;

  mutable std::mutex mutex_;  // guards everything down to time_detail_
  std::condition_variable cv_;
  std::shared_ptr<CameraSession> session_;
  std::uint64_t generation_ = 0;  // +1 per installed session
  bool lost_ = false;
  bool stopping_ = false;
  bool ever_connected_ = false;
  SourceHealth health_;
  std::string time_detail_;
  std::deque<std::uint64_t> recent_;  // sequences of the last 256 buffers

  std::atomic<bool> ptp_locked_{false};
  std::atomic<double> tai_minus_utc_s_{37.0};
  std::atomic<double> ptp_offset_s_{kNaN};

  // Acquisition thread only.
  std::uint64_t seen_generation_ = 0;
  std::uint64_t sequence_base_ = 0;
  std::uint64_t last_sequence_ = 0;
  std::uint64_t last_frame_id_ = 0;
  Clock::time_point last_buffer_ = Clock::now();
  Clock::time_point next_trigger_ = Clock::now();

  std::thread supervisor_;
};

}  // namespace

std::unique_ptr<FrameSource> make_aravis_source(const YAML::Node& section,
                                                const SourceContext& context) {
  auto settings = aravis::parse_aravis_settings(section, context);
  return std::make_unique<AravisSource>(std::move(settings), context.key_path);
}

}  // namespace startrack::plugins
