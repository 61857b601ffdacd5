#pragma once
// The one YAML configuration reader: startrackd's settings (daemon/config), every frame
// source's section (plugins/*) and the simulator's sensor files (adapters/sim_output) read
// their values through it, so numbers, booleans, names and paths follow one rule and every
// error reads the same way (core/common/input_error.hpp):
//   pipeline.workers '100' (from /etc/startrack/startrackd.yaml line 14) is outside [0, 64]
//   key 'pipeline.wrokers' (from /etc/startrack/startrackd.yaml line 14) is unknown: not known
//       in pipeline (known: workers, queue_capacity, max_frame_age_s, tracking)
//   pipeline.queue_capacity (in /etc/startrack/startrackd.yaml line 13) is missing: ...
//
// The rules, the same in every file:
//   real     a finite decimal number: 2, -0.5, 1.5e-3 (not .inf, .nan, 0x10 or text)
//   integer  a whole number within the range the key allows; the message always states the
//            range ("must be an integer in [1, 1024]", "1e23 is outside [1, 1024]")
//   boolean  true or false (also True, TRUE, False, FALSE: YAML 1.2's core schema)
//   text     any scalar; a choice is one of the names it lists
//   path     a non-empty text, relative paths resolved against the document's folder
//   map      every key once; a key nobody reads is refused by finish() (or at once by
//            allow()), naming the keys that are known there
//
// Not thread-safe; a MapReader is used by one parser at a time.

#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace startrack::config {

// Where a document came from.
struct Origin {
  std::string name;           // the file (or "--sensor" etc.) for messages; "" = unnamed
  std::filesystem::path dir;  // folder relative paths resolve against; "" = as written
};

// Reads one YAML document from a file. Throws InputError naming the file for an unreadable
// file, a syntax error (with line and column) or more than one document. An empty file gives
// a null node.
YAML::Node load_yaml_file(const std::filesystem::path& file);
// The same from text; `name` names it in messages.
YAML::Node parse_yaml_text(const std::string& text, std::string_view name);

// The number rules, for a scalar's text (nullopt when it breaks them).
std::optional<double> parse_real(std::string_view text);        // finite decimal
std::optional<long long> parse_integer(std::string_view text);  // base 10, optional sign

// Formats a number for messages: the shortest text that reads back the same.
std::string number_text(double value);

// The allowed interval of a real: ends open or closed, either end may be infinite.
struct Bounds {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  static Bounds any() { return {}; }
  static Bounds closed(double lo, double hi) { return {lo, hi, false, false}; }  // [lo, hi]
  static Bounds open(double lo, double hi) { return {lo, hi, true, true}; }      // (lo, hi)
  static Bounds above(double lo, double hi) { return {lo, hi, true, false}; }    // (lo, hi]
  static Bounds below(double lo, double hi) { return {lo, hi, false, true}; }    // [lo, hi)
  static Bounds positive() { return above(0.0, std::numeric_limits<double>::infinity()); }
  bool contains(double value) const;
  std::string text() const;  // "[0, 64]", "(0, 120)", "> 0", "<= 5"
};

// Typed reading of one YAML map (a document's top level or a section inside it). Every key
// asked for is remembered as known; finish() refuses the others.
class MapReader {
 public:
  // `node` must be a map, null or absent (both: an empty map); `key_path` is its place in
  // the document ("" for the top level, "source.sim"). Throws InputError for another kind
  // of node, a key given twice or a key that is not a name.
  MapReader(const YAML::Node& node, std::string key_path, Origin origin);

  const std::string& key_path() const { return key_path_; }
  const Origin& origin() const { return origin_; }
  std::string path_of(std::string_view key) const;  // key_path + "." + key
  std::string where() const;                        // "<file> line N" of the map
  std::string where(std::string_view key) const;    // of the key's value (the map's if absent)

  // True when the key is present (with any value, ~ included). Marks the key as known.
  bool has(std::string_view key);
  // The raw value (undefined node when absent); marks the key as known.
  YAML::Node node(std::string_view key);

  // Typed values; nullopt when the key is absent. Each throws InputError naming
  // path_of(key), the value, file and line, and what is allowed.
  std::optional<double> real(std::string_view key, const Bounds& bounds = Bounds::any(),
                             std::string_view unit = "", std::string_view note = "");
  std::optional<long long> integer(std::string_view key, long long lo, long long hi,
                                   std::string_view note = "");
  std::optional<bool> boolean(std::string_view key);
  std::optional<std::string> text(std::string_view key);
  // One of `names`: returns its index.
  std::optional<std::size_t> choice(std::string_view key, const std::vector<std::string>& names);
  // An enumeration by its name table.
  template <typename Enum>
  std::optional<Enum> enumeration(std::string_view key,
                                  std::initializer_list<std::pair<const char*, Enum>> table) {
    std::vector<std::string> names;
    for (const auto& entry : table) names.emplace_back(entry.first);
    const std::optional<std::size_t> index = choice(key, names);
    if (!index) return std::nullopt;
    return (table.begin() + *index)->second;
  }
  // A non-empty path, resolved against origin().dir; existing_file/existing_dir also check
  // that it names a regular file / a folder (the message shows the resolved path).
  std::optional<std::filesystem::path> path(std::string_view key);
  std::optional<std::filesystem::path> existing_file(std::string_view key);
  std::optional<std::filesystem::path> existing_dir(std::string_view key);
  // A nested map (an empty one when absent or ~); throws when the value is not a map.
  MapReader map(std::string_view key);

  // Declares the keys this map may hold and refuses any other at once (the message lists
  // them). Keys asked for later are known as well.
  void allow(std::initializer_list<std::string_view> keys);
  void allow(const std::vector<std::string>& keys);
  // Refuses the first key that was neither allowed nor asked for.
  void finish() const;
  // The keys present, in document order.
  std::vector<std::string> keys() const;

  // Throws "<path_of(key)> '<value>' (from <file> line N) <problem>" (the value and line of
  // the key when present, else "(missing)" and the map's line).
  [[noreturn]] void fail(std::string_view key, std::string_view problem) const;
  // Throws "<path_of(key)> (in <file> line N) is missing: <what_is_needed>".
  [[noreturn]] void fail_missing(std::string_view key, std::string_view what_is_needed) const;
  // Throws "<key_path> (from <file> line N) <problem>" about the map as a whole.
  [[noreturn]] void fail_here(std::string_view problem) const;

 private:
  YAML::Node value(std::string_view key) const;
  YAML::Node scalar(std::string_view key, std::string_view expected);
  void remember(std::string_view key);
  std::string where_node(const YAML::Node& node) const;
  [[noreturn]] void fail_unknown(const YAML::Node& key_node) const;

  YAML::Node node_;
  std::string key_path_;
  Origin origin_;
  std::vector<std::string> known_;
};

}  // namespace startrack::config
