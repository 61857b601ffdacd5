#pragma once
// startrackd's ROS 2 output (settings.ros2, docs/ros2.md), beside the native topics on the
// same participant:
//   rt<ns>/imu       sensor_msgs/Imu per frame with a local-level attitude (sensor-data QoS)
//   rt/diagnostics   diagnostic_msgs/DiagnosticArray per health period (default QoS)
// Frames: orientation of the base in REP-103's FLU body frame relative to ENU, covariance
// about the FLU axes (core/attitude/frames.hpp: ros_enu_from_flu); angular velocity from the
// previous frame when tracking (mean over the interval), else "not provided" (-1); no linear
// acceleration (-1). The stamp is the frame's mid-exposure time (UTC, as ROS time).
//
// Threads: publish_frame() from the pipeline's sink only, one call at a time (it keeps the
// previous frame for the angular velocity), publish_health() from the supervisor; the writers are
// thread-safe.

#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "adapters/dds/participant.hpp"
#include "adapters/dds/topic_traits.hpp"
#include "adapters/ros2/ros2_writers.hpp"
#include "daemon/config/settings.hpp"
#include "daemon/pipeline/pipeline.hpp"

namespace startrack::daemon {

// The previous frame's attitude, for the angular velocity of the next.
struct PreviousAttitude {
  std::uint64_t sequence = 0;
  std::int64_t utc_mid_exposure_ns = 0;
  Eigen::Matrix3d base_from_icrs = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d covariance_rad2 = Eigen::Matrix3d::Zero();
};

// Angular velocity is given only across this gap at most (a longer one is not a rate).
inline constexpr double kMaxRateGapS = 2.0;

// The Imu of a processed frame, nullopt when it has no local-level attitude. `previous`: the
// frame before (sequence - 1) with an attitude, or nullopt; the rate is given when this
// frame was tracked from it and the gap is at most kMaxRateGapS.
std::optional<ros2::ImuValues> imu_values_of(const ProcessedFrame& frame,
                                             const std::string& frame_id,
                                             const std::optional<PreviousAttitude>& previous);

// The DiagnosticStatus of one SensorHealth sample: level ERROR when the camera is lost or
// reconnecting, STALE when the source finished, WARN while connecting or when no frame
// solved over the last interval, else OK; its fields as key/values.
ros2::DiagnosticValues diagnostic_of(const dds::SensorHealth& health);

class Ros2Output {
 public:
  // Throws dds::DdsError when a topic or writer cannot be created.
  Ros2Output(const dds::Participant& participant, const Ros2Settings& settings);

  void publish_frame(const ProcessedFrame& frame);
  void publish_health(const dds::SensorHealth& health);

  const std::string& imu_dds_topic() const { return imu_.dds_topic(); }

 private:
  Ros2Settings settings_;
  ros2::ImuWriter imu_;
  ros2::DiagnosticsWriter diagnostics_;
  std::optional<PreviousAttitude> previous_;
  std::uint64_t write_errors_ = 0;
};

}  // namespace startrack::daemon
