// fuzz_daemon_config's stand-in for plugins/registry.cpp's source_types(): the names of the
// frame-source plugins (the registry's table: sim, replay, aravis), without linking the
// plugins themselves. parse_settings only checks source.type against these names.
#include <string>
#include <vector>

#include "plugins/registry.hpp"

namespace startrack::plugins {

const std::vector<std::string>& source_types() {
  static const std::vector<std::string> types{"sim", "replay", "aravis"};
  return types;
}

}  // namespace startrack::plugins
