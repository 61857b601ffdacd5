#include "plugins/section_reader.hpp"

namespace startrack::plugins {

config::MapReader section_reader(const YAML::Node& section, const SourceContext& context) {
  return config::MapReader(section, context.key_path,
                           config::Origin{context.source_name, context.config_dir});
}

}  // namespace startrack::plugins
