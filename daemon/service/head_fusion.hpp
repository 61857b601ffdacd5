#pragma once
// The daemon's fusion stage for a sensor of two heads or more (docs/operations.md, "Several
// heads"): each head's publisher thread hands its solved frame here; the newest frame of
// every head is fused into one attitude of the base (core/attitude/fusion.hpp) at the time of
// the newest frame, the body rate for the time alignment coming from the base reference (an
// INS on startrack/BaseAttitude: its rate relative to NED plus the Earth's) when the newest
// frame has one, else from the track of the last fused attitudes (attitude::mean_rate_between).
// The fused sample carries yaw/pitch/roll like a single head's (docs/attitude.md, "Several
// heads: the fused attitude"). A head that is lost, late or blinded drops out with its reason;
// it rejoins with its next good frame.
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

  enum class RateSource { kNone, kBaseReference, kTrack };
  struct Result {
    attitude::FusedAttitude fused;
    std::uint64_t sequence = 0;                  // +1 per fused sample
    RateSource rate_source = RateSource::kNone;  // where the alignment's body rate came from
    // The fused attitude as a frame (sequence, time, conditions and base reference of the
    // newest frame; the solution the fusion's, with its local level): what the Attitude and
    // the ROS 2 Imu are made from, as a single head's frame.
    ProcessedFrame frame;
  };
  // Head `head` (index into settings.heads) solved `frame`: fuses the newest frame of every
  // head at this frame's time (or the newest time seen, when the frame arrives late).
  Result on_frame(std::size_t head, const ProcessedFrame& frame);

  // Each head's outcome in the last fusion, "zenith used, port stale" ("" before the first).
  std::string heads_status() const;
  std::uint64_t fused_valid() const;  // fused samples with an attitude since start

 private:
  std::vector<std::string> ids_;
  attitude::FusionOptions options_;
  mutable std::mutex mutex_;
  double base_rate_sigma_rad_s_ = 0.0;
  std::vector<std::optional<attitude::HeadObservation>> latest_;
  std::vector<std::optional<ProcessedFrame>> frames_;  // each head's newest, as solved
  std::deque<attitude::TimedAttitude> track_;  // the last valid fused attitudes, oldest first
  std::uint64_t sequence_ = 0;
  std::uint64_t valid_ = 0;
  std::string status_;
};

// The Attitude sample of a fusion ("" head, heads_used, reason naming every head that did
// not contribute): attitude_message of result.frame; latency from `trigger`, the frame that
// caused it.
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
