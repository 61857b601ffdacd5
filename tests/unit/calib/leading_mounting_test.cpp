// Unit tests of the leading calibration with any mounting (core/calib/multi_frame_fit leading
// mode through core/calib/calibration_run): the installation bootstrapped from the frames,
// so a head turned 90 deg about its boresight from the configured mounting converges (it
// stopped with "... a median 446 px ..." before), a head at elevation 60, azimuth 135,
// rotation 37 deg recovers its installation error, and a time offset of per-frame base
// attitudes is fitted from the base's rate.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "core/attitude/frames.hpp"
#include "core/attitude/mounting.hpp"
#include "core/calib/calibration_run.hpp"
#include "core/calib/multi_frame_fit.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/sim/synthetic_sky.hpp"
#include "tests/accuracy/calib/seed_scenario.hpp"

namespace startrack::calib {
namespace {

Eigen::Matrix3d mounting_deg(double elevation, double azimuth, double rotation) {
  return frames::base_from_head_of(
      {deg_to_rad(elevation), deg_to_rad(azimuth), deg_to_rad(rotation)}, "test");
}

double angle_arcsec(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return rad_to_arcsec(std::atan2(a.cross(b).norm(), a.dot(b)));
}

// The seed's frames (2 deg field, ~20 stars, 0.05 px noise) seen by a head mounted by
// `true_mounting` on a base with the given attitude per frame.
std::vector<CalibrationFrame> frames_of(const sim::SensorDescription& sensor, int count,
                                        const std::vector<frames::BaseAngles>& bases = {}) {
  const sim::StarSource stars = sim::synthetic_sky({});
  std::mt19937_64 rng(11);
  std::vector<CalibrationFrame> out;
  for (int k = 0; k < count; ++k) {
    seed::LeadingFrameSpec spec;
    spec.site = seed::seed_site();
    spec.utc = seed::seed_utc(-3.0 + 0.25 * k);
    spec.sigma_px = 0.05;
    spec.name = "frame " + std::to_string(k);
    if (!bases.empty()) spec.base = bases[static_cast<std::size_t>(k) % bases.size()];
    out.push_back(seed::leading_frame(stars, sensor, spec, rng));
  }
  return out;
}

// The base directions of the detector's centre and of a point 400 px from it along x (the
// rotation about the boresight), through the fitted model and mounting, against the truth.
struct InstallationError {
  double centre_arcsec = 0.0;  // the boresight's tilt error
  double edge_arcsec = 0.0;    // 400 px off the centre: tilt and rotation
};

InstallationError installation_error(const sim::SensorDescription& sensor,
                                     const MultiFrameResult& fit) {
  const SensorModel truth = sensor.true_model();
  const NominalGeometry& g = truth.geometry();
  InstallationError e;
  for (const PixelPoint p : {PixelPoint{g.centre_x_px(), g.centre_y_px()},
                             PixelPoint{g.centre_x_px() + 400.0, g.centre_y_px()}}) {
    const Eigen::Vector3d t = sensor.base_from_head * *truth.pixel_to_base_direction(p);
    const Eigen::Vector3d f = fit.base_from_head * *fit.model.pixel_to_base_direction(p);
    (p.x_px == g.centre_x_px() ? e.centre_arcsec : e.edge_arcsec) = angle_arcsec(t, f);
  }
  return e;
}

// The case: the head turned 90 deg about its boresight from the configured (nominal)
// mounting. Every frame was solved lost-in-space; the fit used to stop at once ("its site,
// time and base attitude put the reference stars a median 446 px from where they were
// measured"). Now the frames' own mounting replaces the contradicted one, with a warning
// naming both, and the installation is recovered.
TEST(LeadingMounting, TurnedHeadConvergesFromTheFrames) {
  sim::SensorDescription sensor = seed::seed_sensor(0.0, 4.7);
  sensor.base_from_head = mounting_deg(90.0, 0.0, 90.0);
  const std::vector<CalibrationFrame> frames = frames_of(sensor, 12);
  CalibrationRunOptions o;
  o.fit.mode = CalibrationMode::kLeading;
  o.fit.initial = seed::design_model(sensor, 0.0);
  o.fit.base_from_head = Eigen::Matrix3d::Identity();  // configured: the nominal mounting

  // Without the bootstrap: today's failure.
  o.fit.bootstrap_mounting = false;
  try {
    (void)run_calibration(frames, o);
    ADD_FAILURE() << "expected the contradiction to stop the fit without the bootstrap";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("from where they were measured"), std::string::npos)
        << e.what();
  }

  o.fit.bootstrap_mounting = true;
  const CalibrationRun run = run_calibration(frames, o);
  EXPECT_TRUE(run.fit.mounting_replaced);
  // The measured mounting is 90 deg from the configured one (within the true installation
  // error, 120"/-80"/200", i.e. < 0.1 deg).
  EXPECT_NEAR(rad_to_deg(run.fit.mounting_discrepancy_rad), 90.0, 0.1);
  bool warned = false;
  for (const std::string& w : run.fit.warnings) {
    warned |= w.find(
                  "the configured mounting (elevation 90.000 deg, azimuth 0.000 deg, "
                  "rotation 0.000 deg) contradicts the frames by 89.9") != std::string::npos;
  }
  std::string all;
  for (const std::string& w : run.fit.warnings) all += w + "\n";
  EXPECT_TRUE(warned) << "no warning naming the configured and the measured mounting:\n" << all;
  // Noise: 0.05 px x 7"/px = 0.35" per star and axis over ~240 stars: the boresight to
  // ~0.05"; the lens (focal length, distortion) fitted too. 1" is > 10 sigma.
  const InstallationError e = installation_error(sensor, run.fit);
  EXPECT_LT(e.centre_arcsec, 1.0);
  EXPECT_LT(e.edge_arcsec, 1.0);
  EXPECT_LT(run.fit.rms_px, 0.07);  // the noise (0.05 px) plus the unmodelled: a converged fit

  const CalibrationRecord r = calibration_record(run, CalibrationMode::kLeading,
                                                 std::chrono::system_clock::time_point{}, "test");
  ASSERT_TRUE(r.statistics.contains("mounting"));
  EXPECT_TRUE(r.statistics["mounting"]["configured_replaced"].get<bool>());
  // Near the zenith only azimuth + rotation (both about the boresight) is defined: 90 deg.
  const nlohmann::json& measured = r.statistics["mounting"]["measured"];
  EXPECT_NEAR(measured["boresight_elevation_deg"].get<double>(), 90.0, 0.1);
  EXPECT_NEAR(std::fmod(measured["boresight_azimuth_deg"].get<double>() +
                            measured["rotation_deg"].get<double>(),
                        360.0),
              90.0, 0.1);
}

// A head at boresight elevation 60, azimuth 135, rotated 37 deg about the boresight, so
// configured; its true installation error (the seed's 120"/-80" tilt and 200" about the
// boresight) is recovered on top of the mounting, which is kept.
TEST(LeadingMounting, TiltedHeadRecoversItsInstallation) {
  sim::SensorDescription sensor = seed::seed_sensor(0.0, 4.7);
  sensor.base_from_head = mounting_deg(60.0, 135.0, 37.0);
  const std::vector<CalibrationFrame> frames = frames_of(sensor, 12);
  CalibrationRunOptions o;
  o.fit.mode = CalibrationMode::kLeading;
  o.fit.initial = seed::design_model(sensor, 0.0);
  o.fit.base_from_head = sensor.base_from_head;
  const CalibrationRun run = run_calibration(frames, o);
  EXPECT_FALSE(run.fit.mounting_replaced);
  EXPECT_TRUE(run.fit.base_from_head.isApprox(sensor.base_from_head, 1e-12));
  // The frames imply the configured mounting plus the installation error (~250").
  EXPECT_LT(rad_to_arcsec(run.fit.mounting_discrepancy_rad), 400.0);
  EXPECT_GT(rad_to_arcsec(run.fit.mounting_discrepancy_rad), 100.0);
  const InstallationError e = installation_error(sensor, run.fit);
  EXPECT_LT(e.centre_arcsec, 1.0);  // as above: > 10 sigma
  EXPECT_LT(e.edge_arcsec, 1.0);
}

// A rolling base (per-frame attitude) whose attitudes are 20 ms late: with each frame's base
// rate the fit finds the offset. The references were made from the attitude 20 ms before
// the frame's (a stamp late by 20 ms), rate 5 deg/s about base x (roll) and 2 deg/s about y.
TEST(LeadingMounting, TimeOffsetFromTheBaseRate) {
  sim::SensorDescription sensor = seed::seed_sensor(0.0, 4.7);
  sensor.base_from_head = mounting_deg(60.0, 135.0, 37.0);
  std::vector<frames::BaseAngles> bases;
  for (int k = 0; k < 12; ++k) {
    bases.push_back({deg_to_rad(30.0 * k), deg_to_rad(3.0 * std::sin(k)),
                     deg_to_rad(10.0 * std::cos(1.3 * k))});
  }
  std::vector<CalibrationFrame> frames = frames_of(sensor, 12, bases);
  const double latency_s = 0.020;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    // The rate alternates in sign (a rolling ship): the offset is not a fixed tilt.
    const double sign = k % 2 == 0 ? 1.0 : -1.0;
    const Eigen::Vector3d rate(sign * deg_to_rad(5.0), -sign * deg_to_rad(2.0), 0.0);
    frames[k].base_rate_rad_s = rate;
    // The stated attitude = the truth at t - latency: truth * Exp(-rate latency).
    const Eigen::Matrix3d late =
        Eigen::AngleAxisd(rate.norm() * latency_s, -rate.normalized()).toRotationMatrix();
    frames[k].ned_from_base = *frames[k].ned_from_base * late;
  }
  CalibrationRunOptions o;
  o.fit.mode = CalibrationMode::kLeading;
  o.fit.initial = seed::design_model(sensor, 0.0);
  o.fit.base_from_head = sensor.base_from_head;
  o.fit.estimate_time_offset = true;
  const CalibrationRun run = run_calibration(frames, o);
  ASSERT_TRUE(run.fit.time_offset_s);
  // 20 ms at 5.4 deg/s = 6.5' of attitude: the stars pin it to a fraction of a ms.
  EXPECT_GT(run.fit.time_offset_sigma_s, 0.0);
  EXPECT_LT(run.fit.time_offset_sigma_s, 0.002);
  EXPECT_NEAR(*run.fit.time_offset_s, latency_s, 3.0 * run.fit.time_offset_sigma_s + 1e-4);
  const InstallationError e = installation_error(sensor, run.fit);
  EXPECT_LT(e.centre_arcsec, 1.0);

  // Without a rate in any frame the offset cannot be fitted: said, not guessed.
  for (CalibrationFrame& f : frames) f.base_rate_rad_s.reset();
  EXPECT_THROW((void)run_calibration(frames, o), InputError);
}

}  // namespace
}  // namespace startrack::calib
