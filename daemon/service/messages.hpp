#pragma once
// Conversions between the daemon's plain types and the DDS samples of idl/startrack.idl.
// The DDS side of every value (units, frames, sign conventions) is defined in the IDL; this
// is the one place that maps to it.

#include <string>

#include "adapters/dds/topic_traits.hpp"
#include "daemon/calibration/calibration_request.hpp"
#include "daemon/pipeline/pipeline.hpp"

namespace startrack::daemon {

// The Attitude sample of a processed frame.
dds::Attitude attitude_message(const ProcessedFrame& frame, const std::string& sensor_id);

// The CalibrationStatus sample of a manager update.
dds::CalibrationStatus status_message(const CalibrationStatusUpdate& update,
                                      const std::string& sensor_id);

// A request from the wire as the manager takes it. Never throws: a value the manager cannot
// take (an enum out of range, a string that is not NUL-terminated within its bound) comes
// back as a request whose problem `wire_problem` names; the manager then rejects it.
struct WireRequest {
  std::string sensor_id;
  CalibrationRequestSpec spec;
  std::string wire_problem;  // "" when the sample itself is well formed
  bool cancel = false;       // a cancel of the running request spec.request_id
};
WireRequest request_from_message(const dds::CalibrationRequest& message);

}  // namespace startrack::daemon
