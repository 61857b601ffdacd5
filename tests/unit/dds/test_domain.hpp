#pragma once
// A DDS domain id of its own for each test process (other people's tests may run on the same
// loopback at the same time), and a sensor id unique to the test.

#include <unistd.h>

#include <cstdint>
#include <string>

namespace startrack::dds::test {

inline std::uint32_t own_domain_id() {
  return 100U + static_cast<std::uint32_t>(getpid()) % 100U;  // 100..199
}

inline std::string own_sensor_id(const std::string& test) {
  return "ut-" + test + "-" + std::to_string(getpid());
}

}  // namespace startrack::dds::test
