#include "adapters/dds/timestamp.hpp"

#include <erfa.h>

#include <cmath>
#include <cstdio>
#include <ctime>

#include "core/common/input_error.hpp"

namespace startrack::dds {

namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;
constexpr std::int64_t kNsPerDay = 86'400 * kNsPerS;

// Floor division of POSIX ns into whole days since 1970-01-01 and ns into the day.
void split_days(std::int64_t utc_posix_ns, std::int64_t& days, std::int64_t& ns_of_day) {
  days = utc_posix_ns / kNsPerDay;
  ns_of_day = utc_posix_ns % kNsPerDay;
  if (ns_of_day < 0) {
    ns_of_day += kNsPerDay;
    --days;
  }
}

// Civil UTC date of a day count since 1970-01-01 (the C library's gmtime_r).
void civil_from_days(std::int64_t days, int& year, int& month, int& day) {
  const auto t = static_cast<std::time_t>(days * 86'400);
  std::tm tm{};
  gmtime_r(&t, &tm);
  year = tm.tm_year + 1900;
  month = tm.tm_mon + 1;
  day = tm.tm_mday;
}

}  // namespace

std::int64_t tai_minus_utc_ns(std::int64_t utc_posix_ns) {
  std::int64_t days = 0, ns_of_day = 0;
  split_days(utc_posix_ns, days, ns_of_day);
  int year = 0, month = 0, day = 0;
  civil_from_days(days, year, month, day);
  double delta_at_s = 0.0;
  const double fraction_of_day = static_cast<double>(ns_of_day) / static_cast<double>(kNsPerDay);
  // eraDat answers 0 with a mere warning (+1) before 1960, when UTC did not exist: refuse.
  // Its +1 for years after its table (a leap second may have been added since) is accepted.
  if (year < 1960 || eraDat(year, month, day, fraction_of_day, &delta_at_s) < 0) {
    throw_bad_value("UTC time", format_utc_posix_ns(utc_posix_ns), "a DDS Timestamp",
                    "has no TAI - UTC (ERFA eraDat refuses dates before 1960)");
  }
  return std::llround(delta_at_s * static_cast<double>(kNsPerS));
}

std::int64_t tai_ns_from_utc_posix_ns(std::int64_t utc_posix_ns) {
  return utc_posix_ns + tai_minus_utc_ns(utc_posix_ns);
}

Timestamp timestamp_from_utc_posix_ns(std::int64_t utc_posix_ns) {
  return Timestamp{utc_posix_ns, tai_ns_from_utc_posix_ns(utc_posix_ns)};
}

std::int64_t utc_posix_ns_now() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + static_cast<std::int64_t>(ts.tv_nsec);
}

Timestamp timestamp_now() {
  return timestamp_from_utc_posix_ns(utc_posix_ns_now());
}

std::string format_utc_posix_ns(std::int64_t utc_posix_ns, int decimals) {
  if (decimals < 0) decimals = 0;
  if (decimals > 9) decimals = 9;
  std::int64_t days = 0, ns_of_day = 0;
  split_days(utc_posix_ns, days, ns_of_day);
  int year = 0, month = 0, day = 0;
  civil_from_days(days, year, month, day);
  const std::int64_t s_of_day = ns_of_day / kNsPerS;
  std::int64_t fraction = ns_of_day % kNsPerS;
  for (int k = decimals; k < 9; ++k) fraction /= 10;  // truncated, never rounded up to 60 s
  char buf[64];
  if (decimals > 0) {
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02lld:%02lld:%02lld.%0*lldZ", year, month, day,
                  static_cast<long long>(s_of_day / 3600),
                  static_cast<long long>(s_of_day / 60 % 60), static_cast<long long>(s_of_day % 60),
                  decimals, static_cast<long long>(fraction));
  } else {
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02lld:%02lld:%02lldZ", year, month, day,
                  static_cast<long long>(s_of_day / 3600),
                  static_cast<long long>(s_of_day / 60 % 60),
                  static_cast<long long>(s_of_day % 60));
  }
  return buf;
}

}  // namespace startrack::dds
