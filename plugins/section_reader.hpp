#pragma once
// The reader of a frame source's configuration section: every plugin parses its section
// through the one configuration reader (adapters/config/yaml_reader.hpp), so its errors name
// context.key_path + ".<key>", the value, the configuration file (context.source_name) and
// the line, like the daemon's own settings.

#include <yaml-cpp/yaml.h>

#include "adapters/config/yaml_reader.hpp"
#include "plugins/frame_source.hpp"

namespace startrack::plugins {

config::MapReader section_reader(const YAML::Node& section, const SourceContext& context);

}  // namespace startrack::plugins
