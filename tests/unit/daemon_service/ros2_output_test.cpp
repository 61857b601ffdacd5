// startrackd's ROS 2 values of a processed frame: the Imu only with a local-level attitude,
// the stamp at mid-exposure, the rate only when tracked from the frame just before, and the
// diagnostic level of each camera state.
#include "daemon/service/ros2_output.hpp"

#include <gtest/gtest.h>

#include <cstring>

#include "core/attitude/frames.hpp"
#include "core/common/units.hpp"

namespace startrack::daemon {
namespace {

ProcessedFrame level_frame(std::uint64_t sequence, std::int64_t utc_ns,
                           const Eigen::Matrix3d& base_from_icrs) {
  ProcessedFrame f;
  f.sequence = sequence;
  f.info.utc_mid_exposure_ns = utc_ns;
  solve::FrameSolution& s = f.solution;
  s.status = solve::SolveStatus::kValid;
  s.mode = solve::SolveMode::kTracking;
  s.base_from_icrs = base_from_icrs;
  s.covariance_rad2 = Eigen::Vector3d(1e-10, 1e-10, 4e-10).asDiagonal();
  s.base_angles = frames::BaseAngles{deg_to_rad(30.0), 0.0, 0.0};
  s.local_level.base_from_ned = frames::ned_from_base_of(*s.base_angles).transpose();
  s.local_level.covariance_rad2 << 1e-10, 2e-11, -3e-11, 2e-11, 2e-10, 1e-11, -3e-11, 1e-11, 9e-10;
  return f;
}

TEST(Ros2Output, ImuOnlyForFramesWithALocalLevel) {
  ProcessedFrame f = level_frame(7, 1'797'170'406'500'000'000, Eigen::Matrix3d::Identity());
  const auto imu = imu_values_of(f, "st_base", std::nullopt);
  ASSERT_TRUE(imu.has_value());
  EXPECT_EQ(imu->stamp_utc_posix_ns, 1'797'170'406'500'000'000);
  EXPECT_EQ(imu->frame_id, "st_base");
  // Heading 30 deg east of north, level: ROS yaw (from east, counter-clockwise) is 60 deg.
  EXPECT_NEAR(imu->orientation_xyzw[2], std::sin(deg_to_rad(60.0) / 2), 1e-15);
  EXPECT_NEAR(imu->orientation_xyzw[3], std::cos(deg_to_rad(60.0) / 2), 1e-15);
  // FLU = FSD turned about x: xy and xz change sign.
  EXPECT_DOUBLE_EQ(imu->orientation_covariance[1], -2e-11);
  EXPECT_DOUBLE_EQ(imu->orientation_covariance[2], 3e-11);
  EXPECT_DOUBLE_EQ(imu->orientation_covariance[5], 1e-11);
  EXPECT_EQ(imu->angular_velocity_covariance[0], -1.0);  // no previous frame
  EXPECT_EQ(imu->linear_acceleration_covariance[0], -1.0);

  f.solution.base_angles.reset();  // solved, but no site: nothing for ROS
  EXPECT_FALSE(imu_values_of(f, "st_base", std::nullopt).has_value());
  f = level_frame(7, 0, Eigen::Matrix3d::Identity());
  f.solution.status = solve::SolveStatus::kNotIdentified;
  EXPECT_FALSE(imu_values_of(f, "st_base", std::nullopt).has_value());
}

TEST(Ros2Output, RateOnlyWhenTrackedFromTheFrameJustBefore) {
  // 1 deg/s about base z (yaw to starboard) over 0.25 s: in FLU that is -1 deg/s about z.
  const Eigen::Matrix3d b0 = frames::base_from_icrs_of({1.0, 0.5, 0.2});
  const double dt_s = 0.25;
  const Eigen::Matrix3d b1 =
      Eigen::AngleAxisd(-deg_to_rad(1.0) * dt_s, Eigen::Vector3d::UnitZ()).matrix() * b0;
  const ProcessedFrame f = level_frame(8, 1'000'250'000'000, b1);
  const PreviousAttitude before{7, 1'000'000'000'000, b0, f.solution.covariance_rad2};
  const auto imu = imu_values_of(f, "b", before);
  ASSERT_TRUE(imu.has_value());
  EXPECT_NEAR(imu->angular_velocity_rad_s[0], 0.0, 1e-12);
  EXPECT_NEAR(imu->angular_velocity_rad_s[1], 0.0, 1e-12);
  EXPECT_NEAR(imu->angular_velocity_rad_s[2], -deg_to_rad(1.0), 1e-12);
  EXPECT_NEAR(imu->angular_velocity_covariance[8], 2 * 4e-10 / (dt_s * dt_s), 1e-18);

  PreviousAttitude gap = before;
  gap.sequence = 6;  // a frame missing in between
  EXPECT_EQ(imu_values_of(f, "b", gap)->angular_velocity_covariance[0], -1.0);
  ProcessedFrame lost = f;
  lost.solution.mode = solve::SolveMode::kLostInSpace;
  EXPECT_EQ(imu_values_of(lost, "b", before)->angular_velocity_covariance[0], -1.0);
  PreviousAttitude old = before;
  old.utc_mid_exposure_ns = f.info.utc_mid_exposure_ns - 3'000'000'000;  // > kMaxRateGapS
  EXPECT_EQ(imu_values_of(f, "b", old)->angular_velocity_covariance[0], -1.0);
}

TEST(Ros2Output, DiagnosticLevelFollowsTheCameraAndSolveRate) {
  dds::SensorHealth h{};
  std::strcpy(h.sensor_id, "st1");
  h.camera_state = startrack_CAMERA_STREAMING;
  h.solve_rate_hz = 4.0;
  ros2::DiagnosticValues d = diagnostic_of(h);
  EXPECT_EQ(d.level, ros2::DiagnosticValues::kOk);
  EXPECT_EQ(d.name, "startrack: st1");
  EXPECT_EQ(d.hardware_id, "st1");
  h.solve_rate_hz = 0.0;
  EXPECT_EQ(diagnostic_of(h).level, ros2::DiagnosticValues::kWarn);
  h.camera_state = startrack_CAMERA_LOST;
  std::strcpy(h.camera_detail, "no frames for 5 s");
  d = diagnostic_of(h);
  EXPECT_EQ(d.level, ros2::DiagnosticValues::kError);
  EXPECT_NE(d.message.find("no frames for 5 s"), std::string::npos);
  h.camera_state = startrack_CAMERA_FINISHED;
  EXPECT_EQ(diagnostic_of(h).level, ros2::DiagnosticValues::kStale);
}

}  // namespace
}  // namespace startrack::daemon
