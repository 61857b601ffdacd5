#pragma once
// startrack::Timestamp (idl): one instant as UTC POSIX nanoseconds and as TAI nanoseconds
// since 1970-01-01T00:00:00 TAI. TAI - UTC comes from ERFA's leap-second table (eraDat).

#include <cstdint>
#include <string>

#include "adapters/dds/topic_traits.hpp"

namespace startrack::dds {

// TAI - UTC in nanoseconds at a UTC instant given as POSIX ns (leap seconds not counted):
// 36 s on 2016-12-31, 37 s from 2017-01-01T00:00:00 UTC. Before 1972 it is ERFA's
// fractional drift. Throws InputError before 1960 (no UTC; eraDat refuses it).
std::int64_t tai_minus_utc_ns(std::int64_t utc_posix_ns);

// TAI ns since 1970-01-01T00:00:00 TAI of a UTC instant: utc_posix_ns + (TAI - UTC).
std::int64_t tai_ns_from_utc_posix_ns(std::int64_t utc_posix_ns);

// Both fields of a Timestamp from a UTC instant.
Timestamp timestamp_from_utc_posix_ns(std::int64_t utc_posix_ns);

// The system clock (CLOCK_REALTIME) now, as POSIX ns and as a Timestamp.
std::int64_t utc_posix_ns_now();
Timestamp timestamp_now();

// "YYYY-MM-DDThh:mm:ss.fffZ" (`decimals` digits of seconds, 0..9) of a UTC POSIX instant.
std::string format_utc_posix_ns(std::int64_t utc_posix_ns, int decimals = 3);

}  // namespace startrack::dds
