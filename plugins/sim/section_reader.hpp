#pragma once
// Typed reading of one YAML configuration section of a frame source, with errors that name
// the key path and the bad value ("source.sim.frame_rate_hz: -1 must be > 0"), and a final
// check that refuses every key nobody asked for (so a typo never passes silently).
// Used by the sim and replay plugins (and the fake camera, through sim_settings.hpp).

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <string_view>

#include <yaml-cpp/yaml.h>

namespace startrack::plugins {

class SectionReader {
 public:
  // `section` must be a map or absent/null (an empty section). Throws InputError otherwise.
  SectionReader(const YAML::Node& section, std::string key_path);

  const std::string& key_path() const { return key_path_; }
  // key_path + "." + key
  std::string path_of(std::string_view key) const;

  bool has(const std::string& key) const;
  // A scalar as a finite number, a string, a bool (true/false) or a non-negative integer;
  // nullopt when the key is absent. Throws InputError naming path_of(key) and the text.
  std::optional<double> number(const std::string& key);
  std::optional<std::string> text(const std::string& key);
  std::optional<bool> flag(const std::string& key);
  std::optional<std::uint64_t> count(const std::string& key);
  // A nested map (empty reader when absent); throws when the value is not a map.
  SectionReader child(const std::string& key);

  // Throws InputError naming every key of the section that was not read.
  void finish() const;

  // Throws InputError "<path_of(key)>: <value> <problem>".
  [[noreturn]] void fail(std::string_view key, std::string_view value,
                         std::string_view problem) const;

 private:
  std::optional<YAML::Node> scalar(const std::string& key, std::string_view expected);

  YAML::Node section_;
  std::string key_path_;
  std::set<std::string> read_;
};

// Formats a number for messages (shortest text that reads back the same).
std::string number_text(double value);

}  // namespace startrack::plugins
