#pragma once
// POSIX time (the system clock, CLOCK_REALTIME) <-> UTC as ERFA's two-part quasi Julian date.
//
// POSIX time counts UTC days of exactly 86400 s since 1970-01-01T00:00:00 UTC: a leap second
// has no POSIX value of its own. ERFA's quasi-JD UTC (eraDtf2d) gives a leap-second day
// 86401 s, so its fraction of the day is not t / 86400 on such a day: every conversion goes
// through the calendar date and time, as eraDtf2d does. This is the one place POSIX time is
// turned into a Julian date, a TAI - UTC or ISO 8601 text; core/sim, the plugins, the daemon
// and adapters/dds use it.

#include <cstdint>
#include <string>
#include <string_view>

#include "core/astro/time_scales.hpp"

namespace startrack::astro {

inline constexpr std::int64_t kNsPerSecond = 1'000'000'000;

// Given:    utc_posix_ns  UTC, POSIX nanoseconds (may be negative: before 1970)
// Returned: quasi-JD UTC, jd1 the JD of the day's 0h (n + 0.5), jd2 the fraction of the day
//           (of 86401 s on a leap-second day), equal to eraDtf2d of the same date and time.
// Accuracy: jd2 is a double in [0, 1): ~10 ps. Throws InputError before -4799.
TwoPartJd utc_from_posix_ns(std::int64_t utc_posix_ns);

// Given:    utc  quasi-JD UTC
// Returned: POSIX nanoseconds. Inside a leap second (23:59:60.x) it is the POSIX formula's
//           value, that of 00:00:00.x the next day (POSIX time cannot name the leap second).
// Accuracy: 1 ns from the calendar split (eraD2dtf to 9 decimals).
std::int64_t posix_ns_from_utc(TwoPartJd utc);

// TAI - UTC in nanoseconds at a UTC instant (ERFA's leap-second table, eraDat, via
// tai_minus_utc_s): 36 s on 2016-12-31, 37 s from 2017-01-01T00:00:00 UTC; before 1972 ERFA's
// fractional drift. Throws InputError before 1960 (no UTC then; eraDat only warns).
std::int64_t tai_minus_utc_ns(std::int64_t utc_posix_ns);

// "YYYY-MM-DDThh:mm:ss[.f...]Z" with `decimals` (0..9) digits of seconds, truncated (never
// rounded up to the next second).
std::string format_utc_posix_ns(std::int64_t utc_posix_ns, int decimals = 3);

// ISO 8601 UTC text (parse_utc_iso8601's forms) to POSIX ns; throws InputError naming `source`.
std::int64_t posix_ns_from_iso8601(std::string_view text, std::string_view source);

}  // namespace startrack::astro
