#pragma once
// Solved frames -> calibration frames: each matched star's catalog astrometry taken to the
// reference place the calibration fit needs, at the frame's time. The one conversion used
// by the daemon's remote calibration (daemon/calibration) and by `startrack calibrate` on
// image files, so both fit the same data. Pure: no threads, no I/O.
//
//   leading  observed place (diurnal aberration, Earth rotation, refraction from the weather
//            when pressure > 0) at the site, as a local east-north-up unit vector
//            (calib::ReferenceFrame::kObservedEnu), with the known attitude of the base to
//            local NED: the frame's own base reference (FrameConditions::base_reference,
//            an INS interpolated to mid-exposure, with its rate) when it has one, else
//            `ned_from_base` (identity = leveled and north-aligned, the default). A frame
//            whose base reference is missing for a reason (an INS configured, its samples
//            stale or a gap) is refused.
//   optical  geocentric apparent direction in GCRS axes (calib::ReferenceFrame::kGcrsApparent).
//
// The conditions are the frame's own, as the solver used them (FrameConditions): its time
// scales (UT1 from the IERS table or a configured DUT1), its polar motion (eop), its site
// (configured, or the ShipPosition current at that frame) and its weather (none or pressure
// 0 = no refraction). Nothing is recomputed here, so the references of a calibration are
// those of the solved attitude. A calibration that overrides a condition (a request's site or
// DUT1, the CLI's options) changes the frame's conditions before the conversion.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/astro/site.hpp"
#include "core/astro/time_scales.hpp"
#include "core/calib/calibration_data.hpp"
#include "core/solve/frame_solver.hpp"

namespace startrack::solve {

// The matched stars of one solved frame and its conditions (what a calibration keeps of a
// FrameSolution).
struct MatchedFrame {
  std::string name;            // file name or "frame N", for messages
  FrameConditions conditions;  // as the solver used them; the time is required
  std::vector<SolvedStar> stars;
};

// Throws InputError (naming the frame) when the frame has no time or no site, its base
// reference is missing for a reason, or the site, the weather or the polar motion is
// impossible.
calib::CalibrationFrame leading_calibration_frame(
    const MatchedFrame& frame, const Eigen::Matrix3d& ned_from_base = Eigen::Matrix3d::Identity());

// Throws InputError (naming the frame) when the frame has no time.
calib::CalibrationFrame optical_calibration_frame(const MatchedFrame& frame);

// The frame's conditions with UT1 - UTC replaced by `dut1_s` (time scales recomputed from
// the frame's UTC, eop.dut1_s set, polar motion kept), for a calibration that gives its own
// DUT1. Throws InputError naming `source` when |dut1_s| > 0.9 s or the frame has no time.
FrameConditions with_dut1(FrameConditions conditions, double dut1_s, const std::string& source);

}  // namespace startrack::solve
