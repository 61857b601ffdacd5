#include "adapters/dds/timestamp.hpp"

#include <ctime>

#include "core/astro/posix_time.hpp"

namespace startrack::dds {

std::int64_t tai_ns_from_utc_posix_ns(std::int64_t utc_posix_ns) {
  return utc_posix_ns + astro::tai_minus_utc_ns(utc_posix_ns);
}

Timestamp timestamp_from_utc_posix_ns(std::int64_t utc_posix_ns) {
  return Timestamp{utc_posix_ns, tai_ns_from_utc_posix_ns(utc_posix_ns)};
}

std::int64_t utc_posix_ns_now() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * astro::kNsPerSecond +
         static_cast<std::int64_t>(ts.tv_nsec);
}

Timestamp timestamp_now() {
  return timestamp_from_utc_posix_ns(utc_posix_ns_now());
}

}  // namespace startrack::dds
