#pragma once
// The 'replay' frame source (plugins/frame_source.hpp).
#include <memory>

#include "plugins/frame_source.hpp"

namespace startrack::plugins {

// Builds the source from its configuration section (docs/frame-sources.md). Throws InputError
// naming context.key_path + the key and the bad value.
std::unique_ptr<FrameSource> make_replay_source(const YAML::Node& section,
                                                const SourceContext& context);

}  // namespace startrack::plugins
