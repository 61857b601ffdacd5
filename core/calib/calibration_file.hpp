#pragma once
// Calibration files (JSON, docs/calibration.md): the fitted model with its parameters,
// covariance, statistics and provenance, and a unique id. Written atomically (temporary file,
// fsync, rename, fsync of the directory) with the previous calibration kept under its id;
// loading validates and names what is wrong.
//
// The id is "cal-" + the first 16 hex digits of the SHA-256 of the document without its id
// (which includes the creation time), so a file edited by hand no longer matches its id and
// is refused.

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/calib/sensor_model.hpp"

namespace startrack::calib {

struct CalibrationRecord {
  std::string id;           // filled by finalize_record / read from the file
  std::string created_utc;  // ISO 8601
  std::string software_version;
  std::string mode;  // "optical" or "leading"
  SensorModel model = SensorModel::nominal(SensorModelType::kPhysical, {1, 1, 1.0});
  std::vector<bool> param_free;  // per parameter
  Eigen::MatrixXd covariance;    // parameter covariance, units of the parameters
  nlohmann::json statistics = nlohmann::json::object();  // in-sample, out-of-sample, ...
  nlohmann::json provenance = nlohmann::json::object();  // frames, times, site, weather
  std::vector<std::string> warnings;
};

// The JSON document of a record (with its id when set).
nlohmann::json to_json(const CalibrationRecord& record);

// The id of a document: "cal-" + 16 hex digits of the SHA-256 of its JSON text without the
// "id" member (any id present is ignored).
std::string calibration_content_id(nlohmann::json document);

// Sets record.id from the content (see above). Call after every other field is set.
void finalize_record(CalibrationRecord& record);

// Parses and validates a document; throws InputError naming `source` and the first problem
// (missing field, unknown model, parameter count or names, covariance shape, not symmetric,
// negative variance, non-finite numbers, id not matching the content).
CalibrationRecord record_from_json(const nlohmann::json& document, const std::string& source);

// Writes `record` to `path` atomically. When `path` exists, the previous file is kept as
// <stem>.<previous id>.json next to it (hard link made before the rename, so `path` always
// holds a complete calibration). Throws InputError on I/O failure.
void write_calibration_file(const CalibrationRecord& record, const std::filesystem::path& path);

// Reads and validates a calibration file.
CalibrationRecord read_calibration_file(const std::filesystem::path& path);

// Writes any JSON document to `path` atomically (temporary file, fsync, rename, fsync of the
// directory), replacing `path` when it exists (e.g. a set record, core/calib/head_set_fit.hpp,
// whose name is its content id). Throws InputError on I/O failure.
void write_json_file(const nlohmann::json& document, const std::filesystem::path& path);

}  // namespace startrack::calib
