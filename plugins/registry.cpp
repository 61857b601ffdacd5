// The compiled-in frame sources. Each plugin exposes exactly one factory function; this list
// is the only place that names them.
#include "plugins/registry.hpp"

#include <string>
#include <utility>
#include <vector>

#include "core/common/input_error.hpp"
#include "plugins/aravis/aravis_source.hpp"
#include "plugins/frame_source.hpp"
#include "plugins/replay/replay_source.hpp"
#include "plugins/sim/sim_source.hpp"

namespace startrack::plugins {
namespace {

// In the order messages list them.
const std::vector<std::pair<std::string, SourceFactory>>& plugins() {
  static const std::vector<std::pair<std::string, SourceFactory>> list{
      {"sim", &make_sim_source},
      {"replay", &make_replay_source},
      {"aravis", &make_aravis_source},
  };
  return list;
}

}  // namespace

const std::vector<std::string>& source_types() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto& [name, factory] : plugins()) out.push_back(name);
    return out;
  }();
  return names;
}

const std::map<std::string, SourceFactory>& source_registry() {
  static const std::map<std::string, SourceFactory> registry(plugins().begin(), plugins().end());
  return registry;
}

std::unique_ptr<FrameSource> make_source(const std::string& type, const YAML::Node& section,
                                         const SourceContext& context) {
  const auto& registry = source_registry();
  const auto it = registry.find(type);
  if (it == registry.end()) {
    std::string known;
    for (const std::string& name : source_types()) known += (known.empty() ? "" : ", ") + name;
    throw InputError("source.type: unknown frame source '" + type + "' (known: " + known + ")");
  }
  return it->second(section, context);
}

}  // namespace startrack::plugins
