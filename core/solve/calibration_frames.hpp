#pragma once
// Solved frames -> calibration frames: each matched star's catalog astrometry taken to the
// reference place the calibration fit needs, at the frame's time. The one conversion used
// by the daemon's remote calibration (daemon/calibration) and by `startrack calibrate` on
// image files, so both fit the same data. Pure: no threads, no I/O.
//
//   leading  observed place (diurnal aberration, Earth rotation, refraction from the weather
//            when pressure > 0) at the site, as a local east-north-up unit vector
//            (calib::ReferenceFrame::kObservedEnu), with the known attitude of the base to
//            local NED (`ned_from_base`; identity = leveled and north-aligned).
//   optical  geocentric apparent direction in GCRS axes (calib::ReferenceFrame::kGcrsApparent).
//
// The time scales are recomputed from the frame's UTC with `dut1_s`, so a DUT1 given for the
// calibration applies to the references.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/astro/site.hpp"
#include "core/astro/time_scales.hpp"
#include "core/calib/calibration_data.hpp"
#include "core/solve/frame_solver.hpp"

namespace startrack::solve {

// The matched stars of one solved frame and its mid-exposure time (what a calibration keeps
// of a FrameSolution).
struct MatchedFrame {
  std::string name;  // file name or "frame N", for messages
  astro::TimeScales time;
  std::vector<SolvedStar> stars;
};

// Throws InputError (naming the frame) when the site or the weather is impossible, or DUT1
// exceeds 0.9 s.
calib::CalibrationFrame leading_calibration_frame(
    const MatchedFrame& frame, const astro::Site& site, const astro::Weather& weather,
    double dut1_s, const Eigen::Matrix3d& ned_from_base = Eigen::Matrix3d::Identity());

calib::CalibrationFrame optical_calibration_frame(const MatchedFrame& frame, double dut1_s);

}  // namespace startrack::solve
