#pragma once
// Mid-exposure UTC of a frame from what Aravis gives:
//   PTP   the device timestamp (ns, PTP timescale = TAI) of the start of exposure:
//         utc = t_device - (TAI - UTC) + exposure / 2; sigma = |offset from master| + 1 us
//   host  the host's receive time of the frame's first packet (CLOCK_REALTIME, ns):
//         utc = t_host - transfer_delay - exposure / 2; sigma = configured (time.host_sigma_s)

#include <cstdint>

namespace startrack::plugins::aravis {

// TAI - UTC in whole seconds at a UTC instant (POSIX ns), from ERFA's leap-second table.
double tai_minus_utc_at(std::int64_t utc_posix_ns);

std::int64_t utc_mid_exposure_from_ptp(std::uint64_t device_timestamp_ns, double exposure_s,
                                       double tai_minus_utc_s);
std::int64_t utc_mid_exposure_from_host(std::uint64_t host_receive_ns, double exposure_s,
                                        double transfer_delay_s);

}  // namespace startrack::plugins::aravis
