#pragma once
// Conversions between the daemon's plain types and the DDS samples of idl/startrack.idl.
// The DDS side of every value (units, frames, sign conventions) is defined in the IDL; this
// is the one place that maps to it.

#include <optional>
#include <string>

#include "adapters/dds/topic_traits.hpp"
#include "core/attitude/base_attitude_series.hpp"
#include "core/attitude/base_comparison.hpp"
#include "daemon/calibration/calibration_request.hpp"
#include "daemon/pipeline/pipeline.hpp"

namespace startrack::daemon {

// The Attitude sample of a processed frame.
dds::Attitude attitude_message(const ProcessedFrame& frame, const std::string& sensor_id);

// Star minus INS of a processed frame (core/attitude/base_comparison.hpp): with an attitude, a
// local level and a base reference; nullopt otherwise. The Attitude and SensorHealth both take
// it from here.
std::optional<attitude::StarMinusBase> star_minus_base_of(const ProcessedFrame& frame);

// A BaseAttitude from the wire as the series takes it (judged there, not here).
attitude::BaseAttitudeSample base_sample_from_message(const dds::BaseAttitude& message);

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
