#include "adapters/dds/timestamp.hpp"

#include <gtest/gtest.h>

#include "core/common/input_error.hpp"

namespace startrack::dds {
namespace {

constexpr std::int64_t kS = 1'000'000'000;
// 2017-01-01T00:00:00 UTC as POSIX seconds; the leap second 2016-12-31T23:59:60 precedes it.
constexpr std::int64_t k2017 = 1'483'228'800;

TEST(Timestamp, TaiMinusUtcAcrossTheEnd2016LeapSecond) {
  EXPECT_EQ(tai_minus_utc_ns((k2017 - 1) * kS), 36 * kS);             // 23:59:59
  EXPECT_EQ(tai_minus_utc_ns(k2017 * kS - 1), 36 * kS);               // 23:59:59.999999999
  EXPECT_EQ(tai_minus_utc_ns(k2017 * kS), 37 * kS);                   // 00:00:00
  EXPECT_EQ(tai_minus_utc_ns((k2017 + 86'400 * 365) * kS), 37 * kS);  // 2018
}

TEST(Timestamp, TaiCountsTheLeapSecond) {
  // One POSIX second from 23:59:59 to 00:00:00 is two SI seconds (23:59:60 in between).
  const Timestamp before = timestamp_from_utc_posix_ns((k2017 - 1) * kS);
  const Timestamp after = timestamp_from_utc_posix_ns(k2017 * kS);
  EXPECT_EQ(after.utc_posix_ns - before.utc_posix_ns, 1 * kS);
  EXPECT_EQ(after.tai_ns - before.tai_ns, 2 * kS);
  EXPECT_EQ(after.tai_ns, (k2017 + 37) * kS);
}

TEST(Timestamp, Since1972TaiMinusUtcIsWholeSeconds) {
  EXPECT_EQ(tai_minus_utc_ns(63'072'000 * kS), 10 * kS);  // 1972-01-01T00:00:00: 10 s
}

TEST(Timestamp, NegativePosixTimesUseTheRightDay) {
  // 1969-12-31T12:00:00 UTC = MJD 40586.5: the 1968-1972 drift 4.2131700 s +
  // (MJD - 39126) x 0.002592 s = 7.998786 s. The next day's noon would read 8.001378 s.
  EXPECT_NEAR(static_cast<double>(tai_minus_utc_ns(-43'200 * kS)) * 1e-9, 7.998786, 1e-6);
}

TEST(Timestamp, Before1960IsRefused) {
  EXPECT_THROW(tai_minus_utc_ns(-400'000'000LL * kS), InputError);  // 1957
}

TEST(Timestamp, NowIsAfter2020AndConsistent) {
  const Timestamp t = timestamp_now();
  EXPECT_GT(t.utc_posix_ns, 1'577'836'800LL * kS);
  EXPECT_GE(t.tai_ns - t.utc_posix_ns, 37 * kS);
}

TEST(Timestamp, FormatsIso8601) {
  EXPECT_EQ(format_utc_posix_ns(k2017 * kS - 1, 3), "2016-12-31T23:59:59.999Z");
  EXPECT_EQ(format_utc_posix_ns(k2017 * kS + 5, 9), "2017-01-01T00:00:00.000000005Z");
  EXPECT_EQ(format_utc_posix_ns(k2017 * kS, 0), "2017-01-01T00:00:00Z");
  EXPECT_EQ(format_utc_posix_ns(-1, 3), "1969-12-31T23:59:59.999Z");
}

}  // namespace
}  // namespace startrack::dds
