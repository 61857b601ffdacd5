// libFuzzer target: arbitrary bytes as a calibration file (core/calib/calibration_file:
// read_calibration_file, the path of the daemon's start-up and of sensor_model.calibration_file).
// The file's id is a SHA-256 of its content, which random bytes never match; so every input
// that is a JSON object is read twice: as given, and re-sealed (its "id" recomputed by the writer's
// calib::calibration_content_id) so the fuzzer reaches the validation behind the id check. The only
// acceptable outcomes are a CalibrationRecord or startrack::InputError.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include <nlohmann/json.hpp>

#include "core/calib/calibration_file.hpp"
#include "core/common/input_error.hpp"
#include "tests/fuzz/fuzz_temp_file.hpp"

namespace {

void read(std::span<const std::uint8_t> bytes) {
  try {
    (void)startrack::calib::read_calibration_file(
        startrack::fuzz::write_temp_input("calibration", bytes));
  } catch (const startrack::InputError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  read(bytes);
  nlohmann::json j = nlohmann::json::parse(data, data + size, nullptr, false);
  if (!j.is_object()) return 0;
  j["id"] = startrack::calib::calibration_content_id(j);
  const std::string sealed = j.dump();
  read({reinterpret_cast<const std::uint8_t*>(sealed.data()), sealed.size()});
  return 0;
}
