#include "core/solve/frame_conditions.hpp"

namespace startrack::solve {

astro::TwoPartJd utc_of_posix_ns(std::int64_t utc_posix_ns) {
  // POSIX time counts UTC days of exactly 86400 s: JD = 2440587.5 + t / 86400.
  const std::int64_t ns_per_day = 86'400'000'000'000LL;
  const std::int64_t days = utc_posix_ns / ns_per_day;
  const std::int64_t rest = utc_posix_ns % ns_per_day;
  return {2440587.5 + static_cast<double>(days), static_cast<double>(rest) / 8.64e13};
}

FrameConditions frame_conditions(std::int64_t utc_posix_ns, const TimeReference& time,
                                 std::optional<astro::Site> site,
                                 std::optional<astro::Weather> weather) {
  FrameConditions c;
  const astro::TwoPartJd utc = utc_of_posix_ns(utc_posix_ns);
  if (time.iers != nullptr) {
    c.time = astro::time_scales_from_iers(utc, *time.iers);
    c.eop = time.iers->at(utc);
  } else {
    c.time = astro::time_scales_from_utc(utc, time.dut1_s, time.dut1_source);
  }
  c.site = std::move(site);
  c.weather = std::move(weather);
  return c;
}

}  // namespace startrack::solve
