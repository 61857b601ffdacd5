#include "plugins/replay/replay_settings.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>

#include "core/astro/posix_time.hpp"
#include "core/common/input_error.hpp"
#include "core/sim/sky_sequence.hpp"

namespace startrack::plugins {
namespace {

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

bool ends_with(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// '*' matches any run of characters, '?' any one character; everything else itself.
bool glob_match(std::string_view pattern, std::string_view name) {
  std::size_t p = 0, n = 0, star = std::string_view::npos, resume = 0;
  while (n < name.size()) {
    if (p < pattern.size() && (pattern[p] == '?' || pattern[p] == name[n])) {
      ++p;
      ++n;
    } else if (p < pattern.size() && pattern[p] == '*') {
      star = p++;
      resume = n;
    } else if (star != std::string_view::npos) {
      p = star + 1;
      n = ++resume;
    } else {
      return false;
    }
  }
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

bool selected(const std::string& name, const std::string& pattern) {
  if (name.empty() || name.front() == '.') return false;
  if (pattern.empty()) {
    const std::string l = lower(name);
    return std::any_of(replay_supported_suffixes().begin(), replay_supported_suffixes().end(),
                       [&](const std::string& suffix) { return ends_with(l, suffix); });
  }
  if (pattern.find_first_of("*?") != std::string::npos) return glob_match(pattern, name);
  return ends_with(name, pattern);
}

// "NAME ISO8601" lines; blank lines and lines starting with '#' are skipped.
std::map<std::string, std::int64_t> read_times_file(const std::filesystem::path& path,
                                                    const std::string& key_path) {
  std::ifstream in(path);
  if (!in) throw InputError(key_path + ": '" + path.string() + "' cannot be read");
  std::map<std::string, std::int64_t> times;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    std::istringstream fields(line);
    std::string name, time, extra;
    if (!(fields >> name) || name.front() == '#') continue;
    const std::string where = path.string() + ":" + std::to_string(number);
    if (!(fields >> time) || (fields >> extra)) {
      throw InputError(key_path + ": " + where + ": '" + line + "' is not 'NAME ISO8601-UTC-time'");
    }
    times[name] = astro::posix_ns_from_iso8601(time, key_path + " (" + where + ")");
  }
  return times;
}

}  // namespace

const std::vector<std::string>& replay_supported_suffixes() {
  static const std::vector<std::string> suffixes{".fits", ".fit", ".fts",  ".png", ".tif",
                                                 ".tiff", ".jpg", ".jpeg", ".pgm"};
  return suffixes;
}

ReplaySettings parse_replay_settings(config::MapReader r, const SourceContext&) {
  ReplaySettings s;
  if (!r.has("folder")) r.fail_missing("folder", "required: a folder of frames");
  s.folder = *r.existing_dir("folder");
  s.pattern = r.text("pattern").value_or("");
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(s.folder, error)) {
    std::error_code file_error;
    if (!entry.is_regular_file(file_error)) continue;
    if (selected(entry.path().filename().string(), s.pattern)) s.files.push_back(entry.path());
  }
  if (error) r.fail("folder", "cannot be listed: " + error.message());
  std::sort(s.files.begin(), s.files.end(),
            [](const auto& a, const auto& b) { return a.filename() < b.filename(); });
  if (s.files.empty()) {
    r.fail(s.pattern.empty() ? "folder" : "pattern",
           "selects no frame (FITS, PNG, TIFF, JPEG or PGM files) in " + s.folder.string());
  }

  if (const auto times = r.existing_file("times_file")) {
    s.times_file = *times;
    s.file_times_ns = read_times_file(*s.times_file, r.path_of("times_file"));
    for (const auto& file : s.files) {
      if (s.file_times_ns.count(file.filename().string()) == 0) {
        r.fail("times_file", "has no time for frame " + file.filename().string());
      }
    }
  }
  const std::string start = r.text("start_time").value_or("now");
  if (start != "now") {
    try {
      s.start_utc_ns = astro::posix_ns_from_iso8601(start, r.path_of("start_time"));
    } catch (const InputError&) {
      r.fail("start_time",
             "is neither 'now' nor an ISO 8601 UTC time (YYYY-MM-DDThh:mm:ss[.fff]Z)");
    }
  }
  s.frame_rate_hz =
      r.real("frame_rate_hz", config::Bounds::closed(0.0, 1000.0), "Hz", "0 = unpaced")
          .value_or(0.0);
  s.loop = r.boolean("loop").value_or(false);
  s.cache_mb =
      r.real("cache_mb", config::Bounds::closed(0.0, 1048576.0), "MiB", "0 = decode every time")
          .value_or(s.cache_mb);
  s.preload = r.boolean("preload").value_or(false);
  r.finish();
  return s;
}

ReplaySettings parse_replay_settings(const YAML::Node& section, const SourceContext& context) {
  return parse_replay_settings(section_reader(section, context), context);
}

}  // namespace startrack::plugins
