#include "core/solve/frame_conditions.hpp"

#include "core/astro/posix_time.hpp"

namespace startrack::solve {

FrameConditions frame_conditions(std::int64_t utc_posix_ns, const TimeReference& time,
                                 std::optional<astro::Site> site,
                                 std::optional<astro::Weather> weather) {
  FrameConditions c;
  const astro::TwoPartJd utc = astro::utc_from_posix_ns(utc_posix_ns);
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
