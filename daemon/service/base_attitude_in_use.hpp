#pragma once
// The base reference in use: BaseAttitude samples from DDS (base_attitude.from_dds) for this
// daemon's base (base_attitude.base_id, default the sensor id) and source (base_attitude.source,
// "" = any) in one attitude::BaseAttitudeSeries, and the reference interpolated from it at each
// frame's mid-exposure. Written by its own wire thread (offer), read by the workers (at), once
// per frame.
//
// A sample is judged by the series (core/attitude/base_attitude_series.hpp): non-finite, not a
// rotation, a sigma <= 0, late or duplicate, stamped ahead of the daemon's UTC clock by more
// than base_attitude.max_future_s. Each refusal is counted per reason and logged when its reason
// first happens, then at most once a minute with the count since (a flood of bad samples does
// not flood the log). A frame without a reference (no sample yet, stale, a gap, beyond the
// newest, before the oldest) is counted and logged the same way per reason; the attitude then
// says why.
//
// A frame is often solved before the INS sample after its mid-exposure has arrived (the INS
// writes at 50-200 Hz, a frame is taken at once): at() waits up to base_attitude.wait_s for
// it while the stream is alive (its newest sample within max_age_s of the frame), then
// answers with what it has. A dead stream costs a frame no wait.

#include <array>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

#include "adapters/dds/topic_traits.hpp"
#include "core/attitude/base_attitude_series.hpp"
#include "daemon/config/settings.hpp"

namespace startrack::daemon {

// The reference for one frame, or why there is none.
struct BaseChoice {
  std::optional<attitude::BaseReference> reference;
  std::string why_none;  // empty when a reference is given or none is configured
};

class BaseAttitudeInUse {
 public:
  using UtcClock = std::function<std::int64_t()>;            // UTC now, POSIX ns
  using WarnSink = std::function<void(const std::string&)>;  // one log line (a warning)

  // Keeps a reference to `settings`. `utc_now_ns` defaults to the system clock, `warn` to the
  // daemon's log (spdlog); tests give their own.
  explicit BaseAttitudeInUse(const Settings& settings, UtcClock utc_now_ns = {},
                             WarnSink warn = {});

  bool enabled() const { return settings_.base_attitude.from_dds; }
  const std::string& base_id() const { return base_id_; }

  // One BaseAttitude from the wire (the wire thread). Another base's, or another source's when
  // base_attitude.source is set, is ignored.
  void offer(const dds::BaseAttitude& message);

  // The reference at `utc_ns` (a frame's mid-exposure), waiting as above (any thread).
  BaseChoice at(std::int64_t utc_ns);

  // The samples smoothed over +-half_window_s about `utc_ns` (the calibration's base
  // reference, attitude::BaseAttitudeSeries::smoothed_at); nullopt when the series has none
  // for it (no wait, not counted: the frame's own reference from at() stands). Any thread.
  std::optional<attitude::BaseReference> smoothed(std::int64_t utc_ns, double half_window_s) const;

  struct Counters {
    std::uint64_t accepted = 0;
    // Indexed by attitude::SampleRefusal / LookupRefusal (kNone unused).
    std::array<std::uint64_t, 6> refused{};
    std::array<std::uint64_t, 6> missing{};
  };
  Counters counters() const;

 private:
  struct ReasonLog {
    std::uint64_t unlogged = 0;       // lines held back since the last one for this reason
    std::int64_t last_logged_ns = 0;  // clock of the last line
  };
  // The first line of a reason (count 1), then at most one a minute with the count since.
  void log_limited(ReasonLog& log, std::uint64_t count, const std::string& what,
                   const std::string& reason, std::int64_t now_ns);  // mutex held

  const Settings& settings_;
  const std::string base_id_;
  UtcClock utc_now_ns_;
  WarnSink warn_;
  mutable std::mutex mutex_;
  std::condition_variable arrived_;
  attitude::BaseAttitudeSeries series_;
  Counters counters_;
  std::array<ReasonLog, 6> refusal_logs_{};
  std::array<ReasonLog, 6> missing_logs_{};
};

// The counters into SensorHealth's base_samples_accepted, base_refused_* and base_missing_*.
void set_base_attitude_counts(dds::SensorHealth& health, const BaseAttitudeInUse::Counters& c);

// The series limits of the settings.
attitude::BaseAttitudeLimits base_attitude_limits(const BaseAttitudeSettings& settings);

}  // namespace startrack::daemon
