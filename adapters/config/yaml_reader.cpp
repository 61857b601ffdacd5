#include "adapters/config/yaml_reader.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <system_error>

#include "core/common/input_error.hpp"

namespace startrack::config {
namespace {

// yaml-cpp 0.7 loops for ever, allocating, when the implicit first document's root is a ','
// (a flow entry outside any flow collection: ",", " , x") or a flow collection followed by
// one ("[a], b"); found by tests/fuzz/fuzz_daemon_config. Both are invalid YAML. True when
// `text` has that shape, so it is refused before yaml-cpp sees it.
bool root_flow_entry(const std::string& text) {
  std::size_t i = 0;
  const auto skip_blank_and_comments = [&] {
    while (i < text.size()) {
      const char c = text[i];
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n') {
        ++i;
      } else if (c == '#') {
        while (i < text.size() && text[i] != '\n') ++i;
      } else {
        break;
      }
    }
  };
  skip_blank_and_comments();
  if (i < text.size() && (text[i] == '[' || text[i] == '{')) {
    int depth = 0;
    for (; i < text.size(); ++i) {
      const char c = text[i];
      if (c == '\'' || c == '"') {  // quoted: '' and \" do not end it
        for (++i; i < text.size() && text[i] != c; ++i) {
          if (c == '"' && text[i] == '\\') ++i;
        }
      } else if (c == '#' && i > 0 && (text[i - 1] == ' ' || text[i - 1] == '\t')) {
        while (i < text.size() && text[i] != '\n') ++i;
      } else if (c == '[' || c == '{') {
        ++depth;
      } else if ((c == ']' || c == '}') && --depth == 0) {
        ++i;
        break;
      }
    }
    skip_blank_and_comments();
  }
  return i < text.size() && text[i] == ',';
}

std::string shown(const YAML::Node& node) {
  if (!node.IsDefined()) return "(missing)";
  if (node.IsNull()) return "(empty)";
  if (node.IsMap()) return "(a map)";
  if (node.IsSequence()) return "(a list)";
  return "'" + node.Scalar() + "'";
}

std::string list_of(const std::vector<std::string>& names) {
  std::string list;
  for (const auto& name : names) list += (list.empty() ? "" : ", ") + name;
  return list;
}

std::string with_note(std::string problem, std::string_view note) {
  if (!note.empty()) problem += " (" + std::string(note) + ")";
  return problem;
}

}  // namespace

YAML::Node parse_yaml_text(const std::string& text, std::string_view name) {
  if (root_flow_entry(text)) {
    throw InputError(std::string(name) +
                     ": not YAML: a ',' outside any [...] or {...} at the top level");
  }
  try {
    const std::vector<YAML::Node> documents = YAML::LoadAll(text);
    if (documents.size() > 1) {
      throw InputError(std::string(name) + " holds " + std::to_string(documents.size()) +
                       " YAML documents (separated by ---): one is expected");
    }
    return documents.empty() ? YAML::Node() : documents.front();
  } catch (const YAML::Exception& e) {
    std::string where(name);
    if (!e.mark.is_null()) {
      where += " line " + std::to_string(e.mark.line + 1) + " column " +
               std::to_string(e.mark.column + 1);
    }
    throw InputError(where + ": not valid YAML: " + e.msg);
  }
}

YAML::Node load_yaml_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + " cannot be read (missing or not readable)");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_yaml_text(text.str(), file.string());
}

std::optional<double> parse_real(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  double value = 0.0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || result.ec != std::errc() || result.ptr != text.data() + text.size() ||
      !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

std::optional<long long> parse_integer(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  long long value = 0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || result.ec != std::errc() || result.ptr != text.data() + text.size()) {
    return std::nullopt;
  }
  return value;
}

std::string number_text(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

bool Bounds::contains(double value) const {
  return (lo_open ? value > lo : value >= lo) && (hi_open ? value < hi : value <= hi);
}

std::string Bounds::text() const {
  const bool has_lo = std::isfinite(lo);
  const bool has_hi = std::isfinite(hi);
  if (has_lo && has_hi) {
    return std::string(lo_open ? "(" : "[") + number_text(lo) + ", " + number_text(hi) +
           (hi_open ? ")" : "]");
  }
  if (has_lo) return std::string(lo_open ? "> " : ">= ") + number_text(lo);
  if (has_hi) return std::string(hi_open ? "< " : "<= ") + number_text(hi);
  return "any finite number";
}

// ---- MapReader -----------------------------------------------------------------------------

namespace {

// An absent or null node as an empty map (yaml-cpp cannot assign to an absent node).
YAML::Node map_or_empty(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return YAML::Node(YAML::NodeType::Map);
  return node;
}

}  // namespace

MapReader::MapReader(const YAML::Node& node, std::string key_path, Origin origin)
    : node_(map_or_empty(node)), key_path_(std::move(key_path)), origin_(std::move(origin)) {
  const std::string shown_path = key_path_.empty() ? "the top level" : key_path_;
  if (!node_.IsMap()) {
    throw_bad_value(shown_path, shown(node_), where_node(node_), "must be a map of keys");
  }
  std::set<std::string> seen;
  for (const auto& item : node_) {
    if (!item.first.IsScalar()) {
      throw_bad_value(shown_path, shown(item.first), where_node(item.first),
                      "is a key that is not a name");
    }
    if (!seen.insert(item.first.Scalar()).second) {
      throw_bad_value("key", "'" + path_of(item.first.Scalar()) + "'", where_node(item.first),
                      "appears twice");
    }
  }
}

std::string MapReader::path_of(std::string_view key) const {
  return key_path_.empty() ? std::string(key) : key_path_ + "." + std::string(key);
}

std::string MapReader::where_node(const YAML::Node& node) const {
  const YAML::Mark mark = node.IsDefined() ? node.Mark() : YAML::Mark::null_mark();
  if (mark.is_null() || mark.line < 0) return origin_.name;
  const std::string line = "line " + std::to_string(mark.line + 1);
  return origin_.name.empty() ? line : origin_.name + " " + line;
}

std::string MapReader::where() const {
  return where_node(node_);
}

std::string MapReader::where(std::string_view key) const {
  const YAML::Node v = value(key);
  return where_node(v.IsDefined() ? v : node_);
}

YAML::Node MapReader::value(std::string_view key) const {
  // Through a const node: the non-const operator[] of yaml-cpp would insert the key.
  const YAML::Node& map = node_;
  return map[std::string(key)];
}

void MapReader::remember(std::string_view key) {
  if (std::find(known_.begin(), known_.end(), key) == known_.end()) known_.emplace_back(key);
}

bool MapReader::has(std::string_view key) {
  remember(key);
  return value(key).IsDefined();
}

YAML::Node MapReader::node(std::string_view key) {
  remember(key);
  return value(key);
}

YAML::Node MapReader::scalar(std::string_view key, std::string_view expected) {
  const YAML::Node v = node(key);
  if (v.IsDefined() && !v.IsScalar()) fail(key, "must be " + std::string(expected));
  return v;
}

std::optional<double> MapReader::real(std::string_view key, const Bounds& bounds,
                                      std::string_view unit, std::string_view note) {
  const YAML::Node v = scalar(key, "a finite number");
  if (!v.IsDefined()) return std::nullopt;
  const std::optional<double> value = parse_real(v.Scalar());
  if (!value) fail(key, "must be a finite number");
  if (!bounds.contains(*value)) {
    std::string problem = bounds.text().front() == '[' || bounds.text().front() == '('
                              ? "is outside " + bounds.text()
                              : "must be " + bounds.text();
    if (!unit.empty()) problem += " " + std::string(unit);
    fail(key, with_note(problem, note));
  }
  return value;
}

std::optional<long long> MapReader::integer(std::string_view key, long long lo, long long hi,
                                            std::string_view note) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  const YAML::Node v = scalar(key, "an integer in " + range);
  if (!v.IsDefined()) return std::nullopt;
  if (const std::optional<long long> value = parse_integer(v.Scalar())) {
    if (*value < lo || *value > hi) fail(key, with_note("is outside " + range, note));
    return value;
  }
  // Not an integer as written: a whole real (1e3, 1e23, 99999999999999999999) is judged by
  // its range, anything else is not an integer.
  const std::optional<double> real_value = parse_real(v.Scalar());
  if (!real_value || *real_value != std::floor(*real_value)) {
    fail(key, with_note("must be an integer in " + range, note));
  }
  constexpr double kExact = 9007199254740992.0;  // 2^53: every integer below is a double
  if (std::fabs(*real_value) >= kExact || *real_value < static_cast<double>(lo) ||
      *real_value > static_cast<double>(hi)) {
    fail(key, with_note("is outside " + range, note));
  }
  return static_cast<long long>(*real_value);
}

std::optional<bool> MapReader::boolean(std::string_view key) {
  const YAML::Node v = scalar(key, "true or false");
  if (!v.IsDefined()) return std::nullopt;
  const std::string& t = v.Scalar();
  if (t == "true" || t == "True" || t == "TRUE") return true;
  if (t == "false" || t == "False" || t == "FALSE") return false;
  fail(key, "must be true or false");
}

std::optional<std::string> MapReader::text(std::string_view key) {
  const YAML::Node v = scalar(key, "a text value");
  if (!v.IsDefined()) return std::nullopt;
  return v.Scalar();
}

std::optional<std::size_t> MapReader::choice(std::string_view key,
                                             const std::vector<std::string>& names) {
  const std::optional<std::string> t = text(key);
  if (!t) return std::nullopt;
  const auto it = std::find(names.begin(), names.end(), *t);
  if (it == names.end()) fail(key, "is not one of " + list_of(names));
  return static_cast<std::size_t>(it - names.begin());
}

std::optional<std::filesystem::path> MapReader::path(std::string_view key) {
  const std::optional<std::string> t = text(key);
  if (!t) return std::nullopt;
  if (t->empty()) fail(key, "must not be empty (a file or folder path)");
  const std::filesystem::path p(*t);
  if (p.is_absolute() || origin_.dir.empty()) return p.lexically_normal();
  return (origin_.dir / p).lexically_normal();
}

std::optional<std::filesystem::path> MapReader::existing_file(std::string_view key) {
  const std::optional<std::filesystem::path> p = path(key);
  std::error_code error;
  if (p && !std::filesystem::is_regular_file(*p, error)) {
    fail(key, "is not a readable file (looked for " + p->string() + ")");
  }
  return p;
}

std::optional<std::filesystem::path> MapReader::existing_dir(std::string_view key) {
  const std::optional<std::filesystem::path> p = path(key);
  std::error_code error;
  if (p && !std::filesystem::is_directory(*p, error)) {
    fail(key, "is not a folder (looked for " + p->string() + ")");
  }
  return p;
}

MapReader MapReader::map(std::string_view key) {
  const YAML::Node v = node(key);
  if (v.IsDefined() && !v.IsNull() && !v.IsMap()) fail(key, "must be a map of keys");
  return MapReader(v, path_of(key), origin_);
}

void MapReader::allow(std::initializer_list<std::string_view> keys) {
  for (const std::string_view key : keys) remember(key);
  finish();
}

void MapReader::allow(const std::vector<std::string>& keys) {
  for (const std::string& key : keys) remember(key);
  finish();
}

void MapReader::finish() const {
  for (const auto& item : node_) {
    const std::string& key = item.first.Scalar();
    if (std::find(known_.begin(), known_.end(), key) == known_.end()) fail_unknown(item.first);
  }
}

std::vector<std::string> MapReader::keys() const {
  std::vector<std::string> out;
  for (const auto& item : node_) out.push_back(item.first.Scalar());
  return out;
}

void MapReader::fail_unknown(const YAML::Node& key_node) const {
  const std::string here = key_path_.empty() ? "the top level" : key_path_;
  throw_bad_value("key", "'" + path_of(key_node.Scalar()) + "'", where_node(key_node),
                  "is unknown: not known in " + here + " (known: " + list_of(known_) + ")");
}

void MapReader::fail(std::string_view key, std::string_view problem) const {
  const YAML::Node v = value(key);
  throw_bad_value(path_of(key), shown(v), where_node(v.IsDefined() ? v : node_), problem);
}

void MapReader::fail_missing(std::string_view key, std::string_view what_is_needed) const {
  const std::string where_text = where();
  throw InputError(path_of(key) + (where_text.empty() ? "" : " (in " + where_text + ")") +
                   " is missing: " + std::string(what_is_needed));
}

void MapReader::fail_here(std::string_view problem) const {
  const std::string where_text = where();
  throw InputError((key_path_.empty() ? std::string("the document") : key_path_) +
                   (where_text.empty() ? "" : " (from " + where_text + ")") + " " +
                   std::string(problem));
}

}  // namespace startrack::config
