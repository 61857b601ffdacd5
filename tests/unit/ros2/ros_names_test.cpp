// ROS 2 names as rmw_validate_full_topic_name / rmw_validate_namespace judge them (the cases
// of rmw's own tests), tf2 frame ids, and the rt/ prefix of the DDS topic.
#include "adapters/ros2/ros_names.hpp"

#include <gtest/gtest.h>

#include <string>

#include "adapters/ros2/ros2_writers.hpp"
#include "core/common/input_error.hpp"

namespace startrack::ros2 {
namespace {

TEST(RosNames, TopicNamesFollowRmwRules) {
  EXPECT_EQ(topic_name_problem("/startrack/imu"), "");
  EXPECT_EQ(topic_name_problem("/diagnostics"), "");
  EXPECT_EQ(topic_name_problem("/a_b/C9"), "");
  EXPECT_NE(topic_name_problem(""), "");
  EXPECT_NE(topic_name_problem("/"), "");              // a topic needs a name
  EXPECT_NE(topic_name_problem("startrack/imu"), "");  // not fully qualified
  EXPECT_NE(topic_name_problem("/startrack/"), "");
  EXPECT_NE(topic_name_problem("/star track"), "");
  EXPECT_NE(topic_name_problem("/star-track"), "");
  EXPECT_NE(topic_name_problem("/a//b"), "");
  EXPECT_NE(topic_name_problem("/9starts_with_number"), "");
  EXPECT_NE(topic_name_problem("/starts/42with/number"), "");
  EXPECT_EQ(topic_name_problem("/" + std::string(kMaxTopicNameLength - 1, 'a')), "");
  EXPECT_NE(topic_name_problem("/" + std::string(kMaxTopicNameLength, 'a')), "");
}

TEST(RosNames, NamespacesAllowTheRoot) {
  EXPECT_EQ(namespace_problem("/"), "");
  EXPECT_EQ(namespace_problem("/ship/startrack"), "");
  EXPECT_NE(namespace_problem("ship"), "");
  EXPECT_NE(namespace_problem("/ship/"), "");
}

TEST(RosNames, FrameIdsHaveNoLeadingSlash) {
  EXPECT_EQ(frame_id_problem("startrack_base"), "");
  EXPECT_EQ(frame_id_problem("mast/startrack"), "");
  EXPECT_NE(frame_id_problem("/startrack_base"), "");
  EXPECT_NE(frame_id_problem(""), "");
  EXPECT_NE(frame_id_problem("base link"), "");
}

TEST(RosNames, QualifiedNamesAndDdsTopics) {
  EXPECT_EQ(qualified_name("/", "imu"), "/imu");
  EXPECT_EQ(qualified_name("/ship/startrack", "imu"), "/ship/startrack/imu");
  EXPECT_EQ(dds_topic_of("/ship/startrack/imu"), "rt/ship/startrack/imu");
  EXPECT_EQ(dds_topic_of("/diagnostics"), "rt/diagnostics");
}

TEST(RosTime, SplitsPosixNanosecondsIntoSecAndNanosec) {
  const RosTime t = ros_time_of(1'797'170'406'123'456'789);
  EXPECT_EQ(t.sec, 1'797'170'406);
  EXPECT_EQ(t.nanosec, 123'456'789U);
  const RosTime before_epoch = ros_time_of(-1);  // nanosec stays in [0, 1e9)
  EXPECT_EQ(before_epoch.sec, -1);
  EXPECT_EQ(before_epoch.nanosec, 999'999'999U);
  EXPECT_THROW(ros_time_of(std::int64_t{1} << 62), InputError);  // past 2038
}

}  // namespace
}  // namespace startrack::ros2
