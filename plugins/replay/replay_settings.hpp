#pragma once
// The `replay` frame source's configuration section (docs/frame-sources.md).

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "adapters/config/yaml_reader.hpp"
#include "plugins/frame_source.hpp"
#include "plugins/section_reader.hpp"

namespace startrack::plugins {

struct ReplaySettings {
  std::filesystem::path folder;  // resolved against context.config_dir
  std::string pattern;           // file-name suffix filter ("*.fits" = ".fits"); "" = all supported
  std::vector<std::filesystem::path> files;  // the frames, sorted by file name
  // Times from times_file (file name -> mid-exposure UTC, POSIX ns), when given: every file
  // of `files` has one.
  std::optional<std::filesystem::path> times_file;
  std::map<std::string, std::int64_t> file_times_ns;
  std::optional<std::int64_t> start_utc_ns;  // nullopt = "now" (when the source starts)
  double frame_rate_hz = 0.0;                // 0 = as fast as the consumer takes them
  bool loop = false;
  // Decoded frames kept in memory (MiB): each file is decoded once and served from memory
  // on every later pass while the decoded frames fit; 0 = decode every time.
  double cache_mb = 1024.0;
  // Decode the files that fit in the cache before the first frame (the replay then starts
  // late but serves every frame from memory, the first pass included).
  bool preload = false;
};

// File names the replay reads when no pattern is given (lower case; matched ignoring case).
const std::vector<std::string>& replay_supported_suffixes();

// Parses and validates the section `r` reads; lists the folder. Throws InputError naming the
// key path, the bad value, the file and line (adapters/config/yaml_reader.hpp): unknown keys, a
// missing or unreadable folder, no matching frame in it, frame_rate_hz < 0, a bad start_time, a
// times_file that cannot be read, has a malformed line (file:line named) or lacks a frame of the
// folder.
ReplaySettings parse_replay_settings(config::MapReader r, const SourceContext& context);
// The same through section_reader(section, context).
ReplaySettings parse_replay_settings(const YAML::Node& section, const SourceContext& context);

}  // namespace startrack::plugins
