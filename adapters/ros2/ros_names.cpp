#include "adapters/ros2/ros_names.hpp"

namespace startrack::ros2 {
namespace {

bool is_token_character(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}
bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

// Tokens of [A-Za-z0-9_] separated by single '/', starting at `name[start]`; "" when valid.
std::string tokens_problem(std::string_view name, std::size_t start) {
  for (std::size_t i = start; i < name.size(); ++i) {
    const char c = name[i];
    if (c == '/') {
      if (i + 1 < name.size() && name[i + 1] == '/') {
        return "repeated '/' at character " + std::to_string(i + 1);
      }
      continue;
    }
    if (!is_token_character(c)) {
      return "character " + std::to_string(i) + " ('" + std::string(1, c) +
             "') is not one of A-Z, a-z, 0-9, '_', '/'";
    }
    if (is_digit(c) && (i == 0 || name[i - 1] == '/')) {
      return "a name token starts with a digit at character " + std::to_string(i);
    }
  }
  if (!name.empty() && name.back() == '/') return "it ends with '/'";
  return "";
}

std::string absolute_problem(std::string_view name, bool root_allowed) {
  if (name.empty()) return "it is empty";
  if (name.front() != '/') return "it does not start with '/' (a fully qualified name)";
  if (root_allowed && name == "/") return "";
  if (name.size() > kMaxTopicNameLength) {
    return "it has " + std::to_string(name.size()) + " characters, more than " +
           std::to_string(kMaxTopicNameLength);
  }
  return tokens_problem(name, 1);
}

}  // namespace

std::string topic_name_problem(std::string_view name) {
  return absolute_problem(name, false);
}

std::string namespace_problem(std::string_view ns) {
  return absolute_problem(ns, true);
}

std::string frame_id_problem(std::string_view frame_id) {
  if (frame_id.empty()) return "it is empty";
  if (frame_id.front() == '/') return "it starts with '/' (tf2 frame ids do not)";
  return tokens_problem(frame_id, 0);
}

std::string qualified_name(std::string_view ns, std::string_view relative) {
  std::string out(ns);
  if (out.empty() || out.back() != '/') out += '/';
  out += relative;
  return out;
}

std::string dds_topic_of(std::string_view ros_topic) {
  return "rt" + std::string(ros_topic);
}

}  // namespace startrack::ros2
