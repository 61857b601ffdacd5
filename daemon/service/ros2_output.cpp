#include "daemon/service/ros2_output.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/enum_names.hpp"
#include "adapters/ros2/ros_names.hpp"
#include "core/attitude/frames.hpp"
#include "core/solve/frame_solver.hpp"

namespace startrack::daemon {
namespace {

template <typename Matrix>
std::array<double, 9> row_major(const Matrix& m) {
  std::array<double, 9> out{};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out[static_cast<std::size_t>(3 * r + c)] = m(r, c);
  }
  return out;
}

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}

}  // namespace

std::optional<ros2::ImuValues> imu_values_of(const ProcessedFrame& frame,
                                             const std::string& frame_id,
                                             const std::optional<PreviousAttitude>& previous) {
  const solve::FrameSolution& s = frame.solution;
  if (!solve::has_attitude(s) || !s.base_angles) return std::nullopt;
  ros2::ImuValues v;
  v.stamp_utc_posix_ns = frame.info.utc_mid_exposure_ns;
  v.frame_id = frame_id;
  const frames::OrientationWithCovariance o = frames::ros_enu_from_flu(s.local_level);
  v.orientation_xyzw = {o.q.x(), o.q.y(), o.q.z(), o.q.w()};
  v.orientation_covariance = row_major(o.covariance_rad2);
  v.angular_velocity_covariance = {-1.0};
  if (previous && s.mode == solve::SolveMode::kTracking &&
      previous->sequence + 1 == frame.sequence) {
    const double dt_s =
        static_cast<double>(frame.info.utc_mid_exposure_ns - previous->utc_mid_exposure_ns) * 1e-9;
    if (dt_s > 0.0 && dt_s <= kMaxRateGapS) {
      const frames::AngularVelocity w =
          frames::mean_angular_velocity(previous->base_from_icrs, previous->covariance_rad2,
                                        s.base_from_icrs, s.covariance_rad2, dt_s);
      const Eigen::Matrix3d flu_from_base = frames::base_from_flu().transpose();
      const Eigen::Vector3d w_flu = flu_from_base * w.base_rad_s;
      v.angular_velocity_rad_s = {w_flu.x(), w_flu.y(), w_flu.z()};
      v.angular_velocity_covariance =
          row_major(frames::covariance_in_frame(flu_from_base, w.covariance_rad2_s2));
    }
  }
  v.linear_acceleration_covariance = {-1.0};
  return v;
}

ros2::DiagnosticValues diagnostic_of(const dds::SensorHealth& h) {
  ros2::DiagnosticValues d;
  const std::string sensor_id = dds::to_string(h.sensor_id);
  d.name = "startrack: " + sensor_id;
  d.hardware_id = sensor_id;
  const std::string camera = dds::to_string(h.camera_state);
  switch (h.camera_state) {
    case startrack_CAMERA_LOST:
    case startrack_CAMERA_RECONNECTING:
      d.level = ros2::DiagnosticValues::kError;
      d.message = "camera " + camera;
      break;
    case startrack_CAMERA_FINISHED:
      d.level = ros2::DiagnosticValues::kStale;
      d.message = "frame source finished";
      break;
    case startrack_CAMERA_CONNECTING:
      d.level = ros2::DiagnosticValues::kWarn;
      d.message = "camera connecting";
      break;
    default:
      if (h.solve_rate_hz > 0.0) {
        d.level = ros2::DiagnosticValues::kOk;
        d.message = "solving at " + number(h.solve_rate_hz) + " Hz";
      } else {
        d.level = ros2::DiagnosticValues::kWarn;
        d.message = "no valid attitude over the last interval";
      }
  }
  const std::string detail = dds::to_string(h.camera_detail);
  if (!detail.empty()) d.message += ": " + detail;
  d.values = {
      {"source", dds::to_string(h.source)},
      {"camera_state", camera},
      {"frames_received", std::to_string(h.frames_received)},
      {"frames_processed", std::to_string(h.frames_processed)},
      {"frames_valid", std::to_string(h.frames_valid)},
      {"dropped_queue_full", std::to_string(h.dropped_queue_full)},
      {"dropped_incomplete", std::to_string(h.dropped_incomplete)},
      {"dropped_timeout", std::to_string(h.dropped_timeout)},
      {"dropped_other", std::to_string(h.dropped_other)},
      {"camera_losses", std::to_string(h.camera_losses)},
      {"reconnections", std::to_string(h.reconnections)},
      {"frame_rate_hz", number(h.frame_rate_hz)},
      {"solve_rate_hz", number(h.solve_rate_hz)},
      {"latency_p50_s", number(h.latency_p50_s)},
      {"latency_p95_s", number(h.latency_p95_s)},
      {"latency_max_s", number(h.latency_max_s)},
      {"exposure_s", number(h.exposure_s)},
      {"gain", number(h.gain)},
      {"sensor_temperature_c", number(h.sensor_temperature_c)},
      {"queue_depth", std::to_string(h.queue_depth) + "/" + std::to_string(h.queue_capacity)}};
  return d;
}

Ros2Output::Ros2Output(const dds::Participant& participant, const Ros2Settings& settings)
    : settings_(settings),
      imu_(participant, ros2::qualified_name(settings.ns, "imu")),
      diagnostics_(participant) {
  spdlog::info("ROS 2 output: sensor_msgs/Imu on {} (frame_id {}), DiagnosticArray on {}",
               imu_.dds_topic(), settings_.frame_id, diagnostics_.dds_topic());
}

void Ros2Output::publish_frame(const ProcessedFrame& frame) {
  try {
    if (const auto imu = imu_values_of(frame, settings_.frame_id, previous_)) imu_.write(*imu);
  } catch (const std::exception& e) {
    if (write_errors_++ % 100 == 0) spdlog::error("ROS 2 Imu not published: {}", e.what());
  }
  const solve::FrameSolution& s = frame.solution;
  if (solve::has_attitude(s)) {
    previous_ = PreviousAttitude{frame.sequence, frame.info.utc_mid_exposure_ns, s.base_from_icrs,
                                 s.covariance_rad2};
  } else {
    previous_.reset();
  }
}

void Ros2Output::publish_health(const dds::SensorHealth& health) {
  try {
    diagnostics_.write(health.time.utc_posix_ns, {diagnostic_of(health)});
  } catch (const std::exception& e) {
    spdlog::error("ROS 2 DiagnosticArray not published: {}", e.what());
  }
}

}  // namespace startrack::daemon
