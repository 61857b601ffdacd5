// core/astro/posix_time: POSIX time against ERFA. The reference Julian dates and TAI - UTC
// values were computed with ERFA 2.0 directly (eraDtf2d("UTC", ...), eraDat) in a separate
// C program, not through the code under test.
#include "core/astro/posix_time.hpp"

#include <gtest/gtest.h>

#include "core/common/input_error.hpp"

namespace startrack::astro {
namespace {

constexpr std::int64_t kS = kNsPerSecond;
// 2017-01-01T00:00:00 UTC as POSIX seconds; the leap second 2016-12-31T23:59:60 precedes it.
constexpr std::int64_t k2017 = 1'483'228'800;
// One nanosecond as a fraction of a day: the resolution POSIX ns can ask of jd2.
constexpr double kNsInDays = 1e-9 / 86400.0;

TEST(PosixTime, OrdinaryDayMatchesEraDtf2d) {
  // eraDtf2d("UTC", 2013, 12, 14, 12, 0, 0.123456789) = 2456640.5 + 0.50000142889802079.
  const TwoPartJd utc = utc_from_posix_ns(1'387'022'400LL * kS + 123'456'789);
  EXPECT_EQ(utc.jd1, 2456640.5);
  EXPECT_NEAR(utc.jd2, 0.50000142889802079, kNsInDays);
}

TEST(PosixTime, LeapSecondDayHas86401Seconds) {
  // On 2016-12-31 ERFA's quasi-JD fraction is seconds / 86401, not / 86400:
  // eraDtf2d(..., 12, 0, 0.0) = 2457753.5 + 0.49999421302994179 (43200 / 86401);
  // t / 86400 would give 0.5, half a second of UTC late at noon and a whole second at 24h.
  const TwoPartJd noon = utc_from_posix_ns((k2017 - 43'200) * kS);
  EXPECT_EQ(noon.jd1, 2457753.5);
  EXPECT_NEAR(noon.jd2, 0.49999421302994179, kNsInDays);
  // eraDtf2d(..., 23, 59, 59.0) = 2457753.5 + 0.99997685211976717 (86399 / 86401).
  const TwoPartJd last = utc_from_posix_ns((k2017 - 1) * kS);
  EXPECT_EQ(last.jd1, 2457753.5);
  EXPECT_NEAR(last.jd2, 0.99997685211976717, kNsInDays);
  // eraDtf2d(2017, 1, 1, 0, 0, 0.0) = 2457754.5 + 0.
  const TwoPartJd next = utc_from_posix_ns(k2017 * kS);
  EXPECT_EQ(next.jd1, 2457754.5);
  EXPECT_EQ(next.jd2, 0.0);
}

TEST(PosixTime, NegativeTimesUseTheDayBefore) {
  // eraDtf2d("UTC", 1969, 12, 31, 12, 0, 0.0) = 2440586.5 + 0.5.
  const TwoPartJd utc = utc_from_posix_ns(-43'200 * kS);
  EXPECT_EQ(utc.jd1, 2440586.5);
  EXPECT_NEAR(utc.jd2, 0.5, kNsInDays);
}

TEST(PosixTime, RoundTrips) {
  // 2013-12-14T12:00:00Z is 1387022400 s after the POSIX epoch.
  const std::int64_t ns = 1387022400LL * kS + 123'456'789;
  EXPECT_EQ(format_utc_posix_ns(ns, 9), "2013-12-14T12:00:00.123456789Z");
  EXPECT_EQ(format_utc_posix_ns(ns, 3), "2013-12-14T12:00:00.123Z");
  const TwoPartJd utc = utc_from_posix_ns(ns);
  const TwoPartJd ref = parse_utc_iso8601("2013-12-14T12:00:00.123456789Z", "t");
  EXPECT_NEAR((utc.jd1 - ref.jd1) + (utc.jd2 - ref.jd2), 0.0, kNsInDays);
  EXPECT_NEAR(static_cast<double>(posix_ns_from_utc(utc) - ns), 0.0, 2.0);
  EXPECT_EQ(posix_ns_from_iso8601("1970-01-01T00:00:01Z", "t"), 1'000'000'000LL);
  EXPECT_EQ(format_utc_posix_ns(-1'000'000'000LL, 0), "1969-12-31T23:59:59Z");
  // Across the leap-second day, where the day length differs, and before 1970.
  for (const std::int64_t t :
       {(k2017 - 43'200) * kS + 7, (k2017 - 1) * kS + 999'999'999, -43'200 * kS - 3}) {
    EXPECT_NEAR(static_cast<double>(posix_ns_from_utc(utc_from_posix_ns(t)) - t), 0.0, 2.0) << t;
  }
}

TEST(PosixTime, TheLeapSecondItselfMapsToTheNextDay) {
  // 23:59:60.5 has no POSIX value; the POSIX formula gives that of 00:00:00.5 the next day.
  const TwoPartJd inside = parse_utc_iso8601("2016-12-31T23:59:60.5Z", "t");
  EXPECT_NEAR(static_cast<double>(posix_ns_from_utc(inside) - (k2017 * kS + kS / 2)), 0.0, 2.0);
}

TEST(PosixTime, TaiMinusUtcAcrossTheEnd2016LeapSecond) {
  // eraDat(2016, 12, 31, 0.99998842592592596) = 36 s; eraDat(2017, 1, 1, 0) = 37 s.
  EXPECT_EQ(tai_minus_utc_ns((k2017 - 1) * kS), 36 * kS);             // 23:59:59
  EXPECT_EQ(tai_minus_utc_ns(k2017 * kS - 1), 36 * kS);               // 23:59:59.999999999
  EXPECT_EQ(tai_minus_utc_ns(k2017 * kS), 37 * kS);                   // 00:00:00
  EXPECT_EQ(tai_minus_utc_ns((k2017 + 86'400 * 365) * kS), 37 * kS);  // 2018
}

TEST(PosixTime, Since1972TaiMinusUtcIsWholeSeconds) {
  EXPECT_EQ(tai_minus_utc_ns(63'072'000 * kS), 10 * kS);  // eraDat(1972, 1, 1, 0) = 10 s
}

TEST(PosixTime, Before1972TaiMinusUtcDrifts) {
  // 1969-12-31T12:00:00 UTC = MJD 40586.5: the 1968-1972 drift 4.2131700 s +
  // (MJD - 39126) x 0.002592 s = 7.998786 s = eraDat(1969, 12, 31, 0.5). The next day's noon
  // would read 8.001378 s.
  EXPECT_NEAR(static_cast<double>(tai_minus_utc_ns(-43'200 * kS)) * 1e-9, 7.998786, 1e-6);
}

TEST(PosixTime, Before1960IsRefused) {
  // eraDat(1957, ...) answers 0 s with a warning only: there was no UTC.
  EXPECT_THROW(tai_minus_utc_ns(-400'000'000LL * kS), InputError);  // 1957
}

TEST(PosixTime, FormatsIso8601Truncated) {
  EXPECT_EQ(format_utc_posix_ns(k2017 * kS - 1, 3), "2016-12-31T23:59:59.999Z");
  EXPECT_EQ(format_utc_posix_ns(k2017 * kS + 5, 9), "2017-01-01T00:00:00.000000005Z");
  EXPECT_EQ(format_utc_posix_ns(k2017 * kS, 0), "2017-01-01T00:00:00Z");
  EXPECT_EQ(format_utc_posix_ns(-1, 3), "1969-12-31T23:59:59.999Z");
}

}  // namespace
}  // namespace startrack::astro
