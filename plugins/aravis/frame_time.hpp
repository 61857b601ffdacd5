#pragma once
// Mid-exposure UTC of a frame from what Aravis gives:
//   PTP   the device timestamp (ns, PTP timescale = TAI) of the start of exposure:
//         utc = t_device - (TAI - UTC) + exposure / 2; sigma = |offset from master| + 1 us
//   host  the host's receive time of the frame's first packet (CLOCK_REALTIME, ns):
//         utc = t_host - transfer_delay - exposure / 2; sigma = configured (time.host_sigma_s)

#include <cstdint>

namespace startrack::plugins::aravis {

// tai_minus_utc_s: TAI - UTC at the frame's time (astro::tai_minus_utc_s of
// astro::utc_from_posix_ns, core/astro/posix_time.hpp).
std::int64_t utc_mid_exposure_from_ptp(std::uint64_t device_timestamp_ns, double exposure_s,
                                       double tai_minus_utc_s);
std::int64_t utc_mid_exposure_from_host(std::uint64_t host_receive_ns, double exposure_s,
                                        double transfer_delay_s);

}  // namespace startrack::plugins::aravis
