#include "plugins/aravis/aravis_source.hpp"

#include "core/common/input_error.hpp"

namespace startrack::plugins {

std::unique_ptr<FrameSource> make_aravis_source(const YAML::Node&, const SourceContext& context) {
  throw InputError(context.key_path + ": the 'aravis' frame source is not built yet");
}

}  // namespace startrack::plugins
