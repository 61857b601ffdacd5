#include "adapters/config/yaml_reader.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <system_error>

#include <yaml.h>

#include "core/common/input_error.hpp"

namespace startrack::config {
namespace {

// yaml-cpp 0.7's LoadAll loops for ever, allocating gigabytes, on some invalid YAML (its
// parser accepts a document it cannot consume, and LoadAll then appends empty documents
// without end: yaml-cpp issue 1040, fixed upstream after 0.8.0 by PR 1319; found here by
// tests/fuzz/fuzz_daemon_config: ",", "[a], b", "! a\n,b"), and it has no nesting limit.
// libyaml, the reference C parser, is the gate: the text must be a well-formed YAML stream
// in libyaml's judgement, within the limits below, and hold at most one document; only then
// does yaml-cpp build the tree (with the line marks every message carries), through Load,
// which reads one document and never loops. A configuration needs neither deep nesting nor
// many anchors; both are how hostile documents exhaust a reader.
constexpr int kMaxNestingDepth = 64;
constexpr int kMaxAliases = 64;
// A configuration or sensor file is a few KiB; a larger file is refused before it is parsed.
constexpr std::size_t kMaxDocumentBytes = 1024 * 1024;

// The number of documents in `text`; throws InputError (line, column, libyaml's problem).
int documents_by_libyaml(const std::string& text, std::string_view name) {
  yaml_parser_t parser;
  if (yaml_parser_initialize(&parser) == 0) {
    throw InputError(std::string(name) + ": the YAML parser cannot start (out of memory)");
  }
  yaml_parser_set_input_string(&parser, reinterpret_cast<const unsigned char*>(text.data()),
                               text.size());
  const auto refuse = [&](const std::string& problem, std::size_t line, std::size_t column) {
    const std::string where = std::string(name) + " line " + std::to_string(line + 1) + " column " +
                              std::to_string(column + 1);
    yaml_parser_delete(&parser);
    throw InputError(where + ": not valid YAML: " + problem);
  };
  int depth = 0;
  int aliases = 0;
  int documents = 0;
  for (;;) {
    yaml_event_t event;
    if (yaml_parser_parse(&parser, &event) == 0) {
      const std::string problem = parser.problem != nullptr ? parser.problem : "syntax error";
      const std::string context =
          parser.context != nullptr ? std::string(" ") + parser.context : std::string();
      refuse(problem + context, parser.problem_mark.line, parser.problem_mark.column);
    }
    const yaml_event_type_t type = event.type;
    const yaml_mark_t mark = event.start_mark;
    yaml_event_delete(&event);
    if (type == YAML_STREAM_END_EVENT) break;
    if (type == YAML_DOCUMENT_START_EVENT) ++documents;
    if (type == YAML_SEQUENCE_START_EVENT || type == YAML_MAPPING_START_EVENT) {
      if (++depth > kMaxNestingDepth) {
        refuse("nested deeper than " + std::to_string(kMaxNestingDepth) + " levels", mark.line,
               mark.column);
      }
    } else if (type == YAML_SEQUENCE_END_EVENT || type == YAML_MAPPING_END_EVENT) {
      --depth;
    } else if (type == YAML_ALIAS_EVENT && ++aliases > kMaxAliases) {
      refuse("more than " + std::to_string(kMaxAliases) + " aliases (*name)", mark.line,
             mark.column);
    }
  }
  yaml_parser_delete(&parser);
  return documents;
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
  const int documents = documents_by_libyaml(text, name);
  if (documents > 1) {
    throw InputError(std::string(name) + " holds " + std::to_string(documents) +
                     " YAML documents (separated by ---): one is expected");
  }
  if (documents == 0) return YAML::Node();
  try {
    return YAML::Load(text);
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
  std::error_code ec;
  const auto status = std::filesystem::status(file, ec);
  if (!ec && std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
    throw InputError(file.string() + " is not a regular file (a directory, device or pipe)");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + " cannot be read (missing or not readable)");
  std::string text;
  char chunk[65536];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxDocumentBytes) {
      throw InputError(file.string() + " is larger than " +
                       std::to_string(kMaxDocumentBytes / 1024) +
                       " KiB: not a configuration or sensor file");
    }
  }
  return parse_yaml_text(text, file.string());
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
