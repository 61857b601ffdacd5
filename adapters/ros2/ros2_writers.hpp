#pragma once
// Writers of ROS 2 messages on the Cyclone DDS C API: sensor_msgs/msg/Imu and
// diagnostic_msgs/msg/DiagnosticArray, as a ROS 2 node (rmw_cyclonedds_cpp or
// rmw_fastrtps_cpp) reads them: type names "sensor_msgs::msg::dds_::Imu_" and
// "diagnostic_msgs::msg::dds_::DiagnosticArray_", DDS topics "rt" + the ROS topic name.
//
// QoS (rmw/qos_profiles.h):
//   Imu              rmw_qos_profile_sensor_data: best effort, volatile, keep last 5
//   DiagnosticArray  rmw_qos_profile_default:     reliable, volatile, keep last 10
// Topic, writer and ROS subscribers alike; `ros2 topic echo` with its default QoS matches both.
//
// The message content (frames, units, -1 for "not provided") is the caller's; these classes
// only put the values on the wire. Declare the Participant first (destruction runs the other
// way). write() is thread-safe (Cyclone's dds_write). Errors throw dds::DdsError.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "adapters/dds/entity.hpp"
#include "adapters/dds/participant.hpp"
#include "adapters/dds/qos.hpp"

namespace startrack::ros2 {

inline constexpr std::int32_t kSensorDataDepth = 5;  // rmw_qos_profile_sensor_data
inline constexpr std::int32_t kDefaultDepth = 10;    // rmw_qos_profile_default

dds::Qos sensor_data_qos();
dds::Qos default_qos();

// builtin_interfaces/Time of a UTC POSIX time (ROS time: seconds since 1970 without leap
// seconds; nanosec in [0, 1e9)). Throws InputError when the seconds do not fit int32 (2038).
struct RosTime {
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
};
RosTime ros_time_of(std::int64_t utc_posix_ns);

// The values of one sensor_msgs/Imu (geometry_msgs quaternion order x, y, z, w; covariances
// row-major; element 0 = -1 means "not provided", per Imu.msg).
struct ImuValues {
  std::int64_t stamp_utc_posix_ns = 0;
  std::string frame_id;
  std::array<double, 4> orientation_xyzw{0.0, 0.0, 0.0, 1.0};
  std::array<double, 9> orientation_covariance{};
  std::array<double, 3> angular_velocity_rad_s{};
  std::array<double, 9> angular_velocity_covariance{-1.0};
  std::array<double, 3> linear_acceleration_m_s2{};
  std::array<double, 9> linear_acceleration_covariance{-1.0};
};

// One diagnostic_msgs/DiagnosticStatus (level: DiagnosticStatus OK 0, WARN 1, ERROR 2, STALE 3).
struct DiagnosticValues {
  enum Level : std::uint8_t { kOk = 0, kWarn = 1, kError = 2, kStale = 3 };
  Level level = kOk;
  std::string name;
  std::string message;
  std::string hardware_id;
  std::vector<std::pair<std::string, std::string>> values;
};

class ImuWriter {
 public:
  // `ros_topic`: a fully qualified ROS name (ros_names.hpp), checked; InputError otherwise.
  ImuWriter(const dds::Participant& participant, const std::string& ros_topic);
  void write(const ImuValues& values);
  const std::string& dds_topic() const { return dds_topic_; }
  dds_entity_t handle() const { return writer_.handle(); }

 private:
  std::string dds_topic_;
  dds::Entity topic_;
  dds::Entity writer_;
};

class DiagnosticsWriter {
 public:
  explicit DiagnosticsWriter(const dds::Participant& participant,
                             const std::string& ros_topic = "/diagnostics");
  void write(std::int64_t stamp_utc_posix_ns, const std::vector<DiagnosticValues>& statuses);
  const std::string& dds_topic() const { return dds_topic_; }
  dds_entity_t handle() const { return writer_.handle(); }

 private:
  std::string dds_topic_;
  dds::Entity topic_;
  dds::Entity writer_;
};

}  // namespace startrack::ros2
