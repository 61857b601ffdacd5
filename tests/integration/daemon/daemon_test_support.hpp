#pragma once
// Shared pieces of the startrackd integration tests: a scratch folder, the configuration
// written into it, the simulator's truth file, and the DDS subscriber side.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/participant.hpp"
#include "adapters/dds/topic.hpp"
#include "core/attitude/wahba.hpp"
#include "core/common/units.hpp"
#include "tests/integration/support/child_process.hpp"

namespace startrack::testing {

inline std::filesystem::path scratch_dir(const std::string& name) {
  std::string pattern =
      (std::filesystem::temp_directory_path() / ("startrack-" + name + "-XXXXXX")).string();
  if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  return pattern;
}

struct DaemonConfig {
  std::string sensor_id = "it-sensor";
  std::string profile = "ship";  // sim motion profile
  double frame_rate_hz = 4.0;
  int workers = 2;
  std::string model_params =
      "{k1: -0.05, p1: 1.0e-5, rx_arcsec: 60.0, ry_arcsec: 30.0, rz_arcsec: -90.0}";
  // The daemon's static site ("" = none).
  std::string site = "{lon_deg: 121.394444, lat_deg: 38.522222, height_m: 50.0}";
  std::string start_time = "2026-12-13T20:00:00Z";  // sim frame 0 (mid-exposure)
  std::string sim_extra;    // appended to the sim source's section (4-space indented YAML)
  std::string sensor_file;  // the sim source's sensor file ("" = config/sensors/wide-10deg.yaml)
  std::string extra;        // appended YAML
};

// The configuration of a daemon on the sim source with the 10 deg sensor
// (config/sensors/wide-10deg.yaml, whose true model the default model_params repeat).
inline std::filesystem::path write_config(const std::filesystem::path& dir, const DaemonConfig& c) {
  const std::string state = STARTRACK_STATE_DIR;
  std::ofstream out(dir / "startrackd.yaml");
  out << "sensor_id: " << c.sensor_id << "\n"
      << "log_level: debug\n"
      << "state_dir: " << dir.string() << "\n"
      << "catalog: " << state << "/catalog.stcat\n"
      << "database: " << state << "/wide-10deg.stpdb\n"
      << "sensor_model:\n  type: physical\n  width_px: 1024\n  height_px: 1024\n  fov_deg: 10.0\n"
      << "  params: " << c.model_params << "\n"
      << (c.site.empty() ? std::string() : "site: " + c.site + "\n")
      << "pipeline: {workers: " << c.workers << ", queue_capacity: 4}\n"
      << "health: {period_s: 0.5}\n"
      << "source:\n  type: sim\n  sim:\n"
      << "    sensor_file: "
      << (c.sensor_file.empty()
              ? std::string(STARTRACK_SOURCE_DIR) + "/config/sensors/wide-10deg.yaml"
              : c.sensor_file)
      << "\n"
      << "    catalog: " << state << "/catalog.stcat\n"
      << "    frame_rate_hz: " << c.frame_rate_hz
      << "\n"
      // A fixed start: the same sky, motion and noise in every run, so a check at 3 sigma
      // gives the same answer every time instead of failing 0.3% of frames at random.
      << "    start_time: " << c.start_time << "\n"
      << "    truth_file: " << (dir / "truth.jsonl").string() << "\n"
      << "    site: {lon_deg: 121.394444, lat_deg: 38.522222, height_m: 50.0}\n"
      << "    motion: {profile: " << c.profile
      << (c.profile == "ship"
              ? ", heading_deg: 30.0, roll_amplitude_deg: 3.0, roll_period_s: 12.0, "
                "pitch_amplitude_deg: 1.5, pitch_period_s: 9.0"
              : "")
      << "}\n"
      << c.sim_extra << c.extra;
  return dir / "startrackd.yaml";
}

inline std::map<std::string, std::string> loopback_env() {
  return {{"CYCLONEDDS_URI",
           std::string("file://") + STARTRACK_SOURCE_DIR + "/config/cyclonedds-loopback.xml"}};
}

// Truth by frame time (UTC POSIX ns): base_from_icrs.
inline std::map<std::int64_t, Eigen::Matrix3d> read_truth(const std::filesystem::path& file) {
  std::map<std::int64_t, Eigen::Matrix3d> truth;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const nlohmann::json j = nlohmann::json::parse(line);
    const auto q = j.at("q_base_from_icrs");
    const Eigen::Quaterniond quat(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(),
                                  q[3].get<double>());
    truth[j.at("utc_posix_ns").get<std::int64_t>()] = quat.normalized().toRotationMatrix();
  }
  return truth;
}

inline Eigen::Matrix3d base_from_icrs_of(const dds::Attitude& a) {
  const Eigen::Quaterniond q(a.q_base_from_icrs[0], a.q_base_from_icrs[1], a.q_base_from_icrs[2],
                             a.q_base_from_icrs[3]);
  return q.normalized().toRotationMatrix();
}

inline Eigen::Matrix3d covariance_of(const dds::Attitude& a) {
  Eigen::Matrix3d p;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) p(r, c) = a.covariance_rad2[3 * r + c];
  }
  return p;
}

// The largest ratio |e_k| / (3 sigma_k + allowance) over the three base axes: <= 1 means the
// attitude is within 3 sigma of its published covariance. The allowance is diurnal
// aberration (<= 0.32" x cos latitude): the simulator images observed places at the site,
// the daemon's solution is geocentric.
inline double worst_three_sigma_ratio(const dds::Attitude& a, const Eigen::Matrix3d& truth) {
  const Eigen::Vector3d e = attitude::attitude_error_rad(base_from_icrs_of(a), truth);
  const Eigen::Matrix3d p = covariance_of(a);
  const double allowance_rad = arcsec_to_rad(0.3);
  double worst = 0.0;
  for (int k = 0; k < 3; ++k) {
    worst = std::max(worst, std::abs(e(k)) / (3.0 * std::sqrt(p(k, k)) + allowance_rad));
  }
  return worst;
}

// The 3-sigma check over a run, as a statistician reads "within 3 sigma": every frame within
// 4 sigma on every axis (a Gaussian exceeds that once in 16,000), and no more axis checks
// beyond 3 sigma than a Gaussian gives (0.27%: at most 1% of them, and 1 for a short run).
class SigmaTally {
 public:
  void add(double worst_three_sigma_ratio_of_frame) {
    ++frames_;
    worst_ = std::max(worst_, worst_three_sigma_ratio_of_frame);
    if (worst_three_sigma_ratio_of_frame > 1.0) ++beyond_three_;
  }
  // `samples_per_frame`: how many of the added samples one camera frame's error enters (1 for
  // a head's own attitudes; a fused attitude interpolates the other heads' frames, so one
  // frame enters several fused samples and one frame beyond 3 sigma shows in each of them).
  bool ok(int samples_per_frame = 1) const {
    const double independent = static_cast<double>(frames_) / samples_per_frame;
    return worst_ <= 4.0 / 3.0 && static_cast<double>(beyond_three_) <=
                                      samples_per_frame * std::max(1.0, 0.01 * 3.0 * independent);
  }
  std::string summary() const {
    return std::to_string(beyond_three_) + " of " + std::to_string(frames_) +
           " frames beyond 3 sigma on some axis; worst |error| / (3 sigma + 0.3\") " +
           std::to_string(worst_);
  }
  double worst() const { return worst_; }

 private:
  int frames_ = 0;
  int beyond_three_ = 0;
  double worst_ = 0.0;
};

inline double cross_boresight_error_arcsec(const dds::Attitude& a, const Eigen::Matrix3d& truth) {
  const Eigen::Vector3d e = attitude::attitude_error_rad(base_from_icrs_of(a), truth);
  return rad_to_arcsec(std::hypot(e.x(), e.y()));
}

// Everything a subscriber receives, collected on a background thread.
class Subscriber {
 public:
  // Keeps only the samples of `sensor_id` (tests may run side by side on one domain).
  // `security`: the participant's DDS Security identity (nullopt = unsecured).
  // `domain`: the DDS domain (nullopt = Cyclone's configured one, 0).
  explicit Subscriber(std::string sensor_id,
                      const std::optional<dds::SecurityFiles>& security = std::nullopt,
                      std::optional<dds_domainid_t> domain = std::nullopt)
      : sensor_id_(std::move(sensor_id)),
        participant_(domain, security),
        attitude_topic_(participant_),
        health_topic_(participant_),
        status_topic_(participant_),
        attitude_reader_(participant_, attitude_topic_, 64),
        health_reader_(participant_, health_topic_),
        status_reader_(participant_, status_topic_, 64),
        thread_([this] { loop(); }) {}
  ~Subscriber() {
    stop_ = true;
    thread_.join();
  }

  struct Received {
    std::vector<dds::Attitude> attitudes;
    std::vector<std::chrono::steady_clock::time_point> attitude_arrivals;
    std::vector<dds::SensorHealth> health;
    std::vector<dds::CalibrationStatus> statuses;
  };
  Received snapshot() {
    std::lock_guard lock(mutex_);
    return received_;
  }
  std::size_t attitude_count() {
    std::lock_guard lock(mutex_);
    return received_.attitudes.size();
  }
  // Waits until `predicate(snapshot)` holds or `timeout` passes.
  template <typename P>
  bool wait_until(P predicate, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      {
        std::lock_guard lock(mutex_);
        if (predicate(received_)) return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::lock_guard lock(mutex_);
    return predicate(received_);
  }
  const dds::Participant& participant() const { return participant_; }

 private:
  void loop() {
    while (!stop_) {
      attitude_reader_.wait(std::chrono::milliseconds(10));
      auto a = attitude_reader_.take();
      auto h = health_reader_.take();
      auto s = status_reader_.take();
      const auto now = std::chrono::steady_clock::now();
      std::lock_guard lock(mutex_);
      for (auto& x : a) {
        if (dds::to_string(x.sensor_id) != sensor_id_) continue;
        received_.attitudes.push_back(x);
        received_.attitude_arrivals.push_back(now);
      }
      for (auto& x : h) {
        if (dds::to_string(x.sensor_id) == sensor_id_) received_.health.push_back(x);
      }
      for (auto& x : s) {
        if (dds::to_string(x.sensor_id) == sensor_id_) received_.statuses.push_back(x);
      }
    }
  }

  std::string sensor_id_;
  dds::Participant participant_;
  dds::Topic<dds::Attitude> attitude_topic_;
  dds::Topic<dds::SensorHealth> health_topic_;
  dds::Topic<dds::CalibrationStatus> status_topic_;
  dds::Reader<dds::Attitude> attitude_reader_;
  dds::Reader<dds::SensorHealth> health_reader_;
  dds::Reader<dds::CalibrationStatus> status_reader_;
  std::mutex mutex_;
  Received received_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

inline std::vector<std::string> daemon_argv(const std::filesystem::path& config) {
  return {STARTRACKD_BIN, "--config", config.string()};
}

}  // namespace startrack::testing
