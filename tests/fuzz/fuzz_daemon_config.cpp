// libFuzzer target: arbitrary text as startrackd's configuration (adapters/config's YAML
// reader, then daemon/config's parse_settings, the path of `startrackd --config`) and as a
// sensor file (adapters/sim_output, config/sensors/*.yaml). Relative paths in the text
// resolve against config/ of the source tree, so the seeds' sensor files are found. The only
// acceptable outcomes are Settings / a SensorDescription or startrack::InputError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "adapters/config/yaml_reader.hpp"
#include "adapters/sim_output/sensor_file.hpp"
#include "core/common/input_error.hpp"
#include "daemon/config/settings.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const YAML::Node root = startrack::config::parse_yaml_text(text, "fuzz-input");
    (void)startrack::daemon::parse_settings(root, "fuzz-input", STARTRACK_FUZZ_CONFIG_DIR);
  } catch (const startrack::InputError&) {
  }
  try {
    (void)startrack::sim_output::parse_sensor_description(text, "fuzz-input");
  } catch (const startrack::InputError&) {
  }
  return 0;
}
