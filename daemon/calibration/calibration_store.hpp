#pragma once
// The daemon's calibration directory:
//   <dir>/<id>.json   every calibration the daemon produced (write_calibration_file: atomic)
//   <dir>/current.json  symbolic link to the one in use, replaced atomically (a new link
//                       under a temporary name, then rename(2) over the old one, then fsync of
//                       the directory), so a crash leaves either the old or the new pointer.
// At start-up the daemon loads current.json, so a refit survives a restart.

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "core/calib/calibration_file.hpp"
#include "core/calib/sensor_model.hpp"

namespace startrack::daemon {

inline constexpr const char* kCurrentCalibrationName = "current.json";

struct StoredCalibration {
  std::shared_ptr<const calib::SensorModel> model;
  std::string id;
  std::filesystem::path path;  // the file current.json points at
};

// Writes a finalized record (id set) to <dir>/<id>.json, creating `dir` when missing.
// Returns the path. Throws InputError on I/O failure or when the record has no id.
std::filesystem::path store_calibration(const calib::CalibrationRecord& record,
                                        const std::filesystem::path& dir);

// Points <dir>/current.json at <dir>/<file_name> atomically. Throws InputError on failure.
void make_current(const std::filesystem::path& dir, const std::string& file_name);

// The calibration <dir>/current.json points at; nullopt when there is none. Throws
// InputError (naming the file) when it exists but cannot be read or fails validation.
std::optional<StoredCalibration> load_current_calibration(const std::filesystem::path& dir);

}  // namespace startrack::daemon
