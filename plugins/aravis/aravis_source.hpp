#pragma once
// The 'aravis' frame source (plugins/frame_source.hpp): a GigE Vision camera through
// libaravis 0.8. Keys, copies, counters, time stamping, loss and reconnection:
// docs/camera.md.
#include <memory>

#include "plugins/frame_source.hpp"

namespace startrack::plugins {

// Builds the source from its configuration section. Throws InputError naming
// context.key_path + ".<key>" and the bad value for an invalid section (before any socket),
// and for settings a camera that answers cannot take (feature, value and the camera's range
// in the message). A camera that does not answer is no error: the source starts in
// kConnecting (after one 2.5 s attempt) and keeps trying with back-off in the background.
std::unique_ptr<FrameSource> make_aravis_source(const YAML::Node& section,
                                                const SourceContext& context);

}  // namespace startrack::plugins
