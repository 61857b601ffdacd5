// daemon/service/site_in_use: a ShipPosition is aged by its own time stamp against the
// clock, not by its arrival: a replayed old one, one from the future and a non-finite one
// are refused, each cause logged once (then at most once a minute); a fresh one is used
// until its own time stamp is older than position.max_age_s, then the frame has no site and
// says why (or the static site serves).
#include "daemon/service/site_in_use.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/timestamp.hpp"
#include "core/common/units.hpp"
#include "daemon/service/messages.hpp"

namespace startrack::daemon {
namespace {

constexpr std::int64_t kSecond_ns = 1'000'000'000;
constexpr std::int64_t kNow_ns = 1'797'000'000 * kSecond_ns;  // 2026-12-12, the fake clock

Settings position_settings() {
  Settings s;
  s.sensor_id = "unit-site";
  s.position.from_dds = true;
  s.position.max_age_s = 5.0;
  s.position.max_future_s = 1.0;
  return s;
}

dds::ShipPosition position_at(std::int64_t utc_posix_ns, double lat_deg = 38.5) {
  dds::ShipPosition p{};
  dds::copy_bounded(p.sensor_id, "unit-site");
  p.time = dds::timestamp_from_utc_posix_ns(utc_posix_ns);
  p.lon_rad = deg_to_rad(121.4);
  p.lat_rad = deg_to_rad(lat_deg);
  p.height_m = 50.0;
  return p;
}

// A SiteInUse on a fake clock, its warnings collected.
struct Fixture {
  explicit Fixture(Settings s = position_settings())
      : settings(std::move(s)),
        site(
            settings, [this] { return now_ns; },
            [this](const std::string& line) { warnings.push_back(line); }) {}
  Settings settings;
  std::int64_t now_ns = kNow_ns;
  std::vector<std::string> warnings;
  SiteInUse site;
};

TEST(SiteInUse, FreshPositionIsUsed) {
  const Settings settings = position_settings();
  SiteInUse site(settings);  // the system clock
  EXPECT_FALSE(site.current().site);
  EXPECT_EQ(site.current().why_none, "no ShipPosition yet");
  site.offer(position_at(dds::utc_posix_ns_now()));
  ASSERT_TRUE(site.current().site);
  EXPECT_NEAR(site.current().site->latitude_rad, deg_to_rad(38.5), 1e-15);
  EXPECT_EQ(site.current().why_none, "");
}

TEST(SiteInUse, ReplayedOldPositionIsRefused) {
  const Settings settings = position_settings();
  SiteInUse site(settings);
  // An hour old on arrival (max_age_s 5): not the ship's position now.
  site.offer(position_at(dds::utc_posix_ns_now() - 3600 * kSecond_ns));
  EXPECT_FALSE(site.current().site);
  EXPECT_EQ(site.refusals().stale, 1u);
}

TEST(SiteInUse, PositionFromTheFutureIsRefused) {
  const Settings settings = position_settings();
  SiteInUse site(settings);
  site.offer(position_at(dds::utc_posix_ns_now() + 3600 * kSecond_ns));
  EXPECT_FALSE(site.current().site);
  EXPECT_EQ(site.refusals().future, 1u);
}

TEST(SiteInUse, NonFinitePositionIsRefused) {
  const Settings settings = position_settings();
  SiteInUse site(settings);
  site.offer(position_at(dds::utc_posix_ns_now(), std::numeric_limits<double>::quiet_NaN()));
  EXPECT_FALSE(site.current().site);
  EXPECT_EQ(site.refusals().invalid, 1u);
}

TEST(SiteInUse, AgedByItsOwnTimeStampNotByItsArrival) {
  Fixture f;
  // 4 s old on arrival (max_age_s 5): used, for one more second of the clock.
  f.site.offer(position_at(kNow_ns - 4 * kSecond_ns));
  EXPECT_TRUE(f.site.current().site);
  f.now_ns += 900'000'000;  // 4.9 s old
  EXPECT_TRUE(f.site.current().site);
  f.now_ns += 200'000'000;  // 5.1 s old
  const SiteChoice stale = f.site.current();
  EXPECT_FALSE(stale.site);
  EXPECT_EQ(stale.why_none, "ShipPosition 5.1 s old (position.max_age_s 5)");
  ASSERT_EQ(f.warnings.size(), 1u);  // the one line when it went stale
  EXPECT_NE(f.warnings[0].find("ship position lost"), std::string::npos) << f.warnings[0];
  f.site.current();
  EXPECT_EQ(f.warnings.size(), 1u);
  // A position within max_future_s ahead of the clock (0.5 s, bound 1 s) is accepted.
  f.site.offer(position_at(f.now_ns + 500'000'000, 10.0));
  ASSERT_TRUE(f.site.current().site);
  EXPECT_NEAR(f.site.current().site->latitude_rad, deg_to_rad(10.0), 1e-15);
  // An older one than the one held is refused (out of order).
  f.site.offer(position_at(f.now_ns - kSecond_ns, 20.0));
  EXPECT_NEAR(f.site.current().site->latitude_rad, deg_to_rad(10.0), 1e-15);
  EXPECT_EQ(f.site.refusals().older, 1u);
}

TEST(SiteInUse, TheStaticSiteServesWhenThePositionIsStale) {
  Settings s = position_settings();
  s.site = astro::make_site_deg(5.0, 45.0, 0.0, "test");
  Fixture f(s);
  EXPECT_NEAR(f.site.current().site->latitude_rad, deg_to_rad(45.0), 1e-15);
  f.site.offer(position_at(kNow_ns));
  EXPECT_NEAR(f.site.current().site->latitude_rad, deg_to_rad(38.5), 1e-15);
  f.now_ns += 6 * kSecond_ns;
  const SiteChoice c = f.site.current();
  ASSERT_TRUE(c.site);
  EXPECT_NEAR(c.site->latitude_rad, deg_to_rad(45.0), 1e-15);
  EXPECT_EQ(c.why_none, "");
}

TEST(SiteInUse, EachRefusalCauseIsLoggedOnceThenAtMostOnceAMinute) {
  Fixture f;
  for (int i = 0; i < 100; ++i) {
    f.site.offer(position_at(kNow_ns - 3600 * kSecond_ns));                       // stale
    f.site.offer(position_at(kNow_ns + 3600 * kSecond_ns));                       // future
    f.site.offer(position_at(kNow_ns, std::numeric_limits<double>::infinity()));  // invalid
  }
  EXPECT_EQ(f.site.refusals().stale, 100u);
  EXPECT_EQ(f.site.refusals().future, 100u);
  EXPECT_EQ(f.site.refusals().invalid, 100u);
  ASSERT_EQ(f.warnings.size(), 3u);  // one per cause
  EXPECT_NE(f.warnings[0].find("stamped 3600.0 s ago (position.max_age_s 5)"), std::string::npos)
      << f.warnings[0];
  EXPECT_NE(f.warnings[1].find("stamped 3600.0 s ahead of the clock (position.max_future_s 1)"),
            std::string::npos)
      << f.warnings[1];
  EXPECT_NE(f.warnings[2].find("latitude"), std::string::npos) << f.warnings[2];
  // The frame says why it has no site: the last refusal.
  EXPECT_NE(f.site.current().why_none.find("ShipPosition invalid: "), std::string::npos)
      << f.site.current().why_none;
  // A minute later, one summary line for a cause that goes on.
  f.now_ns += 61 * kSecond_ns;
  f.site.offer(position_at(f.now_ns - 3600 * kSecond_ns));
  f.site.offer(position_at(f.now_ns - 3600 * kSecond_ns));
  ASSERT_EQ(f.warnings.size(), 4u);
  EXPECT_NE(f.warnings[3].find("(stale) 100 times since the last report"), std::string::npos)
      << f.warnings[3];
}

TEST(SiteInUse, AnotherSensorsPositionAndAStaticConfigurationAreIgnored) {
  Fixture f;
  dds::ShipPosition other = position_at(kNow_ns);
  dds::copy_bounded(other.sensor_id, "another-sensor");
  f.site.offer(other);
  EXPECT_FALSE(f.site.current().site);
  Settings fixed = position_settings();
  fixed.position.from_dds = false;
  Fixture g(fixed);
  g.site.offer(position_at(kNow_ns));
  EXPECT_FALSE(g.site.current().site);
  EXPECT_EQ(g.site.current().why_none, "");  // no position expected: no reason
}

// The frame's conditions carry why it has no site to its Attitude: solved, local_level_valid
// false, and the reason says why.
TEST(SiteInUse, TheAttitudeSaysWhyItHasNoLocalLevel) {
  Fixture f;
  f.site.offer(position_at(kNow_ns - 7 * kSecond_ns));  // refused: 7 s old
  ProcessedFrame frame;
  frame.solution.status = solve::SolveStatus::kValid;
  frame.conditions = solve::FrameConditions{};
  const SiteChoice choice = f.site.current();
  frame.conditions->site = choice.site;
  frame.conditions->site_missing_reason = choice.why_none;
  const dds::Attitude a = attitude_message(frame, "unit-site");
  EXPECT_EQ(a.status, startrack_ATTITUDE_VALID);
  EXPECT_FALSE(a.local_level_valid);
  EXPECT_EQ(dds::to_string(a.reason),
            "no local level: ShipPosition stamped 7.0 s ago (position.max_age_s 5)");
  // Without position.from_dds nothing is expected: no reason.
  frame.conditions->site_missing_reason.clear();
  EXPECT_EQ(dds::to_string(attitude_message(frame, "unit-site").reason), "");
}

}  // namespace
}  // namespace startrack::daemon
