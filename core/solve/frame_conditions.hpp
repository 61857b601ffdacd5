#pragma once
// The conditions of one frame (FrameConditions, core/solve/frame_solver.hpp) from its UTC:
// time scales through an IERS table (DUT1 and polar motion) or a fixed DUT1, the site in
// use (the configured one or the latest ShipPosition: the caller picks) and the weather.
// Computed ONCE per frame and carried with its result to every consumer (the solver, the
// publisher, the calibration). Pure.

#include <cstdint>
#include <optional>
#include <string>

#include "core/astro/earth_orientation.hpp"
#include "core/astro/site.hpp"
#include "core/solve/frame_solver.hpp"

namespace startrack::solve {

// How UTC becomes the other time scales.
struct TimeReference {
  const astro::IersTable* iers = nullptr;   // when set: DUT1 and polar motion from it
  double dut1_s = 0.0;                      // else this DUT1 (no polar motion)
  std::string dut1_source = "time.dut1_s";  // names dut1_s in messages
};

// UTC from POSIX ns through astro::utc_from_posix_ns (core/astro/posix_time.hpp). Throws
// InputError for a time outside the IERS table.
FrameConditions frame_conditions(std::int64_t utc_posix_ns, const TimeReference& time,
                                 std::optional<astro::Site> site,
                                 std::optional<astro::Weather> weather);

}  // namespace startrack::solve
