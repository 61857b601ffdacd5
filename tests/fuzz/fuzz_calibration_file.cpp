// libFuzzer target: arbitrary bytes as a calibration file (core/calib/calibration_file:
// read_calibration_file, the path of the daemon's start-up and of sensor_model.calibration_file).
// The file's id is a SHA-256 of its content, which random bytes never match; so every input
// that is a JSON object is read twice: as given, and re-sealed (its "id" recomputed the way
// the writer does) so the fuzzer reaches the validation behind the id check. The only
// acceptable outcomes are a CalibrationRecord or startrack::InputError.
#include <openssl/sha.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include <nlohmann/json.hpp>

#include "core/calib/calibration_file.hpp"
#include "core/common/input_error.hpp"
#include "tests/fuzz/fuzz_temp_file.hpp"

namespace {

// The id calibration_file.cpp gives a document: "cal-" + 16 hex digits of the SHA-256 of the
// document without its id.
std::string content_id(nlohmann::json document) {
  document.erase("id");
  const std::string text = document.dump();
  unsigned char digest[SHA256_DIGEST_LENGTH];
  SHA256(reinterpret_cast<const unsigned char*>(text.data()), text.size(), digest);
  static const char* hex = "0123456789abcdef";
  std::string id = "cal-";
  for (int i = 0; i < 8; ++i) {
    id += hex[digest[i] >> 4];
    id += hex[digest[i] & 15];
  }
  return id;
}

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
  j["id"] = content_id(j);
  const std::string sealed = j.dump();
  read({reinterpret_cast<const std::uint8_t*>(sealed.data()), sealed.size()});
  return 0;
}
