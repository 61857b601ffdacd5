// core/sim/sky_sequence: the generator's truth against independent computations.
#include "core/sim/sky_sequence.hpp"

#include <erfa.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "core/astro/places.hpp"
#include "core/astro/posix_time.hpp"
#include "core/attitude/apparent_directions.hpp"
#include "core/attitude/local_level.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/image/opencv_interop.hpp"
#include "core/sim/ins_stream.hpp"
#include "core/sim/synthetic_sky.hpp"
#include "tests/unit/plugins/plugin_test_support.hpp"

namespace startrack::sim {
namespace {

using plugins::testing::seed_site;
using plugins::testing::seed_utc_ns;
using plugins::testing::small_sensor;

// GCRS direction of a CIRS direction (ERFA's bias-precession-nutation matrix, transposed).
Eigen::Vector3d gcrs_of_cirs(const Eigen::Vector3d& cirs, const astro::TimeScales& t) {
  double c2i[3][3];
  eraC2i06a(t.tt.jd1, t.tt.jd2, c2i);
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = c2i[r][c];
  return m.transpose() * cirs;
}

// Leading set-up: the boresight is the apparent place of the site's zenith, and base +x points
// to local north, both computed here from ERFA (CIRS zenith of ObservedPlaces, rotated to
// GCRS by eraC2i06a), not through frames::ned_from_icrs.
TEST(SkySequence, LeadingBoresightIsTheZenith) {
  SequenceSpec spec;
  spec.motion.profile = MotionProfile::kLeading;
  spec.site = seed_site();
  spec.earth_orientation.dut1_s = 0.1;
  spec.epoch_utc_ns = seed_utc_ns();
  const SkySequence sequence(small_sensor(), synthetic_sky({60.0, 3.0, 10.5, 1}), spec);
  for (const std::int64_t dt_ns : {0LL, 7'000'000'000LL, 3'600'000'000'000LL}) {
    const std::int64_t ns = seed_utc_ns() + dt_ns;
    const SequenceFrame frame = sequence.render(3, ns, 0.1);
    const auto t = astro::time_scales_from_utc(astro::utc_from_posix_ns(ns), 0.1, "test");
    const astro::ObservedPlaces places(t, *spec.site, astro::Weather{});
    const astro::RaDec zenith = places.zenith(astro::ApparentConvention::kCioBased);
    const Eigen::Vector3d zenith_gcrs = gcrs_of_cirs(astro::unit_vector(zenith), t);
    const Eigen::Vector3d north_cirs(-std::sin(zenith.dec_rad) * std::cos(zenith.ra_rad),
                                     -std::sin(zenith.dec_rad) * std::sin(zenith.ra_rad),
                                     std::cos(zenith.dec_rad));
    const Eigen::Vector3d north_gcrs = gcrs_of_cirs(north_cirs, t);

    const Eigen::Vector3d boresight =
        astro::unit_vector({frame.pointing.ra_rad, frame.pointing.dec_rad});
    EXPECT_LT(rad_to_arcsec(frames::angle_between_rad(boresight, zenith_gcrs)), 0.01);
    const Eigen::Vector3d base_x = frame.base_from_icrs.transpose() * Eigen::Vector3d::UnitX();
    EXPECT_LT(rad_to_arcsec(frames::angle_between_rad(base_x, north_gcrs)), 0.01);
    ASSERT_TRUE(frame.base_angles);
    EXPECT_EQ(frame.base_angles->yaw_rad, 0.0);
    EXPECT_GT(frame.stars_rendered, 10);
    EXPECT_EQ(startrack::image::to_mat(frame.pixels).type(), CV_16UC1);
  }
}

// Ship profile: the yaw/pitch/roll recovered from the truth attitude by core/attitude's
// local-level code equal the profile's formula at the frame's time.
TEST(SkySequence, ShipAnglesFollowTheProfile) {
  SequenceSpec spec;
  spec.motion.profile = MotionProfile::kShip;
  spec.motion.heading_rad = deg_to_rad(30.0);
  spec.motion.heading_rate_rad_per_s = deg_to_rad(0.5);
  spec.motion.roll_amplitude_rad = deg_to_rad(8.0);
  spec.motion.roll_period_s = 12.0;
  spec.motion.pitch_amplitude_rad = deg_to_rad(3.0);
  spec.motion.pitch_period_s = 7.0;
  spec.motion.yaw_amplitude_rad = deg_to_rad(1.0);
  spec.motion.yaw_period_s = 50.0;
  spec.site = seed_site();
  spec.epoch_utc_ns = seed_utc_ns();
  const SkySequence sequence(small_sensor(), synthetic_sky({60.0, 3.0, 10.5, 1}), spec);
  for (const double t_s : {0.0, 1.3, 4.0, 9.25}) {
    const std::int64_t ns = seed_utc_ns() + static_cast<std::int64_t>(t_s * 1e9);
    const SceneTruth truth = sequence.scene(0, ns, 0.1);
    const auto t = astro::time_scales_from_utc(astro::utc_from_posix_ns(ns), 0.0, "test");
    const attitude::YawPitchRoll ypr = attitude::yaw_pitch_roll_of(
        attitude::ned_from_gcrs(t, *spec.site, {}) * truth.base_from_icrs.transpose());
    const double yaw = 30.0 + 0.5 * t_s + 1.0 * std::sin(kTwoPi * t_s / 50.0);
    const double pitch = 3.0 * std::sin(kTwoPi * t_s / 7.0);
    const double roll = 8.0 * std::sin(kTwoPi * t_s / 12.0);
    EXPECT_NEAR(rad_to_deg(ypr.yaw_rad), yaw, 1e-9) << t_s;
    EXPECT_NEAR(rad_to_deg(ypr.pitch_rad), pitch, 1e-9) << t_s;
    EXPECT_NEAR(rad_to_deg(ypr.roll_rad), roll, 1e-9) << t_s;
  }
}

// Static profile seen from a site: the attitude stays the inertial one asked for, and the
// base angles to NED at each instant agree with core/attitude's local-level code.
TEST(SkySequence, StaticFromASiteKeepsTheInertialAttitude) {
  SequenceSpec spec;
  spec.motion.ra_rad = deg_to_rad(40.0);
  spec.motion.dec_rad = deg_to_rad(89.0);
  spec.site = seed_site();
  spec.epoch_utc_ns = seed_utc_ns();
  const SkySequence sequence(small_sensor(), synthetic_sky({20.0, 3.0, 10.5, 1}), spec);
  const Eigen::Matrix3d asked =
      frames::base_from_icrs_of({spec.motion.ra_rad, spec.motion.dec_rad, 0.0});
  for (const std::int64_t dt_ns : {0LL, 600'000'000'000LL}) {
    const std::int64_t ns = seed_utc_ns() + dt_ns;
    const SceneTruth truth = sequence.scene(0, ns, 0.1);
    EXPECT_EQ(truth.place, PlaceKind::kObserved);
    EXPECT_LT((truth.base_from_icrs - asked).norm(), 1e-15);
    ASSERT_TRUE(truth.base_angles);
    const auto t = astro::time_scales_from_utc(astro::utc_from_posix_ns(ns), 0.0, "test");
    const attitude::YawPitchRoll ypr =
        attitude::yaw_pitch_roll_of(attitude::ned_from_gcrs(t, *spec.site, {}) * asked.transpose());
    EXPECT_NEAR(truth.base_angles->yaw_rad, ypr.yaw_rad, 1e-12);
    EXPECT_NEAR(truth.base_angles->pitch_rad, ypr.pitch_rad, 1e-12);
    EXPECT_NEAR(truth.base_angles->roll_rad, ypr.roll_rad, 1e-12);
  }
}

// Static profile: bright isolated stars found in the rendered PIXELS (a background-subtracted
// centroid) map back through the true model and the truth attitude to their geocentric
// apparent directions, recomputed here from the catalog astrometry.
TEST(SkySequence, StaticStarsProjectBackToTheTruthPointing) {
  SequenceSpec spec;
  spec.motion.ra_rad = deg_to_rad(83.8);
  spec.motion.dec_rad = deg_to_rad(-5.4);
  spec.motion.roll_rad = deg_to_rad(30.0);
  spec.seed = 7;
  const SensorDescription sensor = small_sensor();
  const StarSource stars = synthetic_sky({40.0, 5.0, 10.5, 3});
  const SkySequence sequence(sensor, stars, spec);
  const std::int64_t ns = seed_utc_ns();
  const SequenceFrame frame = sequence.render(0, ns, 0.2);
  EXPECT_EQ(
      frame.base_from_icrs,
      frames::base_from_icrs_of({spec.motion.ra_rad, spec.motion.dec_rad, spec.motion.roll_rad}));
  std::map<std::uint32_t, SkyStar> by_id;
  for (const SkyStar& s :
       stars(frame.base_from_icrs.transpose() * Eigen::Vector3d(0, 0, -1), deg_to_rad(3.0), 20.0)) {
    by_id[s.id] = s;
  }
  const attitude::ApparentDirections apparent(
      astro::time_scales_from_utc(astro::utc_from_posix_ns(ns), 0.0, "test"));
  const calib::SensorModel model = sensor.true_model();
  cv::Mat pixels;
  startrack::image::to_mat(frame.pixels).convertTo(pixels, CV_64F);
  const double background =
      sensor.detector.bias_adu +
      (frame.scene.sky_e_per_px + sensor.detector.dark_current_e_per_s * frame.exposure_s) /
          sensor.detector.gain_e_per_adu;
  const double scale_arcsec = sensor.plate_scale_arcsec_per_px();
  int checked = 0;
  for (const TruthStar& t : frame.scene.stars) {
    if (!t.on_detector || t.flux_e < 5e3 || t.flux_e > 1.5e5 || t.x_px < 6 || t.y_px < 6 ||
        t.x_px > sensor.detector.width_px - 7 || t.y_px > sensor.detector.height_px - 7) {
      continue;
    }
    const bool isolated =
        std::none_of(frame.scene.stars.begin(), frame.scene.stars.end(), [&](const TruthStar& o) {
          return o.id != t.id && std::hypot(o.x_px - t.x_px, o.y_px - t.y_px) < 10.0;
        });
    if (!isolated) continue;
    const int cx = static_cast<int>(std::lround(t.x_px)),
              cy = static_cast<int>(std::lround(t.y_px));
    double sum = 0.0, sx = 0.0, sy = 0.0;
    for (int y = cy - 5; y <= cy + 5; ++y) {
      for (int x = cx - 5; x <= cx + 5; ++x) {
        const double v = pixels.at<double>(y, x) - background;
        sum += v;
        sx += v * x;
        sy += v * y;
      }
    }
    const calib::PixelPoint centroid{sx / sum, sy / sum};
    // Centroid noise: photon noise sigma_psf / sqrt(F) and the background noise of the
    // 11 x 11 window (variance per pixel v = read^2 + sky + dark, lever arm sum (x - x0)^2
    // = 11 * 110 px^2): sigma = sqrt(F sigma_psf^2 + v * 1210) / F. The window truncates
    // < 1e-6 of the flux, the peak stays below the ADC's 32767 e- (F <= 1.5e5 e-). Bound:
    // 5 sigma (about 100 draws per run).
    const auto& det = sensor.detector;
    const double v = det.read_noise_e * det.read_noise_e + frame.scene.sky_e_per_px +
                     det.dark_current_e_per_s * frame.exposure_s;
    const double sigma_px =
        std::sqrt(t.flux_e * det.psf_sigma_px * det.psf_sigma_px + v * 1210.0) / t.flux_e;
    EXPECT_NEAR(centroid.x_px, t.x_px, 5.0 * sigma_px) << t.id;
    EXPECT_NEAR(centroid.y_px, t.y_px, 5.0 * sigma_px) << t.id;
    const auto base = model.pixel_to_base_direction(centroid);
    ASSERT_TRUE(base);
    ASSERT_TRUE(by_id.count(t.id));
    const Eigen::Vector3d icrs = frame.base_from_icrs.transpose() * *base;
    const Eigen::Vector3d expected = apparent.apparent(by_id[t.id].astrometry);
    EXPECT_LT(rad_to_arcsec(frames::angle_between_rad(icrs, expected)),
              7.0 * sigma_px * scale_arcsec)
        << t.id;
    ++checked;
  }
  EXPECT_GE(checked, 10);
}

// The gain factor scales the signal above the bias: same seed, same electrons, twice the ADU.
TEST(SkySequence, GainFactorScalesTheSignal) {
  SequenceSpec spec;
  spec.motion.ra_rad = deg_to_rad(10.0);
  spec.motion.dec_rad = deg_to_rad(20.0);
  const SensorDescription sensor = small_sensor();
  const SkySequence sequence(sensor, synthetic_sky({60.0, 3.0, 10.5, 1}), spec);
  const SequenceFrame a = sequence.render(1, seed_utc_ns(), 0.1, 1.0);
  const SequenceFrame b = sequence.render(1, seed_utc_ns(), 0.1, 2.0);
  const double bias = sensor.detector.bias_adu;
  const double signal_a = cv::sum(startrack::image::to_mat(a.pixels))[0] -
                          bias * static_cast<double>(startrack::image::to_mat(a.pixels).total());
  const double signal_b = cv::sum(startrack::image::to_mat(b.pixels))[0] -
                          bias * static_cast<double>(startrack::image::to_mat(b.pixels).total());
  // Rounding to ADU changes each pixel by < 0.5 ADU, a far smaller part of the sums.
  EXPECT_NEAR(signal_b / signal_a, 2.0, 0.02);
  EXPECT_EQ(cv::norm(startrack::image::to_mat(a.pixels),
                     startrack::image::to_mat(sequence.render(1, seed_utc_ns(), 0.1, 1.0).pixels),
                     cv::NORM_INF),
            0.0);
}

// Smear: a star of a rolling ship is rendered along its trail. Its light's second moment
// along the trail is the PSF's sigma^2 plus that of n equally spaced points spanning
// L (n - 1) / n: L^2 (n^2 - 1) / (12 n^2), with L the trail length over the exposure from
// the truth positions at its start and end; its centroid is the trail's middle.
TEST(SkySequence, SmearSpreadsStarsAlongTheirTrail) {
  SequenceSpec spec;
  spec.motion.profile = MotionProfile::kShip;
  spec.motion.roll_amplitude_rad = deg_to_rad(1.0);
  spec.motion.roll_period_s = 12.0;  // 0.52 deg/s at t = 0
  spec.site = seed_site();
  spec.epoch_utc_ns = seed_utc_ns();
  spec.smear_steps = 16;
  const SensorDescription sensor = small_sensor();
  const StarSource stars = synthetic_sky({20.0, 3.0, 10.5, 5});
  const SkySequence sequence(sensor, stars, spec);
  const double exposure_s = 0.2;  // trail ~13 px at 28"/px
  const SequenceFrame frame = sequence.render(0, seed_utc_ns(), exposure_s);
  const SceneTruth start = sequence.scene(0, seed_utc_ns() - 100'000'000, exposure_s);
  const SceneTruth end = sequence.scene(0, seed_utc_ns() + 100'000'000, exposure_s);
  const auto find = [](const SceneTruth& t, std::uint32_t id) -> const TruthStar* {
    for (const TruthStar& s : t.stars)
      if (s.id == id) return &s;
    return nullptr;
  };
  cv::Mat pixels;
  startrack::image::to_mat(frame.pixels).convertTo(pixels, CV_64F);
  const auto& det = sensor.detector;
  const double background =
      det.bias_adu +
      (frame.scene.sky_e_per_px + det.dark_current_e_per_s * exposure_s) / det.gain_e_per_adu;
  int checked = 0;
  for (const TruthStar& t : frame.scene.stars) {
    const TruthStar* a = find(start, t.id);
    const TruthStar* b = find(end, t.id);
    if (a == nullptr || b == nullptr || t.flux_e < 3e4 || t.flux_e > 2e5) continue;
    const double dx = b->x_px - a->x_px, dy = b->y_px - a->y_px;
    const double length = std::hypot(dx, dy);
    const int half = static_cast<int>(length / 2.0) + 6;
    const int cx = static_cast<int>(std::lround(t.x_px)),
              cy = static_cast<int>(std::lround(t.y_px));
    if (cx - half < 0 || cy - half < 0 || cx + half >= det.width_px || cy + half >= det.height_px)
      continue;
    const bool isolated =
        std::none_of(frame.scene.stars.begin(), frame.scene.stars.end(), [&](const TruthStar& o) {
          return o.id != t.id && std::abs(o.x_px - t.x_px) < half + 8 &&
                 std::abs(o.y_px - t.y_px) < half + 8;
        });
    if (!isolated) continue;
    double sum = 0.0, sx = 0.0, sy = 0.0;
    for (int y = cy - half; y <= cy + half; ++y)
      for (int x = cx - half; x <= cx + half; ++x) {
        const double v = pixels.at<double>(y, x) - background;
        sum += v;
        sx += v * x;
        sy += v * y;
      }
    const double mx = sx / sum, my = sy / sum;
    double along = 0.0;
    const double ux = dx / length, uy = dy / length;
    for (int y = cy - half; y <= cy + half; ++y)
      for (int x = cx - half; x <= cx + half; ++x) {
        const double v = pixels.at<double>(y, x) - background;
        const double d = (x - mx) * ux + (y - my) * uy;
        along += v * d * d;
      }
    along /= sum;
    const double n = spec.smear_steps;
    const double expected =
        det.psf_sigma_px * det.psf_sigma_px + length * length * (n * n - 1.0) / (12.0 * n * n);
    EXPECT_GT(length, 8.0);
    // Noise: >= 3e4 e- against ~600 px of ~35 e-^2 each weighted by d^4 (d <= 12 px): the
    // second moment is good to ~2 %; the trail's curvature over 0.2 s is negligible.
    EXPECT_NEAR(along, expected, 0.1 * expected) << t.id;
    EXPECT_NEAR(mx, 0.5 * (a->x_px + b->x_px), 0.3) << t.id;
    EXPECT_NEAR(my, 0.5 * (a->y_px + b->y_px), 0.3) << t.id;
    ++checked;
  }
  EXPECT_GE(checked, 3);
}

TEST(SkySequence, RefusesSiteProfilesWithoutSite) {
  SequenceSpec spec;
  spec.motion.profile = MotionProfile::kLeading;
  EXPECT_THROW(SkySequence(small_sensor(), synthetic_sky({}), spec), InputError);
  spec.motion.profile = MotionProfile::kShip;
  spec.site = seed_site();
  spec.motion.roll_amplitude_rad = 0.1;
  spec.motion.roll_period_s = 0.0;
  EXPECT_THROW(SkySequence(small_sensor(), synthetic_sky({}), spec), InputError);
  EXPECT_THROW(motion_profile_from_string("wobble", "test"), InputError);
  spec.motion.roll_period_s = 5.0;
  const SkySequence ok(small_sensor(), synthetic_sky({}), spec);
  EXPECT_THROW(ok.render(0, seed_utc_ns(), 0.1, 0.0), InputError);
  EXPECT_THROW(ok.render(0, seed_utc_ns(), -1.0), InputError);
}

// Turns: a 90 deg turn over 30 s adds nothing before it, half its change at its middle
// (u = 1/2: 1/2 - sin(pi)/(2 pi)), all of it after; its rate peaks at the middle at
// 2 x 90 / 30 = 6 deg/s (the raised cosine). Two turns add.
TEST(SkySequence, ShipTurnsAreSmoothAndAdd) {
  SequenceSpec spec;
  spec.motion.profile = MotionProfile::kShip;
  spec.motion.heading_rad = deg_to_rad(10.0);
  spec.motion.turns = {{20.0, 30.0, deg_to_rad(90.0)}, {100.0, 40.0, deg_to_rad(-90.0)}};
  spec.site = seed_site();
  spec.epoch_utc_ns = seed_utc_ns();
  const SkySequence sequence(small_sensor(), synthetic_sky({60.0, 3.0, 10.5, 1}), spec);
  const auto yaw_deg = [&](double t_s) {
    return rad_to_deg(
        sequence.base_angles_at(seed_utc_ns() + static_cast<std::int64_t>(t_s * 1e9))->yaw_rad);
  };
  EXPECT_NEAR(yaw_deg(19.0), 10.0, 1e-12);
  EXPECT_NEAR(yaw_deg(35.0), 55.0, 1e-9);
  EXPECT_NEAR(yaw_deg(60.0), 100.0, 1e-9);
  EXPECT_NEAR(yaw_deg(120.0), 55.0, 1e-9);
  EXPECT_NEAR(yaw_deg(200.0), 10.0, 1e-9);
  EXPECT_NEAR((yaw_deg(35.001) - yaw_deg(34.999)) / 0.002, 6.0, 1e-4);  // the peak rate
  spec.motion.turns = {{0.0, 0.0, 1.0}};
  EXPECT_THROW(SkySequence(small_sensor(), synthetic_sky({60.0, 3.0, 10.5, 1}), spec), InputError);
}

// The simulated INS: stamps at its rate; over many samples the measured-minus-true-at-
// (stamp - latency) errors have the stated bias as their mean and the stated noise as their
// spread (3-sigma statistical tolerances for 5000 samples: mean +- 3 sigma / sqrt(n), spread
// within 3 x sigma / sqrt(2n)); the latency shows as the truth at the stamp lagging.
TEST(InsStream, NoiseBiasAndLatencyAreAsSpecified) {
  SequenceSpec spec;
  spec.motion.profile = MotionProfile::kShip;
  spec.motion.heading_rate_rad_per_s = deg_to_rad(1.0);
  spec.motion.roll_amplitude_rad = deg_to_rad(10.0);
  spec.motion.roll_period_s = 9.0;
  spec.site = seed_site();
  spec.epoch_utc_ns = seed_utc_ns();
  const SkySequence sequence(small_sensor(), synthetic_sky({60.0, 3.0, 10.5, 1}), spec);
  InsSpec ins;
  ins.rate_hz = 50.0;
  ins.roll_pitch_noise_rad = deg_to_rad(0.01);
  ins.heading_noise_rad = deg_to_rad(0.05);
  ins.bias.yaw_rad = deg_to_rad(0.1);
  ins.latency_s = 0.020;
  const std::int64_t t0 = seed_utc_ns();
  const auto samples = simulate_ins(sequence, ins, t0, t0 + 99'990'000'000);  // 100 s
  ASSERT_EQ(samples.size(), 5000u);
  EXPECT_EQ(samples[1].utc_ns - samples[0].utc_ns, 20'000'000);
  const int n = static_cast<int>(samples.size());
  double sum_yaw = 0, sum2_yaw = 0, sum_roll = 0, sum2_roll = 0;
  for (const InsSample& s : samples) {
    const frames::BaseAngles seen = *sequence.base_angles_at(s.utc_ns - 20'000'000);
    const double e_yaw = std::remainder(s.measured.yaw_rad - seen.yaw_rad, kTwoPi);
    const double e_roll = s.measured.roll_rad - seen.roll_rad;
    sum_yaw += e_yaw;
    sum2_yaw += e_yaw * e_yaw;
    sum_roll += e_roll;
    sum2_roll += e_roll * e_roll;
    EXPECT_EQ(s.sigma_rad.z(), ins.heading_noise_rad);
  }
  const double mean_yaw = sum_yaw / n, mean_roll = sum_roll / n;
  EXPECT_NEAR(mean_yaw, ins.bias.yaw_rad, 3.0 * ins.heading_noise_rad / std::sqrt(n));
  EXPECT_NEAR(mean_roll, 0.0, 3.0 * ins.roll_pitch_noise_rad / std::sqrt(n));
  const double sd_yaw = std::sqrt(sum2_yaw / n - mean_yaw * mean_yaw);
  const double sd_roll = std::sqrt(sum2_roll / n - mean_roll * mean_roll);
  EXPECT_NEAR(sd_yaw, ins.heading_noise_rad, 3.0 * ins.heading_noise_rad / std::sqrt(2.0 * n));
  EXPECT_NEAR(sd_roll, ins.roll_pitch_noise_rad,
              3.0 * ins.roll_pitch_noise_rad / std::sqrt(2.0 * n));
  // The heading turns at 1 deg/s: the truth at the stamp leads what was measured by
  // 1 deg/s x 20 ms = 0.02 deg on average (less the bias).
  double lead = 0;
  for (const InsSample& s : samples) {
    lead +=
        std::remainder(s.truth_at_stamp.yaw_rad - (s.measured.yaw_rad - ins.bias.yaw_rad), kTwoPi);
  }
  EXPECT_NEAR(rad_to_deg(lead / n), 0.02, 3.0 * 0.05 / std::sqrt(n));
  // Bad specs are named.
  InsSpec bad = ins;
  bad.latency_s = 2.0;
  EXPECT_THROW(simulate_ins(sequence, bad, t0, t0 + 1'000'000'000), InputError);
  bad = ins;
  bad.rate_hz = 0.0;
  EXPECT_THROW(simulate_ins(sequence, bad, t0, t0 + 1'000'000'000), InputError);
  EXPECT_THROW(simulate_ins(sequence, ins, t0, t0 - 1), InputError);
}

}  // namespace
}  // namespace startrack::sim
