#include "daemon/calibration/calibration_store.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <signal.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>

#include <nlohmann/json.hpp>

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

// One line per make_current(), fsynced: the order in which calibrations were in use.
void append_history(const fs::path& dir, const std::string& file_name) {
  const fs::path path = dir / kCalibrationHistoryName;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError(path.string() + " cannot be opened: " + std::strerror(errno));
  const std::string line = file_name + "\n";
  const bool written = ::write(fd, line.data(), line.size()) == static_cast<ssize_t>(line.size());
  const int write_errno = errno;
  const bool synced = written && ::fsync(fd) == 0;
  const int sync_errno = errno;
  ::close(fd);
  if (!written) throw InputError(path.string() + ": write failed: " + std::strerror(write_errno));
  if (!synced) throw InputError(path.string() + ": fsync failed: " + std::strerror(sync_errno));
}

std::vector<std::string> history_newest_first(const fs::path& dir) {
  std::vector<std::string> names;
  std::ifstream in(dir / kCalibrationHistoryName);
  std::string line;
  while (std::getline(in, line)) {
    // Only plain file names of this directory (a damaged line is skipped, never followed).
    if (!line.empty() && line.find('/') == std::string::npos && line != kCurrentCalibrationName)
      names.push_back(line);
  }
  std::reverse(names.begin(), names.end());
  return names;
}

// The pid of a temporary file of ours by its name, or 0 when the name is not one.
long temporary_pid(const std::string& name) {
  const auto digits_after = [&](std::size_t at) -> long {
    if (at >= name.size() || name.size() - at > 9) return 0;
    long pid = 0;
    for (std::size_t i = at; i < name.size(); ++i) {
      if (name[i] < '0' || name[i] > '9') return 0;
      pid = pid * 10 + (name[i] - '0');
    }
    return pid;
  };
  const std::string current_prefix = std::string(kCurrentCalibrationName) + ".tmp-";
  if (name.rfind(current_prefix, 0) == 0) return digits_after(current_prefix.size());
  const std::size_t tmp = name.rfind(".json.tmp.");
  if (tmp != std::string::npos && tmp > 0) return digits_after(tmp + 10);
  return 0;
}

bool process_alive(long pid) {
  if (pid == static_cast<long>(::getpid())) return false;  // not ours: we have written nothing
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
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
  // First the history (a failure there changes nothing), then the link.
  append_history(dir, file_name);
  std::error_code ec;
  fs::remove(temporary, ec);
  fs::create_symlink(file_name, temporary, ec);  // relative: the directory may move
  if (ec) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw InputError("cannot create the link " + temporary.string() + " -> " + file_name + ": " +
                     ec.message());
  }
  fs::rename(temporary, current, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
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

StartupCalibration load_startup_calibration(
    const fs::path& dir, const std::function<std::string(const calib::SensorModel&)>& usable) {
  StartupCalibration result;
  std::string current_target;
  try {
    std::optional<StoredCalibration> current = load_current_calibration(dir);
    if (!current) return result;
    current_target = current->path.filename().string();
    const std::string misfit = usable(*current->model);
    if (misfit.empty()) {
      result.calibration = std::move(current);
      return result;
    }
    result.fallback_reason =
        "current calibration " + current->id + " (" + current->path.string() + ") " + misfit;
  } catch (const InputError& e) {
    result.fallback_reason = e.what();
    std::error_code ec;
    const fs::path link = fs::read_symlink(dir / kCurrentCalibrationName, ec);
    if (!ec) current_target = link.filename().string();
  }
  // Candidates: the history (newest first), then every other stored calibration that is not
  // a dry run, newest created_utc first.
  std::vector<std::string> tried;
  const auto try_file = [&](const std::string& name) -> bool {
    if (name == current_target || std::find(tried.begin(), tried.end(), name) != tried.end())
      return false;
    tried.push_back(name);
    try {
      const calib::CalibrationRecord record = calib::read_calibration_file(dir / name);
      auto model = std::make_shared<const calib::SensorModel>(record.model);
      if (!usable(*model).empty()) return false;
      result.calibration = StoredCalibration{std::move(model), record.id, dir / name};
      return true;
    } catch (const InputError&) {
      return false;
    }
  };
  for (const std::string& name : history_newest_first(dir)) {
    if (try_file(name)) {
      result.fallback_reason += "; using " + result.calibration->id + " (the last good one of " +
                                kCalibrationHistoryName + ")";
      return result;
    }
  }
  struct Stored {
    std::string created_utc, name;
  };
  std::vector<Stored> stored;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind("cal-", 0) != 0 || it->path().extension() != ".json") continue;
    try {
      const calib::CalibrationRecord record = calib::read_calibration_file(it->path());
      if (record.provenance.value("dry_run", false)) continue;
      stored.push_back({record.created_utc, name});
    } catch (const InputError&) {
    } catch (const nlohmann::json::exception&) {
    }
  }
  std::sort(stored.begin(), stored.end(), [](const Stored& a, const Stored& b) {
    return a.created_utc != b.created_utc ? a.created_utc > b.created_utc : a.name > b.name;
  });
  for (const Stored& s : stored) {
    if (try_file(s.name)) {
      result.fallback_reason += "; using " + result.calibration->id +
                                " (the newest other valid calibration, created " + s.created_utc +
                                ")";
      return result;
    }
  }
  result.fallback_reason += "; no older valid calibration: using the configured model";
  return result;
}

std::optional<std::int64_t> made_current_ns(const fs::path& dir) {
  struct stat st {};
  if (::lstat((dir / kCurrentCalibrationName).c_str(), &st) != 0) return std::nullopt;
  return static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
}

std::optional<calib::HeadSetRecord> load_current_head_set(const fs::path& dir) {
  const fs::path current = dir / kCurrentCalibrationName;
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(current, ec))) return std::nullopt;
  std::ifstream in(current);
  if (!in) throw InputError(current.string() + " (the set calibration in use) cannot be opened");
  try {
    return calib::head_set_record_from_json(nlohmann::json::parse(in), current.string());
  } catch (const nlohmann::json::exception& e) {
    throw InputError(current.string() + ": not valid JSON (truncated?): " + e.what());
  }
}

std::vector<std::string> remove_stale_temporaries(const fs::path& dir) {
  std::vector<std::string> removed;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return removed;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const long pid = temporary_pid(name);
    if (pid <= 0 || process_alive(pid)) continue;
    std::error_code remove_ec;
    fs::remove(it->path(), remove_ec);
    if (remove_ec) {
      throw InputError("stale temporary file " + it->path().string() +
                       " cannot be removed: " + remove_ec.message());
    }
    removed.push_back(name);
  }
  if (ec) throw InputError("calibration directory " + dir.string() + ": " + ec.message());
  return removed;
}

}  // namespace startrack::daemon
