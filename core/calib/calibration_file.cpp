#include "core/calib/calibration_file.hpp"

#include <fcntl.h>
#include <openssl/sha.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/common/input_error.hpp"

namespace startrack::calib {

namespace {

constexpr const char* kFormat = "startrack-calibration";
constexpr int kVersion = 1;

}  // namespace

std::string calibration_content_id(nlohmann::json document) {
  document.erase("id");
  const std::string text = document.dump();
  unsigned char digest[SHA256_DIGEST_LENGTH];
  SHA256(reinterpret_cast<const unsigned char*>(text.data()), text.size(), digest);
  static const char* hex = "0123456789abcdef";
  std::string id = "cal-";
  for (int i = 0; i < 8; ++i) {
    id += hex[digest[i] >> 4];
    id += hex[digest[i] & 15];
  }
  return id;
}

nlohmann::json to_json(const CalibrationRecord& r) {
  nlohmann::json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  if (!r.id.empty()) j["id"] = r.id;
  j["created_utc"] = r.created_utc;
  j["software_version"] = r.software_version;
  j["mode"] = r.mode;
  const NominalGeometry& g = r.model.geometry();
  nlohmann::json m;
  m["type"] = r.model.name();
  m["geometry"] = {
      {"width_px", g.width_px}, {"height_px", g.height_px}, {"focal_length_px", g.focal_length_px}};
  m["param_names"] = param_names(r.model.type());
  m["params"] = std::vector<double>(r.model.params().begin(), r.model.params().end());
  m["param_free"] = r.param_free;
  nlohmann::json cov = nlohmann::json::array();
  for (Eigen::Index a = 0; a < r.covariance.rows(); ++a) {
    std::vector<double> row(static_cast<std::size_t>(r.covariance.cols()));
    for (Eigen::Index b = 0; b < r.covariance.cols(); ++b) {
      row[static_cast<std::size_t>(b)] = r.covariance(a, b);
    }
    cov.push_back(row);
  }
  m["covariance"] = cov;
  j["model"] = m;
  j["statistics"] = r.statistics;
  j["provenance"] = r.provenance;
  j["warnings"] = r.warnings;
  return j;
}

void finalize_record(CalibrationRecord& record) {
  record.id.clear();
  record.id = calibration_content_id(to_json(record));
}

CalibrationRecord record_from_json(const nlohmann::json& j, const std::string& source) {
  const auto fail = [&](const std::string& what) -> void {
    throw InputError("calibration file " + source + ": " + what);
  };
  try {
    if (!j.is_object() || j.value("format", "") != kFormat) {
      fail("not a startrack calibration (\"format\" is not \"startrack-calibration\")");
    }
    if (j.value("version", 0) != kVersion) {
      fail("version " + j.value("version", nlohmann::json()).dump() +
           " is not supported (expected 1)");
    }
    CalibrationRecord r;
    r.id = j.at("id").get<std::string>();
    r.created_utc = j.at("created_utc").get<std::string>();
    r.software_version = j.value("software_version", "");
    r.mode = j.at("mode").get<std::string>();
    if (r.mode != "optical" && r.mode != "leading")
      fail("mode \"" + r.mode + "\" is not optical or leading");
    const nlohmann::json& m = j.at("model");
    const SensorModelType type =
        sensor_model_type_from_string(m.at("type").get<std::string>(), source + " model.type");
    const NominalGeometry g{m.at("geometry").at("width_px").get<int>(),
                            m.at("geometry").at("height_px").get<int>(),
                            m.at("geometry").at("focal_length_px").get<double>()};
    const auto names = m.at("param_names").get<std::vector<std::string>>();
    if (names != param_names(type)) {
      fail("model.param_names do not match the " + std::string(to_string(type)) + " model");
    }
    const auto params = m.at("params").get<std::vector<double>>();
    const int n = num_params(type);
    if (static_cast<int>(params.size()) != n) {
      fail("model.params has " + std::to_string(params.size()) + " values, the " + to_string(type) +
           " model has " + std::to_string(n));
    }
    r.model = SensorModel(type, g, params, "calibration file " + source);
    r.param_free = m.at("param_free").get<std::vector<bool>>();
    if (static_cast<int>(r.param_free.size()) != n) fail("model.param_free has the wrong length");
    const auto cov = m.at("covariance").get<std::vector<std::vector<double>>>();
    if (static_cast<int>(cov.size()) != n)
      fail("model.covariance is not " + std::to_string(n) + " x " + std::to_string(n));
    r.covariance.resize(n, n);
    for (int a = 0; a < n; ++a) {
      if (static_cast<int>(cov[static_cast<std::size_t>(a)].size()) != n) {
        fail("model.covariance row " + std::to_string(a) + " has the wrong length");
      }
      for (int b = 0; b < n; ++b) {
        r.covariance(a, b) = cov[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)];
      }
    }
    if (!r.covariance.allFinite()) fail("model.covariance has a non-finite value");
    for (int a = 0; a < n; ++a) {
      const std::string name = names[static_cast<std::size_t>(a)];
      if (r.covariance(a, a) < 0.0) fail("the variance of " + name + " is negative");
      if (!r.param_free[static_cast<std::size_t>(a)] && r.covariance(a, a) != 0.0) {
        fail(name + " is marked fixed but has a variance");
      }
      for (int b = 0; b < a; ++b) {
        const double s = std::sqrt(r.covariance(a, a) * r.covariance(b, b));
        if (std::fabs(r.covariance(a, b) - r.covariance(b, a)) > 1e-9 * s + 1e-300) {
          fail("model.covariance is not symmetric at (" + name + ", " +
               names[static_cast<std::size_t>(b)] + ")");
        }
        if (std::fabs(r.covariance(a, b)) > s * (1.0 + 1e-9)) {
          fail("model.covariance has a correlation above 1 at (" + name + ", " +
               names[static_cast<std::size_t>(b)] + ")");
        }
      }
    }
    r.statistics = j.value("statistics", nlohmann::json::object());
    r.provenance = j.value("provenance", nlohmann::json::object());
    r.warnings = j.value("warnings", std::vector<std::string>{});
    const std::string expected = calibration_content_id(j);
    if (expected != r.id) {
      fail("its id " + r.id + " does not match its content (" + expected +
           "): the file was edited or damaged after it was written");
    }
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw InputError("calibration file " + source + ": " + e.what());
  }
}

namespace {

[[noreturn]] void io_error(const std::string& what, const std::filesystem::path& p) {
  throw InputError("calibration file " + p.string() + ": " + what + ": " + std::strerror(errno));
}

// The rename is durable only once the directory is: an fsync error is an error.
void fsync_directory(const std::filesystem::path& dir, const std::filesystem::path& file) {
  const std::filesystem::path name = dir.empty() ? std::filesystem::path(".") : dir;
  const int fd = ::open(name.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) io_error("cannot open its directory " + name.string() + " for fsync", file);
  const int rc = ::fsync(fd);
  const int saved = errno;
  ::close(fd);
  if (rc != 0) {
    errno = saved;
    io_error("fsync of its directory " + name.string() + " failed", file);
  }
}

// Removes the temporary file of a write that failed, then reports the failure.
[[noreturn]] void failed_write(const std::string& what, const std::filesystem::path& tmp,
                               const std::filesystem::path& path) {
  const int saved = errno;
  ::unlink(tmp.c_str());
  errno = saved;
  io_error(what, path);
}

}  // namespace

namespace {

// The first half of an atomic write: `text` in <path>.tmp.<pid>, written and fsynced.
// Returns the temporary file's path.
std::filesystem::path write_temporary(const std::string& text, const std::filesystem::path& path) {
  const std::filesystem::path tmp =
      path.string() + ".tmp." + std::to_string(static_cast<long>(::getpid()));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) io_error("cannot create " + tmp.string(), path);
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t w = ::write(fd, text.data() + done, text.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      const int saved = errno;
      ::close(fd);
      errno = saved;
      failed_write("write of " + tmp.string() + " failed", tmp, path);
    }
    done += static_cast<std::size_t>(w);
  }
  if (::fsync(fd) != 0) {
    const int saved = errno;
    ::close(fd);
    errno = saved;
    failed_write("fsync of " + tmp.string() + " failed", tmp, path);
  }
  if (::close(fd) != 0) failed_write("close of " + tmp.string() + " failed", tmp, path);
  return tmp;
}

// The second half: the temporary file renamed over `path`, the directory fsynced.
void rename_into_place(const std::filesystem::path& tmp, const std::filesystem::path& path) {
  if (::rename(tmp.c_str(), path.c_str()) != 0)
    failed_write("rename of " + tmp.string() + " failed", tmp, path);
  fsync_directory(path.parent_path(), path);
}

}  // namespace

void write_calibration_file(const CalibrationRecord& record, const std::filesystem::path& path) {
  if (record.id.empty()) throw InputError("calibration record without id (call finalize_record)");
  const std::filesystem::path tmp = write_temporary(to_json(record).dump(2) + "\n", path);
  std::error_code ec;
  if (std::filesystem::exists(path)) {
    // Keep the previous calibration under its own id (a hard link: `path` stays complete).
    std::string previous_id = "unreadable";
    try {
      previous_id = read_calibration_file(path).id;
    } catch (const InputError&) {
    }
    std::filesystem::path kept = path;
    kept.replace_extension();
    kept += "." + previous_id + ".json";
    if (!std::filesystem::exists(kept)) {
      std::filesystem::create_hard_link(path, kept, ec);
      if (ec) std::filesystem::copy_file(path, kept, ec);
      if (ec) {
        ::unlink(tmp.c_str());
        throw InputError("calibration file " + path.string() +
                         ": cannot keep the previous one as " + kept.string() + ": " +
                         ec.message());
      }
    }
  }
  rename_into_place(tmp, path);
}

void write_json_file(const nlohmann::json& document, const std::filesystem::path& path) {
  rename_into_place(write_temporary(document.dump(2) + "\n", path), path);
}

CalibrationRecord read_calibration_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError("calibration file " + path.string() + ": cannot be opened");
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text.str());
  } catch (const nlohmann::json::exception& e) {
    throw InputError("calibration file " + path.string() +
                     ": not valid JSON (truncated?): " + e.what());
  }
  return record_from_json(j, path.string());
}

}  // namespace startrack::calib
