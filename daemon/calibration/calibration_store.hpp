#pragma once
// The daemon's calibration directory:
//   <dir>/<id>.json   every calibration the daemon produced (write_calibration_file: atomic)
//   <dir>/current.json  symbolic link to the one in use, replaced atomically (a new link
//                       under a temporary name, then rename(2) over the old one, then fsync of
//                       the directory), so a crash leaves either the old or the new pointer.
//   <dir>/current.history  the file names current.json was pointed at, oldest first, one a
//                       line (appended by make_current): the known-good fallbacks.
// At start-up the daemon loads current.json, so a refit survives a restart; when it (or its
// target) is corrupt it starts with the last good one instead (load_startup_calibration).
// Interrupted writes leave <name>.json.tmp.<pid> and current.json.tmp-<pid>:
// remove_stale_temporaries() deletes those whose process is gone.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/calib/calibration_file.hpp"
#include "core/calib/head_set_fit.hpp"
#include "core/calib/sensor_model.hpp"

namespace startrack::daemon {

inline constexpr const char* kCurrentCalibrationName = "current.json";
inline constexpr const char* kCalibrationHistoryName = "current.history";

struct StoredCalibration {
  std::shared_ptr<const calib::SensorModel> model;
  std::string id;
  std::filesystem::path path;  // the file current.json points at
};

// Writes a finalized record (id set) to <dir>/<id>.json, creating `dir` when missing.
// Returns the path. Throws InputError on I/O failure or when the record has no id.
std::filesystem::path store_calibration(const calib::CalibrationRecord& record,
                                        const std::filesystem::path& dir);

// Points <dir>/current.json at <dir>/<file_name> atomically and appends `file_name` to
// <dir>/current.history. Throws InputError on failure.
void make_current(const std::filesystem::path& dir, const std::string& file_name);

// The calibration <dir>/current.json points at; nullopt when there is none. Throws
// InputError (naming the file) when it exists but cannot be read or fails validation.
std::optional<StoredCalibration> load_current_calibration(const std::filesystem::path& dir);

}  // namespace startrack::daemon

namespace startrack::daemon {

// The calibration to start with and, when it is not current.json's, why.
struct StartupCalibration {
  std::optional<StoredCalibration> calibration;  // nullopt: none usable (the configured model)
  // Empty when current.json was used (or there is none); otherwise the error of current.json
  // and which calibration replaced it ("... ; using cal-1234 (the last good one)" or "...;
  // no older valid calibration: using the configured model").
  std::string fallback_reason;
};

// current.json when it loads and `usable` accepts it; else the newest file of
// current.history that does (skipping current.json's own target), then the newest other
// <dir>/cal-*.json that is not a dry run (by created_utc). `usable` returns "" to accept a
// model or the reason it does not fit (e.g. another detector size). Never throws for a
// corrupt file: that is what fallback_reason reports.
StartupCalibration load_startup_calibration(
    const std::filesystem::path& dir,
    const std::function<std::string(const calib::SensorModel&)>& usable);

// When <dir>/current.json was made current (the link's own modification time, UTC POSIX
// ns): nullopt when there is none. A head's own calibration and the set's are compared by it
// at start-up (the later one is the head's model).
std::optional<std::int64_t> made_current_ns(const std::filesystem::path& dir);

// The set record <dir>/current.json points at (a head-set record, core/calib/head_set_fit.hpp),
// with its id; nullopt when there is none. Throws InputError naming the file when it cannot
// be read or fails validation.
std::optional<calib::HeadSetRecord> load_current_head_set(const std::filesystem::path& dir);

// Deletes the temporary files of interrupted writes in `dir` (<name>.json.tmp.<pid> of
// write_calibration_file, current.json.tmp-<pid> of make_current) whose pid is not a live
// process, or is this process's own (a previous owner of the pid). Returns the names
// removed. Throws InputError naming the file when one cannot be removed.
std::vector<std::string> remove_stale_temporaries(const std::filesystem::path& dir);

}  // namespace startrack::daemon
