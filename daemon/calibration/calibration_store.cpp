#include "daemon/calibration/calibration_store.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include "core/common/input_error.hpp"

namespace startrack::daemon {

namespace fs = std::filesystem;

namespace {

void fsync_directory(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) {
    throw InputError("calibration directory " + dir.string() +
                     " cannot be opened for fsync: " + std::strerror(errno));
  }
  const int rc = ::fsync(fd);
  const int saved = errno;
  ::close(fd);
  if (rc != 0) {
    throw InputError("fsync of calibration directory " + dir.string() +
                     " failed: " + std::strerror(saved));
  }
}

}  // namespace

fs::path store_calibration(const calib::CalibrationRecord& record, const fs::path& dir) {
  if (record.id.empty()) throw InputError("store_calibration: the record has no id (finalize it)");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    throw InputError("calibration directory " + dir.string() +
                     " cannot be created: " + ec.message());
  }
  const fs::path path = dir / (record.id + ".json");
  calib::write_calibration_file(record, path);
  return path;
}

void make_current(const fs::path& dir, const std::string& file_name) {
  const fs::path current = dir / kCurrentCalibrationName;
  const fs::path temporary =
      dir / (std::string(kCurrentCalibrationName) + ".tmp-" + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove(temporary, ec);
  fs::create_symlink(file_name, temporary, ec);  // relative: the directory may move
  if (ec) {
    throw InputError("cannot create the link " + temporary.string() + " -> " + file_name + ": " +
                     ec.message());
  }
  fs::rename(temporary, current, ec);
  if (ec) {
    fs::remove(temporary);
    throw InputError("cannot replace " + current.string() + ": " + ec.message());
  }
  fsync_directory(dir);
}

std::optional<StoredCalibration> load_current_calibration(const fs::path& dir) {
  const fs::path current = dir / kCurrentCalibrationName;
  std::error_code ec;
  const fs::file_status link = fs::symlink_status(current, ec);
  if (ec || !fs::exists(link)) return std::nullopt;
  fs::path target = current;
  if (fs::is_symlink(link)) {
    target = fs::read_symlink(current, ec);
    if (ec) throw InputError("cannot read the link " + current.string() + ": " + ec.message());
    if (target.is_relative()) target = dir / target;
    if (!fs::exists(target)) {
      throw InputError(current.string() + " points at " + target.string() +
                       ", which does not exist");
    }
  }
  calib::CalibrationRecord record = calib::read_calibration_file(target);
  StoredCalibration stored;
  stored.model = std::make_shared<const calib::SensorModel>(record.model);
  stored.id = record.id;
  stored.path = target;
  return stored;
}

}  // namespace startrack::daemon
