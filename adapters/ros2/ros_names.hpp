#pragma once
// ROS 2 names as the rmw layers check them, and the DDS topic of a ROS topic.
//
// Rules (design.ros2.org "Topic and Service name mapping to DDS", rmw's
// rmw_validate_full_topic_name and rmw_validate_namespace): a fully qualified name starts
// with '/', is made of tokens of [A-Za-z0-9_] separated by single '/', no token starts with a
// digit, it does not end with '/' (a namespace may be "/" alone), at most 247 characters.
// A ROS topic "/a/b" is the DDS topic "rt/a/b".
// tf2 frame ids (header.frame_id): not empty, no leading '/' (tf2 refuses it), tokens of
// [A-Za-z0-9_] separated by single '/'.

#include <cstddef>
#include <string>
#include <string_view>

namespace startrack::ros2 {

inline constexpr std::size_t kMaxTopicNameLength = 247;  // RMW_TOPIC_MAX_NAME_LENGTH

// What is wrong with `name` as a fully qualified topic name, or "" when it is valid.
std::string topic_name_problem(std::string_view name);
// The same for a namespace ("/" allowed).
std::string namespace_problem(std::string_view ns);
// The same for a tf2 frame id.
std::string frame_id_problem(std::string_view frame_id);

// The fully qualified name of `relative` ("imu") in namespace `ns` ("/" or "/ship/startrack").
std::string qualified_name(std::string_view ns, std::string_view relative);

// The DDS topic name of a fully qualified ROS topic name: "rt" + name.
std::string dds_topic_of(std::string_view ros_topic);

}  // namespace startrack::ros2
