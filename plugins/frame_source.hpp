#pragma once
// The one narrow interface every frame source implements (sim, replay, aravis), in the
// manner of libcamera's pipeline handlers: the daemon knows only this header and the
// registry below; each plugin parses and validates its own section of the configuration.
//
// Threading: next_frame() is called from ONE acquisition thread of the daemon; stop() and
// health() may be called from any other thread at any time.

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "core/image/image.hpp"

namespace startrack::plugins {

// Where a frame's time came from (mirrors startrack::FrameTimeSource of idl/startrack.idl).
enum class FrameTimeSource { kSimulated, kPtp, kHostCorrected, kFile };
const char* to_string(FrameTimeSource source);

// What a frame is besides its pixels: it travels as one value from the source to the
// publisher (daemon/pipeline ProcessedFrame carries it after the pixels are released).
struct FrameInfo {
  // The source's frame counter, +1 per frame the source produced, including frames it then
  // lost (so a gap here is a counted loss, never a silent one).
  std::uint64_t source_sequence = 0;
  // Mid-exposure time, UTC as POSIX nanoseconds, and its 1-sigma uncertainty.
  std::int64_t utc_mid_exposure_ns = 0;
  FrameTimeSource time_source = FrameTimeSource::kHostCorrected;
  double time_sigma_s = 0.0;
  // When the frame reached the host (CLOCK_MONOTONIC), for latency and drop decisions.
  std::chrono::steady_clock::time_point received;
  double exposure_s = 0.0;  // NaN when unknown
  double gain = 0.0;        // NaN when unknown
  std::string origin;       // file name, camera id or "sim": for messages
  // Seconds spent copying the pixels out of the camera buffer after `received` (0 when the
  // source has nothing to copy on the frame's path, e.g. replay reads its file beforehand).
  double copy_s = 0.0;
};

// The metadata (FrameInfo, as a base so sources fill its fields directly) and the pixels.
struct Frame : FrameInfo {
  image::Image pixels;  // 8- or 16-bit, row-major, (0,0) = first pixel; owned by the frame
  int bit_depth = 16;   // significant bits (8, 10, 12, 14, 16)

  const FrameInfo& info() const { return *this; }
};

enum class CameraState { kConnecting, kStreaming, kLost, kReconnecting, kFinished };
const char* to_string(CameraState state);

// Counters a source keeps (monotonic since start) and its current state.
struct SourceHealth {
  CameraState state = CameraState::kConnecting;
  std::string detail;                    // last error or status line, human readable
  std::uint64_t frames_delivered = 0;    // returned by next_frame()
  std::uint64_t dropped_incomplete = 0;  // buffers with missing packets
  std::uint64_t dropped_timeout = 0;     // buffers timed out
  std::uint64_t dropped_other = 0;       // size mismatch, aborted, unreadable file, ...
  std::uint64_t camera_losses = 0;
  std::uint64_t reconnections = 0;
  double exposure_s = 0.0;                     // NaN when unknown
  double gain = 0.0;                           // NaN when unknown
  double sensor_temperature_c = 0.0;           // NaN when unknown
  std::map<std::string, std::uint64_t> other;  // source-specific counters, by name
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual std::string name() const = 0;  // "sim", "replay", "aravis"

  // Waits up to `timeout` for the next frame. nullopt on timeout, while the camera is lost
  // or reconnecting, after stop(), or at the end of a replay (then state() is kFinished).
  // Never throws for camera or file trouble: it counts it and reports it in health().
  virtual std::optional<Frame> next_frame(std::chrono::milliseconds timeout) = 0;

  // Makes a blocked next_frame() return soon and every later call return nullopt at once.
  virtual void stop() = 0;

  virtual SourceHealth health() const = 0;
};

// A line a plugin wants in the daemon's log (a file skipped, ...): plugins stay free of the
// daemon's logging library. Called from the plugin's own threads (acquisition, supervisor):
// the sink must be thread-safe. An empty sink drops the line (the counters in health() and
// its detail still tell).
enum class LogLevel { kInfo, kWarn };
using LogSink = std::function<void(LogLevel level, const std::string& line)>;

// What a plugin gets besides its own configuration section.
struct SourceContext {
  std::string key_path;     // of the section in the daemon's config, e.g. "source.sim", for errors
  std::string config_dir;   // folder of the config file, to resolve relative paths
  std::string state_dir;    // state directory (catalog, pattern database, calibrations)
  std::string source_name;  // the configuration file the section came from, for errors
  LogSink log = {};         // the daemon's log
};

// Builds a source from its configuration section. Throws startrack::InputError naming the
// key path and the bad value for any invalid setting (before any thread or socket starts).
using SourceFactory =
    std::function<std::unique_ptr<FrameSource>(const YAML::Node& section, const SourceContext&)>;

// The compiled-in plugins by name (their names in order: plugins/registry.hpp).
const std::map<std::string, SourceFactory>& source_registry();

// Throws InputError naming `type` and the known names when it is not registered.
std::unique_ptr<FrameSource> make_source(const std::string& type, const YAML::Node& section,
                                         const SourceContext& context);

}  // namespace startrack::plugins
