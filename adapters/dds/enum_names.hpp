#pragma once
// Lower-case names of the IDL enums for logs, the CLI and JSON ("valid", "tracking",
// "collecting", ...): the enumerator without its prefix. A value this build does not know
// (a newer peer) reads "unknown(<n>)". The *_from_string() parsers accept exactly those
// names and throw InputError naming `source` otherwise. The core enums map to these in one
// switch each (daemon/service/messages.cpp: SolveStatus, SolveMode, FrameTimeSource).

#include <string>
#include <string_view>

#include "adapters/dds/topic_traits.hpp"

namespace startrack::dds {

std::string to_string(startrack_AttitudeStatus v);    // valid, no_stars, not_identified, degraded
std::string to_string(startrack_AttitudeMode v);      // lost_in_space, tracking
std::string to_string(startrack_FrameTimeSource v);   // simulated, ptp, host_corrected, file
std::string to_string(startrack_CalibrationMode v);   // optical, leading
std::string to_string(startrack_CalibrationState v);  // idle, collecting, ..., dry_run_done
std::string to_string(startrack_CameraState v);       // connecting, streaming, lost, ...

startrack_CalibrationMode calibration_mode_from_string(std::string_view text,
                                                       std::string_view source);

// True for the states that end a request: applied, rejected, failed, dry_run_done.
bool is_final(startrack_CalibrationState v);

}  // namespace startrack::dds
