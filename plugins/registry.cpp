// The compiled-in frame sources. Each plugin exposes exactly one factory function.
#include <string>

#include "core/common/input_error.hpp"
#include "plugins/aravis/aravis_source.hpp"
#include "plugins/frame_source.hpp"
#include "plugins/replay/replay_source.hpp"
#include "plugins/sim/sim_source.hpp"

namespace startrack::plugins {

const std::map<std::string, SourceFactory>& source_registry() {
  static const std::map<std::string, SourceFactory> registry{
      {"sim", &make_sim_source},
      {"replay", &make_replay_source},
      {"aravis", &make_aravis_source},
  };
  return registry;
}

std::unique_ptr<FrameSource> make_source(const std::string& type, const YAML::Node& section,
                                         const SourceContext& context) {
  const auto& registry = source_registry();
  const auto it = registry.find(type);
  if (it == registry.end()) {
    std::string known;
    for (const auto& [name, factory] : registry) known += (known.empty() ? "" : ", ") + name;
    throw InputError("source.type: unknown frame source '" + type + "' (known: " + known + ")");
  }
  return it->second(section, context);
}

}  // namespace startrack::plugins
