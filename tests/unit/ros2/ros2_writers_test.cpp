// The ROS 2 writers read back by a Cyclone reader of the same generated types, in-process on
// loopback: every Imu field in place, strings and sequences of the DiagnosticArray intact,
// and the topics, type names and QoS as ROS 2's rmw layers use them.
#include "adapters/ros2/ros2_writers.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>

#include "core/common/input_error.hpp"
#include "diagnostic_msgs/msg/dds_/DiagnosticArray_.h"
#include "sensor_msgs/msg/dds_/Imu_.h"
#include "tests/unit/dds/test_domain.hpp"

namespace startrack::ros2 {
namespace {

using namespace std::chrono_literals;

// A reader on `topic_name` of `descriptor` with `qos`, taking one sample within 10 s.
template <typename T>
class OneSampleReader {
 public:
  OneSampleReader(const dds::Participant& p, const dds_topic_descriptor_t* descriptor,
                  const std::string& topic_name, const dds::Qos& qos)
      : topic_(dds_create_topic(p.handle(), descriptor, topic_name.c_str(), qos.get(), nullptr)),
        reader_(dds_create_reader(p.handle(), topic_.handle(), qos.get(), nullptr)) {}
  bool matched(dds_entity_t writer) const {
    const auto end = std::chrono::steady_clock::now() + 10s;
    while (std::chrono::steady_clock::now() < end) {
      dds_publication_matched_status_t s;
      if (dds_get_publication_matched_status(writer, &s) == 0 && s.current_count > 0) return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  }
  // Calls `check` on the first valid sample taken within 10 s; false when none came.
  template <typename Check>
  bool take_one(Check check) {
    const auto end = std::chrono::steady_clock::now() + 10s;
    while (std::chrono::steady_clock::now() < end) {
      void* buffer[1] = {nullptr};
      dds_sample_info_t info;
      const dds_return_t n = dds_take(reader_.handle(), buffer, &info, 1, 1);
      if (n > 0) {
        const bool valid = info.valid_data;
        if (valid) check(*static_cast<const T*>(buffer[0]));
        dds_return_loan(reader_.handle(), buffer, n);
        if (valid) return true;
      }
      std::this_thread::sleep_for(10ms);
    }
    return false;
  }

 private:
  dds::Entity topic_;
  dds::Entity reader_;
};

TEST(Ros2Writers, ImuArrivesFieldForFieldOnItsRtTopic) {
  dds::Participant p(dds::test::own_domain_id());  // tests/unit/dds's rule: a domain of its own
  ImuWriter writer(p, "/unit_ros2/startrack/imu");
  EXPECT_EQ(writer.dds_topic(), "rt/unit_ros2/startrack/imu");
  OneSampleReader<sensor_msgs_msg_dds__Imu_> reader(p, &sensor_msgs_msg_dds__Imu__desc,
                                                    writer.dds_topic(), sensor_data_qos());
  ASSERT_TRUE(reader.matched(writer.handle()));
  ImuValues v;
  v.stamp_utc_posix_ns = 1'797'170'406'250'000'001;
  v.frame_id = "unit_base";
  v.orientation_xyzw = {0.1, -0.2, 0.3, 0.9273618495495704};
  for (std::size_t i = 0; i < 9; ++i)
    v.orientation_covariance[i] = 1e-10 * (1.0 + static_cast<double>(i));
  v.angular_velocity_rad_s = {0.01, -0.02, 0.03};
  v.angular_velocity_covariance = {4e-9, 1e-10, 0, 1e-10, 5e-9, 0, 0, 0, 6e-9};
  writer.write(v);
  EXPECT_TRUE(reader.take_one([&](const sensor_msgs_msg_dds__Imu_& m) {
    EXPECT_EQ(m.header_.stamp_.sec_, 1'797'170'406);
    EXPECT_EQ(m.header_.stamp_.nanosec_, 250'000'001U);
    EXPECT_STREQ(m.header_.frame_id_, "unit_base");
    EXPECT_EQ(m.orientation_.x_, 0.1);
    EXPECT_EQ(m.orientation_.y_, -0.2);
    EXPECT_EQ(m.orientation_.z_, 0.3);
    EXPECT_EQ(m.orientation_.w_, 0.9273618495495704);
    for (std::size_t i = 0; i < 9; ++i) {
      EXPECT_EQ(m.orientation_covariance_[i], v.orientation_covariance[i]);
      EXPECT_EQ(m.angular_velocity_covariance_[i], v.angular_velocity_covariance[i]);
    }
    EXPECT_EQ(m.angular_velocity_.z_, 0.03);
    EXPECT_EQ(m.linear_acceleration_covariance_[0], -1.0);  // the default: not provided
  }));
  EXPECT_THROW(ImuWriter(p, "imu"), InputError);  // not fully qualified
}

TEST(Ros2Writers, DiagnosticArrayKeepsItsStatusesAndValues) {
  dds::Participant p(dds::test::own_domain_id());  // tests/unit/dds's rule: a domain of its own
  DiagnosticsWriter writer(p, "/unit_ros2/diagnostics");
  OneSampleReader<diagnostic_msgs_msg_dds__DiagnosticArray_> reader(
      p, &diagnostic_msgs_msg_dds__DiagnosticArray__desc, writer.dds_topic(), default_qos());
  ASSERT_TRUE(reader.matched(writer.handle()));
  DiagnosticValues a;
  a.level = DiagnosticValues::kWarn;
  a.name = "startrack: unit";
  a.message = "no valid attitude over the last interval";
  a.hardware_id = "unit";
  a.values = {{"frames_received", "12"}, {"solve_rate_hz", "0"}};
  DiagnosticValues b;
  b.level = DiagnosticValues::kOk;
  b.name = "other";
  writer.write(1'797'170'406'000'000'000, {a, b});
  EXPECT_TRUE(reader.take_one([&](const diagnostic_msgs_msg_dds__DiagnosticArray_& m) {
    EXPECT_EQ(m.header_.stamp_.sec_, 1'797'170'406);
    EXPECT_STREQ(m.header_.frame_id_, "");
    ASSERT_EQ(m.status_._length, 2U);
    const auto& s = m.status_._buffer[0];
    EXPECT_EQ(s.level_, 1);  // DiagnosticStatus WARN
    EXPECT_STREQ(s.name_, "startrack: unit");
    EXPECT_STREQ(s.message_, "no valid attitude over the last interval");
    EXPECT_STREQ(s.hardware_id_, "unit");
    ASSERT_EQ(s.values_._length, 2U);
    EXPECT_STREQ(s.values_._buffer[1].key_, "solve_rate_hz");
    EXPECT_STREQ(s.values_._buffer[1].value_, "0");
    EXPECT_EQ(m.status_._buffer[1].values_._length, 0U);
  }));
}

}  // namespace
}  // namespace startrack::ros2
