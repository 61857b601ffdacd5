// libFuzzer target: arbitrary text as startrackd's configuration: adapters/config's YAML
// reader, then daemon/config's parse_settings (the path of `startrackd --config`, less the
// file read). Relative paths in the text resolve against config/ of the source tree. The
// only acceptable outcomes are Settings or startrack::InputError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "adapters/config/yaml_reader.hpp"
#include "core/common/input_error.hpp"
#include "daemon/config/settings.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const YAML::Node root = startrack::config::parse_yaml_text(text, "fuzz-input");
    (void)startrack::daemon::parse_settings(root, "fuzz-input", STARTRACK_FUZZ_CONFIG_DIR);
  } catch (const startrack::InputError&) {
  }
  return 0;
}
