#pragma once
// startrack::Timestamp (idl): one instant as UTC POSIX nanoseconds and as TAI nanoseconds
// since 1970-01-01T00:00:00 TAI. TAI - UTC and the ISO 8601 text come from the one POSIX
// time conversion, core/astro/posix_time.hpp (ERFA's leap-second table).

#include <cstdint>

#include "adapters/dds/topic_traits.hpp"

namespace startrack::dds {

// TAI ns since 1970-01-01T00:00:00 TAI of a UTC instant: utc_posix_ns + (TAI - UTC).
// Throws InputError before 1960 (astro::tai_minus_utc_ns).
std::int64_t tai_ns_from_utc_posix_ns(std::int64_t utc_posix_ns);

// Both fields of a Timestamp from a UTC instant.
Timestamp timestamp_from_utc_posix_ns(std::int64_t utc_posix_ns);

// The system clock (CLOCK_REALTIME) now, as POSIX ns and as a Timestamp.
std::int64_t utc_posix_ns_now();
Timestamp timestamp_now();

}  // namespace startrack::dds
