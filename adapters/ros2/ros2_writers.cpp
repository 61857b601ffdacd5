#include "adapters/ros2/ros2_writers.hpp"

#include <limits>

#include "adapters/dds/dds_error.hpp"
#include "adapters/ros2/ros_names.hpp"
#include "core/common/input_error.hpp"
#include "diagnostic_msgs/msg/dds_/DiagnosticArray_.h"
#include "sensor_msgs/msg/dds_/Imu_.h"

namespace startrack::ros2 {
namespace {

std::string checked_dds_topic(const std::string& ros_topic) {
  if (const std::string problem = topic_name_problem(ros_topic); !problem.empty()) {
    throw InputError("ROS 2 topic name '" + ros_topic + "': " + problem);
  }
  return dds_topic_of(ros_topic);
}

dds_entity_t create_topic(const dds::Participant& p, const dds_topic_descriptor_t* descriptor,
                          const std::string& name, const dds::Qos& qos) {
  return dds::check(dds_create_topic(p.handle(), descriptor, name.c_str(), qos.get(), nullptr),
                    "dds_create_topic(" + name + ")");
}

dds_entity_t create_writer(const dds::Participant& p, dds_entity_t topic, const std::string& name,
                           const dds::Qos& qos) {
  return dds::check(dds_create_writer(p.handle(), topic, qos.get(), nullptr),
                    "dds_create_writer(" + name + ")");
}

// The C mapping's unbounded strings are char*; dds_write only reads them.
char* c_text(const std::string& s) {
  return const_cast<char*>(s.c_str());
}

std_msgs_msg_dds__Header_ header_of(std::int64_t stamp_utc_posix_ns, const std::string& frame_id) {
  const RosTime t = ros_time_of(stamp_utc_posix_ns);
  std_msgs_msg_dds__Header_ h{};
  h.stamp_.sec_ = t.sec;
  h.stamp_.nanosec_ = t.nanosec;
  h.frame_id_ = c_text(frame_id);
  return h;
}

}  // namespace

dds::Qos sensor_data_qos() {
  dds::Qos q;
  dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, kSensorDataDepth);
  return q;
}

dds::Qos default_qos() {
  dds::Qos q;
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, dds::kReliableMaxBlocking);
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, kDefaultDepth);
  return q;
}

RosTime ros_time_of(std::int64_t utc_posix_ns) {
  constexpr std::int64_t kNsPerS = 1'000'000'000;
  std::int64_t sec = utc_posix_ns / kNsPerS;
  std::int64_t ns = utc_posix_ns % kNsPerS;
  if (ns < 0) {
    ns += kNsPerS;
    sec -= 1;
  }
  if (sec < std::numeric_limits<std::int32_t>::min() ||
      sec > std::numeric_limits<std::int32_t>::max()) {
    throw InputError("time " + std::to_string(utc_posix_ns) +
                     " ns (UTC POSIX) does not fit builtin_interfaces/Time's int32 seconds");
  }
  return {static_cast<std::int32_t>(sec), static_cast<std::uint32_t>(ns)};
}

ImuWriter::ImuWriter(const dds::Participant& participant, const std::string& ros_topic)
    : dds_topic_(checked_dds_topic(ros_topic)),
      topic_(create_topic(participant, &sensor_msgs_msg_dds__Imu__desc, dds_topic_,
                          sensor_data_qos())),
      writer_(create_writer(participant, topic_.handle(), dds_topic_, sensor_data_qos())) {}

void ImuWriter::write(const ImuValues& v) {
  sensor_msgs_msg_dds__Imu_ m{};
  m.header_ = header_of(v.stamp_utc_posix_ns, v.frame_id);
  m.orientation_.x_ = v.orientation_xyzw[0];
  m.orientation_.y_ = v.orientation_xyzw[1];
  m.orientation_.z_ = v.orientation_xyzw[2];
  m.orientation_.w_ = v.orientation_xyzw[3];
  m.angular_velocity_.x_ = v.angular_velocity_rad_s[0];
  m.angular_velocity_.y_ = v.angular_velocity_rad_s[1];
  m.angular_velocity_.z_ = v.angular_velocity_rad_s[2];
  m.linear_acceleration_.x_ = v.linear_acceleration_m_s2[0];
  m.linear_acceleration_.y_ = v.linear_acceleration_m_s2[1];
  m.linear_acceleration_.z_ = v.linear_acceleration_m_s2[2];
  for (std::size_t i = 0; i < 9; ++i) {
    m.orientation_covariance_[i] = v.orientation_covariance[i];
    m.angular_velocity_covariance_[i] = v.angular_velocity_covariance[i];
    m.linear_acceleration_covariance_[i] = v.linear_acceleration_covariance[i];
  }
  dds::check(dds_write(writer_.handle(), &m), "dds_write(" + dds_topic_ + ")");
}

DiagnosticsWriter::DiagnosticsWriter(const dds::Participant& participant,
                                     const std::string& ros_topic)
    : dds_topic_(checked_dds_topic(ros_topic)),
      topic_(create_topic(participant, &diagnostic_msgs_msg_dds__DiagnosticArray__desc, dds_topic_,
                          default_qos())),
      writer_(create_writer(participant, topic_.handle(), dds_topic_, default_qos())) {}

void DiagnosticsWriter::write(std::int64_t stamp_utc_posix_ns,
                              const std::vector<DiagnosticValues>& statuses) {
  // The sample points into `statuses` and these buffers; dds_write serialises before it
  // returns, so nothing here outlives the call.
  const std::string no_frame;
  std::vector<diagnostic_msgs_msg_dds__DiagnosticStatus_> status(statuses.size());
  std::vector<std::vector<diagnostic_msgs_msg_dds__KeyValue_>> values(statuses.size());
  for (std::size_t i = 0; i < statuses.size(); ++i) {
    const DiagnosticValues& s = statuses[i];
    for (const auto& [key, value] : s.values) {
      values[i].push_back({c_text(key), c_text(value)});
    }
    auto& d = status[i];
    d.level_ = s.level;
    d.name_ = c_text(s.name);
    d.message_ = c_text(s.message);
    d.hardware_id_ = c_text(s.hardware_id);
    d.values_._length = d.values_._maximum = static_cast<std::uint32_t>(values[i].size());
    d.values_._buffer = values[i].data();
    d.values_._release = false;
  }
  diagnostic_msgs_msg_dds__DiagnosticArray_ m{};
  m.header_ = header_of(stamp_utc_posix_ns, no_frame);
  m.status_._length = m.status_._maximum = static_cast<std::uint32_t>(status.size());
  m.status_._buffer = status.data();
  m.status_._release = false;
  dds::check(dds_write(writer_.handle(), &m), "dds_write(" + dds_topic_ + ")");
}

}  // namespace startrack::ros2
