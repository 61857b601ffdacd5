#include "adapters/dds/timestamp.hpp"

#include <gtest/gtest.h>

#include "core/common/input_error.hpp"

namespace startrack::dds {
namespace {

constexpr std::int64_t kS = 1'000'000'000;
// 2017-01-01T00:00:00 UTC as POSIX seconds; the leap second 2016-12-31T23:59:60 precedes it.
constexpr std::int64_t k2017 = 1'483'228'800;

// TAI - UTC itself and the ISO 8601 text: tests/unit/astro/posix_time_test.cpp.
TEST(Timestamp, TaiCountsTheLeapSecond) {
  // One POSIX second from 23:59:59 to 00:00:00 is two SI seconds (23:59:60 in between).
  const Timestamp before = timestamp_from_utc_posix_ns((k2017 - 1) * kS);
  const Timestamp after = timestamp_from_utc_posix_ns(k2017 * kS);
  EXPECT_EQ(after.utc_posix_ns - before.utc_posix_ns, 1 * kS);
  EXPECT_EQ(after.tai_ns - before.tai_ns, 2 * kS);
  EXPECT_EQ(after.tai_ns, (k2017 + 37) * kS);
}

TEST(Timestamp, Before1960IsRefused) {
  EXPECT_THROW(timestamp_from_utc_posix_ns(-400'000'000LL * kS), InputError);  // 1957
}

TEST(Timestamp, NowIsAfter2020AndConsistent) {
  const Timestamp t = timestamp_now();
  EXPECT_GT(t.utc_posix_ns, 1'577'836'800LL * kS);
  EXPECT_GE(t.tai_ns - t.utc_posix_ns, 37 * kS);
}

}  // namespace
}  // namespace startrack::dds
