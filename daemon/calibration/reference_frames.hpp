#pragma once
// The calibration frames of the daemon's collected solutions: each matched star's catalog
// astrometry taken to the reference place the fit needs, at the frame's time.
//
//   leading  observed place (diurnal aberration, Earth rotation, refraction from the weather
//            when pressure > 0) at the site, as a local east-north-up unit vector
//            (ReferenceFrame::kObservedEnu), with ned_from_base = identity: the base is
//            leveled and north-aligned during a leading-mode calibration.
//   optical  geocentric apparent direction in GCRS axes (ReferenceFrame::kGcrsApparent).
//
// The time scales are recomputed from the frame's UTC with `dut1_s`, so a request's DUT1
// override applies to the references.

#include <string>
#include <vector>

#include "core/astro/site.hpp"
#include "core/astro/time_scales.hpp"
#include "core/calib/calibration_data.hpp"
#include "core/solve/frame_solver.hpp"

namespace startrack::daemon {

// What the manager keeps of one solved frame while collecting (copied on the publisher's
// thread, converted later on the manager's own thread).
struct CollectedFrame {
  std::string name;
  astro::TimeScales time;
  std::vector<solve::SolvedStar> stars;
};

// Throws InputError (naming the frame) when the site or weather is impossible.
calib::CalibrationFrame leading_calibration_frame(const CollectedFrame& frame,
                                                  const astro::Site& site,
                                                  const astro::Weather& weather, double dut1_s);

calib::CalibrationFrame optical_calibration_frame(const CollectedFrame& frame, double dut1_s);

}  // namespace startrack::daemon
