#pragma once
// The names of the compiled-in frame sources, in registration order ("sim", "replay",
// "aravis"): what `source.type` may be. The daemon's settings check source.type against this
// list and name no plugin themselves; adding a plugin touches plugins/registry.cpp only.
// The factories behind the names: source_registry() and make_source() (frame_source.hpp).

#include <string>
#include <vector>

namespace startrack::plugins {

const std::vector<std::string>& source_types();

}  // namespace startrack::plugins
