#include "core/astro/posix_time.hpp"

#include <erfa.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/common/input_error.hpp"

namespace startrack::astro {
namespace {

constexpr std::int64_t kNsPerDay = 86'400 * kNsPerSecond;

// A POSIX instant as a civil UTC date and time of day.
struct CivilTime {
  int year = 0, month = 0, day = 0, hour = 0, minute = 0, second = 0;
  std::int64_t nanosecond = 0;
};

CivilTime civil_of_posix_ns(std::int64_t utc_posix_ns) {
  // Floor division: -1 ns is 1969-12-31T23:59:59.999999999.
  std::int64_t days = utc_posix_ns / kNsPerDay;
  std::int64_t ns_of_day = utc_posix_ns % kNsPerDay;
  if (ns_of_day < 0) {
    ns_of_day += kNsPerDay;
    --days;
  }
  const std::chrono::year_month_day date{
      std::chrono::sys_days{std::chrono::days{static_cast<int>(days)}}};
  CivilTime c;
  c.year = static_cast<int>(date.year());
  c.month = static_cast<int>(static_cast<unsigned>(date.month()));
  c.day = static_cast<int>(static_cast<unsigned>(date.day()));
  const std::int64_t seconds = ns_of_day / kNsPerSecond;
  c.nanosecond = ns_of_day % kNsPerSecond;
  c.hour = static_cast<int>(seconds / 3600);
  c.minute = static_cast<int>(seconds / 60 % 60);
  c.second = static_cast<int>(seconds % 60);
  return c;
}

}  // namespace

TwoPartJd utc_from_posix_ns(std::int64_t utc_posix_ns) {
  const CivilTime c = civil_of_posix_ns(utc_posix_ns);
  const double second = c.second + static_cast<double>(c.nanosecond) * 1e-9;
  return utc_from_calendar(c.year, c.month, c.day, c.hour, c.minute, second, "POSIX time");
}

std::int64_t posix_ns_from_utc(TwoPartJd utc) {
  int year = 0, month = 0, day = 0;
  int hmsf[4] = {0, 0, 0, 0};
  if (eraD2dtf("UTC", 9, utc.jd1, utc.jd2, &year, &month, &day, hmsf) < 0) {
    throw_bad_value("UTC Julian date", utc.jd(), "", "cannot be converted to a calendar date");
  }
  const std::chrono::sys_days date{std::chrono::year{year} /
                                   std::chrono::month{static_cast<unsigned>(month)} /
                                   std::chrono::day{static_cast<unsigned>(day)}};
  const std::int64_t days = date.time_since_epoch().count();
  return days * kNsPerDay +
         (static_cast<std::int64_t>(hmsf[0]) * 3600 + hmsf[1] * 60 + hmsf[2]) * kNsPerSecond +
         hmsf[3];
}

std::int64_t tai_minus_utc_ns(std::int64_t utc_posix_ns) {
  const CivilTime c = civil_of_posix_ns(utc_posix_ns);
  // eraDat answers 0 with a mere warning (+1) before 1960, when UTC did not exist: refuse.
  // Its +1 for years after its table (a leap second may have been added since) is accepted.
  if (c.year < 1960) {
    throw_bad_value("UTC time", format_utc_posix_ns(utc_posix_ns), "POSIX time",
                    "has no TAI - UTC (UTC and ERFA's table begin in 1960)");
  }
  const double delta_at_s = tai_minus_utc_s(utc_from_posix_ns(utc_posix_ns));
  return std::llround(delta_at_s * static_cast<double>(kNsPerSecond));
}

std::string format_utc_posix_ns(std::int64_t utc_posix_ns, int decimals) {
  if (decimals < 0) decimals = 0;
  if (decimals > 9) decimals = 9;
  const CivilTime c = civil_of_posix_ns(utc_posix_ns);
  char text[64];
  std::snprintf(text, sizeof text, "%04d-%02d-%02dT%02d:%02d:%02d", c.year, c.month, c.day, c.hour,
                c.minute, c.second);
  std::string out = text;
  if (decimals > 0) {
    char fraction[16];
    std::snprintf(fraction, sizeof fraction, "%09lld", static_cast<long long>(c.nanosecond));
    out += '.';
    out.append(fraction, static_cast<std::size_t>(decimals));
  }
  return out + "Z";
}

std::int64_t posix_ns_from_iso8601(std::string_view text, std::string_view source) {
  return posix_ns_from_utc(parse_utc_iso8601(text, source));
}

}  // namespace startrack::astro
