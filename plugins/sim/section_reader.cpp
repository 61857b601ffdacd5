#include "plugins/sim/section_reader.hpp"

#include <charconv>
#include <cmath>
#include <utility>
#include <vector>

#include "core/common/input_error.hpp"

namespace startrack::plugins {
namespace {

std::string node_kind(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Scalar:
      return "'" + node.Scalar() + "'";
    default:
      return "nothing";
  }
}

}  // namespace

std::string number_text(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

SectionReader::SectionReader(const YAML::Node& section, std::string key_path)
    : section_(section), key_path_(std::move(key_path)) {
  if (section_ && !section_.IsNull() && !section_.IsMap()) {
    throw InputError(key_path_ + ": expected a map of settings, got " + node_kind(section_));
  }
}

std::string SectionReader::path_of(std::string_view key) const {
  return key_path_.empty() ? std::string(key) : key_path_ + "." + std::string(key);
}

bool SectionReader::has(const std::string& key) const {
  // Through a const node: the non-const operator[] of yaml-cpp would insert the key.
  const YAML::Node& section = section_;
  return section && section.IsMap() && section[key];
}

void SectionReader::fail(std::string_view key, std::string_view value,
                         std::string_view problem) const {
  throw InputError(path_of(key) + ": " + std::string(value) + " " + std::string(problem));
}

std::optional<YAML::Node> SectionReader::scalar(const std::string& key, std::string_view expected) {
  read_.insert(key);
  if (!has(key)) return std::nullopt;
  const YAML::Node& section = section_;
  const YAML::Node node = section[key];
  if (!node.IsScalar()) fail(key, node_kind(node), "is not " + std::string(expected));
  return node;
}

std::optional<double> SectionReader::number(const std::string& key) {
  const std::optional<YAML::Node> node = scalar(key, "a number");
  if (!node) return std::nullopt;
  const std::string& text = node->Scalar();
  double value = 0.0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size() ||
      !std::isfinite(value)) {
    fail(key, "'" + text + "'", "is not a finite number");
  }
  return value;
}

std::optional<std::string> SectionReader::text(const std::string& key) {
  const std::optional<YAML::Node> node = scalar(key, "text");
  if (!node) return std::nullopt;
  return node->Scalar();
}

std::optional<bool> SectionReader::flag(const std::string& key) {
  const std::optional<YAML::Node> node = scalar(key, "true or false");
  if (!node) return std::nullopt;
  const std::string& text = node->Scalar();
  if (text == "true") return true;
  if (text == "false") return false;
  fail(key, "'" + text + "'", "is not true or false");
}

std::optional<std::uint64_t> SectionReader::count(const std::string& key) {
  const std::optional<YAML::Node> node = scalar(key, "a whole number");
  if (!node) return std::nullopt;
  const std::string& text = node->Scalar();
  std::uint64_t value = 0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size()) {
    fail(key, "'" + text + "'", "is not a whole number >= 0");
  }
  return value;
}

SectionReader SectionReader::child(const std::string& key) {
  read_.insert(key);
  if (!has(key)) return SectionReader(YAML::Node(), path_of(key));
  const YAML::Node& section = section_;
  return SectionReader(section[key], path_of(key));
}

void SectionReader::finish() const {
  if (!section_ || !section_.IsMap()) return;
  std::vector<std::string> unknown;
  for (const auto& entry : section_) {
    const std::string key = entry.first.as<std::string>();
    if (read_.count(key) == 0) unknown.push_back(key);
  }
  if (unknown.empty()) return;
  std::string list;
  for (const std::string& key : unknown) list += (list.empty() ? "" : ", ") + path_of(key);
  throw InputError("unknown setting" + std::string(unknown.size() > 1 ? "s " : " ") + list);
}

}  // namespace startrack::plugins
