#pragma once
// JSON of the DDS samples for the CLI (`startrack monitor --json`) and logs. Angles are
// converted at this edge and every field name carries its unit: ra_deg, dec_deg,
// sigma_cross_boresight_arcsec, residual_rms_arcsec, latency_s, ... Times appear three
// ways: ISO 8601 UTC ("*_utc"), utc_posix_ns and tai_ns. Enums are lower-case names
// (enum_names.hpp). NaN (unknown) becomes null. The quaternion stays scalar first
// base_from_icrs, the covariance row-major in rad^2 (as in the IDL).

#include <nlohmann/json.hpp>

#include "adapters/dds/topic_traits.hpp"

namespace startrack::dds {

nlohmann::json timestamp_to_json(const Timestamp& t);  // {utc, utc_posix_ns, tai_ns}
nlohmann::json attitude_to_json(const Attitude& a);
nlohmann::json health_to_json(const SensorHealth& h);
nlohmann::json status_to_json(const CalibrationStatus& s);
nlohmann::json request_to_json(const CalibrationRequest& r);

}  // namespace startrack::dds
