// libFuzzer target: a CalibrationRequest sample as it comes off the wire, through the path the
// daemon takes with it: request_from_message (daemon/service/messages: the wire message to a
// spec, bounded strings possibly without their NUL) and request_problem
// (daemon/calibration/calibration_request: the content check against the daemon's default
// limits). The input bytes are the C struct itself, as Cyclone DDS hands it over after
// deserializing; its normalizer only lets through booleans 0/1 and enum values the IDL
// defines, so the harness maps those two kinds of field onto their valid values. Every other
// byte (strings, counts, doubles: NaN, infinities, denormals) is the fuzzer's. Nothing may
// throw: both functions report a problem as text.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "adapters/dds/topic_traits.hpp"
#include "daemon/calibration/calibration_request.hpp"
#include "daemon/service/messages.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace startrack;
  dds::CalibrationRequest m;
  std::memset(&m, 0, sizeof m);
  std::memcpy(&m, data, size < sizeof m ? size : sizeof m);
  // The fields the deserializer normalizes, from their own bytes.
  unsigned char raw = 0;
  std::memcpy(&raw, &m.site_override, 1);
  m.site_override = (raw & 1) != 0;
  std::memcpy(&raw, &m.weather_override, 1);
  m.weather_override = (raw & 1) != 0;
  std::memcpy(&raw, &m.dry_run, 1);
  m.dry_run = (raw & 1) != 0;
  std::memcpy(&raw, &m.cancel, 1);
  m.cancel = (raw & 1) != 0;
  std::uint32_t mode = 0;
  std::memcpy(&mode, &m.mode, sizeof mode < sizeof m.mode ? sizeof mode : sizeof m.mode);
  m.mode = (mode & 1) != 0 ? startrack_CALIBRATION_LEADING : startrack_CALIBRATION_OPTICAL;
  // Past the struct: one byte says whether the configuration has a site.
  daemon::CalibrationConditions conditions;
  conditions.site_available = size > sizeof m && (data[sizeof m] & 1) != 0;

  const daemon::WireRequest w = daemon::request_from_message(m);
  daemon::CalibrationLimits limits;
  limits.calibration_dir = "/nonexistent/calibrations";
  daemon::validate_limits(limits);
  (void)daemon::request_problem(w.spec, limits, conditions);
  return 0;
}
