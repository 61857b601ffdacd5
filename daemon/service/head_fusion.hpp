#pragma once
// The daemon's fusion stage for a sensor of two heads or more (docs/operations.md, "Several
// heads"): each head's publisher thread hands its solved frame here and the heads are fused
// into one attitude of the base (core/attitude/fusion.hpp). The time alignment:
//   - the newest frame has a base reference (an INS on startrack/BaseAttitude): the newest
//     frame of every head fused at the newest frame's time, each turned at the INS's body rate
//     (its rate relative to NED plus the Earth's), no latency;
//   - else by interpolation through each head's own recent frames (the last kHistoryFrames of
//     each head, attitude::fuse_head_histories) at the time attitude::interpolation_fusion_utc_ns
//     picks: one frame period of the interpolated head late (docs/attitude.md, "In the daemon").
//     Every frame time the heads come to bracket is fused once, in time order.
// The fused sample carries yaw/pitch/roll like a single head's (docs/attitude.md, "Several
// heads: the fused attitude"). A head that is lost, late or blinded drops out with its reason
// and does not hold the interpolation time back (late: its newest frame unavailable, or more
// than kLateFramePeriods of its own frame period behind the newest frame of all); it rejoins
// with its next good frames.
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
#include "core/astro/site.hpp"
#include "core/attitude/base_attitude_series.hpp"
#include "core/attitude/fusion.hpp"
#include "daemon/config/settings.hpp"
#include "daemon/pipeline/pipeline.hpp"

namespace startrack::daemon {

class HeadFusion {
 public:
  explicit HeadFusion(const Settings& settings);

  // A head's frames kept for the interpolation (by time; 3 or 4 are used around the fusion
  // time, the rest are the margin for a head whose frames arrive late).
  static constexpr std::size_t kHistoryFrames = 6;
  // A head whose newest frame is this many of its own frame periods (the median spacing of its
  // kept frames) behind the newest frame of all no longer holds the interpolation time back.
  static constexpr double kLateFramePeriods = 1.5;

  enum class Alignment {
    kBaseReference,  // the heads' newest frames turned at the INS's rate to the newest's time
    kInterpolation,  // each head interpolated through its own frames (fuse_head_histories)
  };
  struct Result {
    attitude::FusedAttitude fused;
    std::uint64_t sequence = 0;  // +1 per fused sample
    Alignment alignment = Alignment::kInterpolation;
    // The fused attitude as a frame (sequence, time, conditions and base reference of the
    // frame at the fusion time; the solution the fusion's, with its local level): what the Attitude
    // and the ROS 2 Imu are made from, as a single head's frame.
    ProcessedFrame frame;
  };
  // Head `head` (index into settings.heads) solved `frame`. With an INS reference on the
  // newest frame: one fused sample, the newest frame of every head at the newest time seen.
  // Else the fused samples this frame completes (interpolation), oldest first: every frame
  // time after the last fused one up to the one interpolation_fusion_utc_ns picks (none when
  // the frame completes no new time; the last time again when it adds a head to it).
  std::vector<Result> on_frame(std::size_t head, const ProcessedFrame& frame);

  // A kept frame of a head: its observation for the fusion and the frame as solved.
  struct Kept {
    attitude::HeadObservation observation;
    ProcessedFrame frame;
  };

  // Each head's outcome in the last fusion, "zenith used, port stale" ("" before the first).
  std::string heads_status() const;
  std::uint64_t fused_valid() const;  // fused samples with an attitude since start

 private:
  std::vector<std::string> ids_;
  attitude::FusionOptions options_;
  mutable std::mutex mutex_;
  double base_rate_sigma_rad_s_ = 0.0;
  // The sample of `fused` (sequence, status, counters), its frame from the kept frames.
  Result make_result(const attitude::FusedAttitude& fused, Alignment alignment,
                     const ProcessedFrame& trigger);

  // Each head's last kHistoryFrames frames, oldest first.
  std::vector<std::deque<Kept>> history_;
  std::optional<std::int64_t> last_fused_utc_ns_;  // the newest fusion time published
  int last_heads_used_ = 0;                        // heads in that sample
  std::uint64_t sequence_ = 0;
  std::uint64_t valid_ = 0;
  std::string status_;
};

// The Attitude sample of a fusion ("" head, heads_used, reason naming every head that did
// not contribute): attitude_message of result.frame; latency from the fusion time to
// publication: `trigger`'s (the frame that caused it) plus its time after the fusion time.
dds::Attitude fused_attitude_message(const HeadFusion::Result& result,
                                     const ProcessedFrame& trigger, const std::string& sensor_id,
                                     std::size_t heads_configured);

// The body's inertial rate (base frame, what the fusion turns frames by) from an INS's
// reference: its rate relative to NED plus the Earth's rotation seen in the base
// (omega_e (cos lat, 0, -sin lat) in NED turned by the INS's attitude; without a site, the
// Earth's axis taken as ICRS z through base_from_icrs: 0.4 deg off the CIP in 2026, 5e-7
// rad/s). The transport rate of a moving ship (v / R, 1.6e-6 rad/s at 10 m/s) is left out.
// Its covariance: sigma_rad_s^2 per axis (fusion.base_rate_sigma_arcsec_s).
frames::AngularVelocity base_reference_rate(const attitude::BaseReference& base,
                                            const std::optional<astro::Site>& site,
                                            const Eigen::Matrix3d& base_from_icrs,
                                            double sigma_rad_s);

}  // namespace startrack::daemon
