#include "plugins/aravis/frame_time.hpp"

#include <cmath>

namespace startrack::plugins::aravis {

std::int64_t utc_mid_exposure_from_ptp(std::uint64_t device_timestamp_ns, double exposure_s,
                                       double tai_minus_utc_s) {
  return static_cast<std::int64_t>(device_timestamp_ns) - std::llround(tai_minus_utc_s * 1e9) +
         std::llround(exposure_s * 0.5e9);
}

std::int64_t utc_mid_exposure_from_host(std::uint64_t host_receive_ns, double exposure_s,
                                        double transfer_delay_s) {
  return static_cast<std::int64_t>(host_receive_ns) - std::llround(transfer_delay_s * 1e9) -
         std::llround(exposure_s * 0.5e9);
}

}  // namespace startrack::plugins::aravis
