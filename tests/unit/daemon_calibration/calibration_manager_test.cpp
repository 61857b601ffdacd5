// Unit tests of the daemon's calibration manager (daemon/calibration), DDS-free.
//
// The sky: core/sim truth of a leveled, north-aligned base at the seed's site, imaged through
// a TRUE physical model (distortion, principal point offset, mounting rotation) of the seed's
// 2 deg sensor, with 0.05 px Gaussian noise on the centroids, turned into the FrameSolutions
// the daemon's workers would give. The manager starts with the nominal (wrong) model.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/astro/posix_time.hpp"
#include "core/calib/calibration_file.hpp"
#include "core/calib/validation.hpp"
#include "core/common/units.hpp"
#include "core/sim/sky_scene.hpp"
#include "core/sim/synthetic_sky.hpp"
#include "daemon/calibration/calibration_manager.hpp"
#include "daemon/calibration/calibration_router.hpp"
#include "tests/accuracy/calib/seed_scenario.hpp"

namespace startrack::daemon {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr double kSigmaPx = 0.05;
constexpr int kFrames = 24;  // 18 fitted, 6 held out (every 4th)

// The seed's 2 deg sensor and site (tests/accuracy/calib/seed_scenario.hpp), ~20 stars per
// frame on the synthetic sky.
sim::SensorDescription seed_sensor() {
  return calib::seed::seed_sensor(0.0, 4.7);
}

astro::Site seed_site() {
  return calib::seed::seed_site();
}

const astro::Weather kWeather{1013.0, 0.0, 0.6, 0.55};

struct SimFrame {
  solve::FrameSolution solution;
  FrameInfo info;
};

// The Earth's orientation the frames are rendered with (and, unless told otherwise, solved
// with: the conditions the daemon passes with each frame).
struct Earth {
  astro::EarthOrientation truth;   // rendered
  astro::EarthOrientation solved;  // in the frame's conditions
};

// Frame k: 5 minutes apart from 2013-12-14 09:00 UTC (night at the site), so the zenith field
// moves through new stars.
// optical = true: random pointings over the sky (any roll) instead of the leveled base.
std::vector<SimFrame> make_frames(int count, std::uint64_t seed, double spacing_s = 300.0,
                                  bool optical = false, const Earth& earth = {}) {
  const sim::SensorDescription sensor = seed_sensor();
  const sim::StarSource stars = sim::synthetic_sky({});
  const calib::SensorModel truth_model = sensor.true_model();
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, kSigmaPx);
  std::vector<SimFrame> out;
  for (int k = 0; k < count; ++k) {
    astro::TwoPartJd utc = astro::utc_from_calendar(2013, 12, 14, 9, 0, 0.0, "test");
    utc.jd2 += k * spacing_s / 86400.0;
    sim::SceneSpec spec;
    if (optical) {
      std::uniform_real_distribution<double> u01(0.0, 1.0);
      sim::IcrsPointing p;
      p.sky.ra_rad = kTwoPi * u01(rng);
      p.sky.dec_rad = std::asin(2.0 * u01(rng) - 1.0);
      p.sky.roll_rad = kTwoPi * u01(rng);
      p.utc = utc;
      spec.pointing = p;
    } else {
      sim::SitePointing p;
      p.site = seed_site();
      p.utc = utc;
      p.dut1_s = earth.truth.dut1_s;
      p.polar_motion = earth.truth;
      p.weather = kWeather;
      spec.pointing = p;
    }
    const sim::SceneTruth truth = sim::compute_scene(sensor, spec, stars);
    const Eigen::Vector3d centre =
        truth.base_from_icrs.transpose() *
        *truth_model.pixel_to_base_direction(
            {truth_model.geometry().centre_x_px(), truth_model.geometry().centre_y_px()});
    std::map<std::uint32_t, sim::SkyStar> by_id;
    for (const auto& s : stars(centre, deg_to_rad(2.5), sensor.optics.magnitude_limit)) {
      by_id[s.id] = s;
    }
    SimFrame f;
    f.solution.status = solve::SolveStatus::kDegraded;  // a wrong model leaves big residuals
    f.solution.true_attitude = true;
    for (const auto& t : truth.stars) {
      if (!t.on_detector || !by_id.count(t.id)) continue;
      const sim::SkyStar& c = by_id.at(t.id);
      solve::SolvedStar s;
      s.catalog_id = t.id;
      s.vmag = t.vmag;
      s.x_px = t.x_px + noise(rng);
      s.y_px = t.y_px + noise(rng);
      s.sigma_px = kSigmaPx;
      s.ra_rad = c.astrometry.ra_rad;
      s.dec_rad = c.astrometry.dec_rad;
      s.pm_ra_rad_per_yr = c.astrometry.pm_ra_rad_per_yr;
      s.pm_dec_rad_per_yr = c.astrometry.pm_dec_rad_per_yr;
      s.parallax_arcsec = c.astrometry.parallax_arcsec;
      f.solution.matched.push_back(s);
    }
    f.info.name = "frame " + std::to_string(k);
    f.info.conditions.time = astro::time_scales_from_utc(utc, earth.solved.dut1_s, "test DUT1");
    f.info.conditions.eop = earth.solved;
    f.info.conditions.site = seed_site();
    f.info.conditions.weather = kWeather;
    out.push_back(std::move(f));
  }
  return out;
}

const std::vector<SimFrame>& frames() {
  static const std::vector<SimFrame> f = make_frames(kFrames, 11);
  return f;
}

// Every status the manager published, with waiting.
class StatusLog {
 public:
  void add(const CalibrationStatusUpdate& u) {
    std::lock_guard lock(mutex_);
    updates_.push_back(u);
    cv_.notify_all();
  }
  // Waits until a status for `request_id` in a final state arrives; returns it.
  std::optional<CalibrationStatusUpdate> wait_final(const std::string& request_id,
                                                    std::chrono::milliseconds timeout = 20s) {
    std::unique_lock lock(mutex_);
    std::optional<CalibrationStatusUpdate> found;
    cv_.wait_for(lock, timeout, [&] {
      for (const auto& u : updates_) {
        if (u.request_id == request_id && is_final(u.state)) {
          found = u;
          return true;
        }
      }
      return false;
    });
    return found;
  }
  std::vector<CalibrationStatusUpdate> of(const std::string& request_id) const {
    std::lock_guard lock(mutex_);
    std::vector<CalibrationStatusUpdate> out;
    for (const auto& u : updates_) {
      if (u.request_id == request_id) out.push_back(u);
    }
    return out;
  }
  static bool is_final(CalibrationState s) {
    return s == CalibrationState::kApplied || s == CalibrationState::kRejected ||
           s == CalibrationState::kFailed || s == CalibrationState::kDryRunDone;
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<CalibrationStatusUpdate> updates_;
};

fs::path temp_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("startrack_calmgr_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

CalibrationLimits test_limits(const fs::path& dir) {
  CalibrationLimits l;
  l.max_frames = 200;
  l.max_duration_s = 7200.0;
  l.min_frames = 8;
  l.holdout_every = 4;
  l.accept_max_rms_out_of_sample_arcsec = 2.0;
  l.accept_max_rms_ratio = 1.0;
  l.accept_max_installation_change_arcsec = 600.0;
  l.max_requests_per_minute = 100;
  l.calibration_dir = dir;
  // Several tests calibrate under a request's own site or DUT1; the default (off) has its
  // own test, LeadingOverridesAreRefusedUnlessConfigured.
  l.allow_request_overrides = true;
  return l;
}

CalibrationConditions test_conditions() {
  return {true};
}

std::shared_ptr<const calib::SensorModel> nominal_model() {
  return std::make_shared<const calib::SensorModel>(calib::SensorModel::nominal(
      calib::SensorModelType::kPhysical, seed_sensor().nominal_geometry()));
}

CalibrationRequestSpec leading_request(const std::string& id, std::uint32_t n = kFrames) {
  CalibrationRequestSpec r;
  r.request_id = id;
  r.requester = "unit test";
  r.mode = calib::CalibrationMode::kLeading;
  r.model = "physical";
  r.frames = n;
  return r;
}

struct Harness {
  explicit Harness(const std::string& name, CalibrationConditions conditions = test_conditions())
      : dir(temp_dir(name)),
        manager(
            test_limits(dir), std::move(conditions), nominal_model(), "cal-initial",
            [this](const CalibrationStatusUpdate& u) { log.add(u); },
            [this](std::shared_ptr<const calib::SensorModel> m, const std::string& id) {
              std::lock_guard lock(apply_mutex);
              applied_model = std::move(m);
              applied_id = id;
              ++apply_calls;
            }) {}
  ~Harness() {
    manager.stop();
    fs::remove_all(dir);
  }
  void feed(std::size_t count) {
    for (std::size_t k = 0; k < count && k < frames().size(); ++k) {
      manager.on_frame(frames()[k].solution, frames()[k].info);
    }
  }
  fs::path dir;
  StatusLog log;
  std::mutex apply_mutex;
  std::shared_ptr<const calib::SensorModel> applied_model;
  std::string applied_id;
  int apply_calls = 0;
  CalibrationManager manager;
};

// Noise floor of the held-out total RMS: sigma_px x plate scale per axis, two axes.
double floor_total_arcsec() {
  return std::sqrt(2.0) * kSigmaPx * rad_to_arcsec(1.0 / seed_sensor().focal_length_px());
}

// Model error bound of a fit: p free parameters from n stars (2n equations) of per-axis noise
// s are uncertain by about s sqrt(p / n) per axis at the stars; both axes, and 3 times that
// for the field corners where fewer stars constrain the fit.
double fit_tolerance_arcsec(std::uint32_t stars_used, int free_params = 9) {
  return 3.0 * floor_total_arcsec() * std::sqrt(static_cast<double>(free_params) / stars_used);
}

TEST(CalibrationManager, LeadingRequestCollectsFitsValidatesAndApplies) {
  Harness h("leading");
  (void)frames();  // simulated before the clock starts
  ASSERT_TRUE(h.manager.submit(leading_request("lead-1")));
  EXPECT_TRUE(h.manager.busy());
  const auto t0 = std::chrono::steady_clock::now();
  h.feed(kFrames);
  // on_frame only copies: feeding every frame takes far less than one frame period.
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 100ms);
  const auto final = h.log.wait_final("lead-1");
  ASSERT_TRUE(final.has_value());
  ASSERT_EQ(final->state, CalibrationState::kApplied) << final->reason;

  // States in order: collecting..., fitting, validating, applied.
  std::vector<CalibrationState> seen;
  for (const auto& u : h.log.of("lead-1")) {
    if (seen.empty() || seen.back() != u.state) seen.push_back(u.state);
  }
  const std::vector<CalibrationState> expected = {
      CalibrationState::kCollecting, CalibrationState::kFitting, CalibrationState::kValidating,
      CalibrationState::kApplied};
  EXPECT_EQ(seen, expected);
  EXPECT_EQ(final->frames_collected, static_cast<std::uint32_t>(kFrames));
  EXPECT_EQ(final->frames_wanted, static_cast<std::uint32_t>(kFrames));
  EXPECT_GT(final->stars_used, 200u);

  // Held-out RMS: at the noise floor (within 20 %), far below the nominal model's.
  const double oos_arcsec = rad_to_arcsec(final->rms_out_of_sample_rad);
  EXPECT_LT(oos_arcsec, 1.2 * floor_total_arcsec());
  EXPECT_GT(oos_arcsec, 0.8 * floor_total_arcsec());
  EXPECT_LT(final->rms_out_of_sample_rad, final->rms_before_rad);
  EXPECT_GT(rad_to_arcsec(final->rms_before_rad), 10.0);  // nominal: 3.8 px off-centre, tilts

  // The applied model against the truth over the field: a least-squares fit of p free
  // parameters from n stars of per-axis noise s is uncertain by about s sqrt(p / n) at the
  // stars; 3 times that allows for the corners.
  std::lock_guard lock(h.apply_mutex);
  ASSERT_EQ(h.apply_calls, 1);
  ASSERT_TRUE(h.applied_model);
  const double tolerance_arcsec = fit_tolerance_arcsec(final->stars_used);
  const auto error = calib::model_error_over_field(*h.applied_model, seed_sensor().true_model());
  EXPECT_LT(error.rms_arcsec, tolerance_arcsec);
  const auto error_before =
      calib::model_error_over_field(*nominal_model(), seed_sensor().true_model());
  EXPECT_GT(error_before.rms_arcsec, 100.0 * tolerance_arcsec);
  std::printf(
      "stars used %u, rejected %u; held-out RMS %.3f\" (floor %.3f\"), before %.1f\"; in-sample "
      "%.3f\"; model error %.3f\" rms, %.3f\" max (tolerance %.3f\"; nominal %.1f\")\n",
      final->stars_used, final->stars_rejected, oos_arcsec, floor_total_arcsec(),
      rad_to_arcsec(final->rms_before_rad), rad_to_arcsec(final->rms_in_sample_rad),
      error.rms_arcsec, error.max_arcsec, tolerance_arcsec, error_before.rms_arcsec);

  // Ids: the applied one is in use, written, current, and reads back with the same id.
  EXPECT_EQ(final->calibration_id_new, h.applied_id);
  EXPECT_EQ(final->calibration_id_in_use, h.applied_id);
  EXPECT_EQ(h.manager.calibration_id_in_use(), h.applied_id);
  const calib::CalibrationRecord record =
      calib::read_calibration_file(h.dir / (h.applied_id + ".json"));
  EXPECT_EQ(record.id, h.applied_id);
  EXPECT_EQ(record.provenance.at("request_id"), "lead-1");
  EXPECT_EQ(record.provenance.at("requester"), "unit test");
  EXPECT_EQ(record.provenance.at("frames").size(), static_cast<std::size_t>(kFrames));
  const auto current = CalibrationManager::load_current(h.dir);
  ASSERT_TRUE(current.has_value());
  EXPECT_EQ(current->id, h.applied_id);
  EXPECT_TRUE(fs::is_symlink(h.dir / kCurrentCalibrationName));
  EXPECT_FALSE(h.manager.busy());
}

// A leading collection with a base attitude source: each collected frame's base reference is
// replaced by the smoothed one (CalibrationConditions::smoothed_base_reference) once the
// newest frame is more than the half window after it, the last at the end of the collection,
// each frame asked once at its own mid-exposure; the fit then uses the smoothed references.
// The frames come with a leveled reference ("interpolated"), the smoother answers a base
// turned 300" about its x axis: the applied installation must show the 300" (the frames' own
// references would give the truth, within the fit's ~0.1").
TEST(CalibrationManager, LeadingFramesGetTheSmoothedBaseReference) {
  constexpr double kTurnArcsec = 300.0;
  std::mutex asked_mutex;
  std::vector<std::int64_t> asked;
  CalibrationConditions conditions = test_conditions();
  conditions.smoothing_half_window_s = 0.25;
  conditions.smoothed_base_reference = [&](std::int64_t utc_ns) {
    std::lock_guard lock(asked_mutex);
    asked.push_back(utc_ns);
    attitude::BaseReference r;
    r.ned_from_base =
        Eigen::AngleAxisd(arcsec_to_rad(kTurnArcsec), Eigen::Vector3d::UnitX()).toRotationMatrix();
    r.source = "smoothed";
    return std::optional<attitude::BaseReference>(r);
  };
  Harness h("smoothed", conditions);
  ASSERT_TRUE(h.manager.submit(leading_request("smooth-1")));
  std::vector<SimFrame> fed = frames();
  for (SimFrame& f : fed) {
    attitude::BaseReference r;
    r.source = "interpolated";
    f.info.conditions.base_reference = r;
  }
  const auto n = static_cast<std::size_t>(kFrames);
  for (std::size_t k = 0; k < n; ++k) {
    h.manager.on_frame(fed[k].solution, fed[k].info);
    std::lock_guard lock(asked_mutex);
    // Frames are 300 s apart: every frame before the newest has its samples complete.
    EXPECT_EQ(asked.size(), k + 1 == n ? n : k) << "after frame " << k;
  }
  const auto final = h.log.wait_final("smooth-1");
  ASSERT_TRUE(final.has_value());
  ASSERT_EQ(final->state, CalibrationState::kApplied) << final->reason;
  ASSERT_EQ(asked.size(), n);
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_EQ(asked[k], astro::posix_ns_from_utc(fed[k].info.conditions.time->utc));
  }
  std::lock_guard lock(h.apply_mutex);
  ASSERT_TRUE(h.applied_model);
  const calib::InstallationAngles d =
      calib::installation_difference(*h.applied_model, seed_sensor().true_model());
  const double tilt_arcsec = rad_to_arcsec(std::hypot(d.tilt_x_rad, d.tilt_y_rad));
  std::printf("installation with the smoothed references: tilt %.2f\" from the truth\n",
              tilt_arcsec);
  EXPECT_NEAR(tilt_arcsec, kTurnArcsec, 2.0);
}

TEST(CalibrationManager, LiveRateFramesOfOneFieldCalibrate) {
  // The daemon's case: frames a fraction of a second apart, the same ~20 stars in each.
  const std::vector<SimFrame> live = make_frames(40, 5, 0.5);
  Harness h("live");
  ASSERT_TRUE(h.manager.submit(leading_request("live-1", 40)));
  for (const auto& f : live) h.manager.on_frame(f.solution, f.info);
  const auto final = h.log.wait_final("live-1");
  ASSERT_TRUE(final.has_value());
  ASSERT_EQ(final->state, CalibrationState::kApplied) << final->reason;
  // The held-out frames hold the same stars here (independent noise only).
  EXPECT_LT(rad_to_arcsec(final->rms_out_of_sample_rad), 1.2 * floor_total_arcsec());
  std::lock_guard lock(h.apply_mutex);
  ASSERT_TRUE(h.applied_model);
  const auto error = calib::model_error_over_field(*h.applied_model, seed_sensor().true_model());
  EXPECT_LT(error.rms_arcsec, fit_tolerance_arcsec(final->stars_used));
  std::printf(
      "one field, 40 frames 0.5 s apart: held-out %.3f\", model error %.3f\" rms, "
      "%.3f\" max\n",
      rad_to_arcsec(final->rms_out_of_sample_rad), error.rms_arcsec, error.max_arcsec);
}

TEST(CalibrationManager, OpticalRequestFitsRandomPointings) {
  // Apparent (GCRS) references, one attitude per frame; the physical model's rotation and
  // principal point are the gauge (held), so the model error is taken modulo a rotation.
  const std::vector<SimFrame> sky = make_frames(24, 9, 60.0, true);
  Harness h("optical");
  CalibrationRequestSpec r = leading_request("opt-1", 24);
  r.mode = calib::CalibrationMode::kOptical;
  ASSERT_TRUE(h.manager.submit(r));
  for (const auto& f : sky) h.manager.on_frame(f.solution, f.info);
  const auto final = h.log.wait_final("opt-1");
  ASSERT_TRUE(final.has_value());
  ASSERT_EQ(final->state, CalibrationState::kApplied) << final->reason;
  const double oos_arcsec = rad_to_arcsec(final->rms_out_of_sample_rad);
  EXPECT_LT(oos_arcsec, 1.2 * floor_total_arcsec());
  EXPECT_LT(final->rms_out_of_sample_rad, final->rms_before_rad);
  std::lock_guard lock(h.apply_mutex);
  ASSERT_TRUE(h.applied_model);
  const auto error =
      calib::model_error_over_field(*h.applied_model, seed_sensor().true_model(), 33, true);
  // 24 attitudes (3 each) besides the 9 model parameters: p = 9 + 3 x 18 per the fitted frames.
  EXPECT_LT(error.rms_arcsec, fit_tolerance_arcsec(final->stars_used, 9 + 3 * 18));
  std::printf(
      "optical, 24 random pointings: held-out %.3f\" (before %.3f\"), model error "
      "(rotation removed) %.3f\" rms, %.3f\" max\n",
      oos_arcsec, rad_to_arcsec(final->rms_before_rad), error.rms_arcsec, error.max_arcsec);
}

TEST(CalibrationManager, DryRunFitsAndValidatesWithoutApplying) {
  Harness h("dryrun");
  CalibrationRequestSpec r = leading_request("dry-1", 12);
  r.dry_run = true;
  ASSERT_TRUE(h.manager.submit(r));
  h.feed(12);
  const auto final = h.log.wait_final("dry-1");
  ASSERT_TRUE(final.has_value());
  ASSERT_EQ(final->state, CalibrationState::kDryRunDone) << final->reason;
  EXPECT_FALSE(final->calibration_id_new.empty());
  EXPECT_EQ(final->calibration_id_in_use, "cal-initial");
  EXPECT_EQ(h.manager.calibration_id_in_use(), "cal-initial");
  EXPECT_EQ(h.apply_calls, 0);
  EXPECT_FALSE(CalibrationManager::load_current(h.dir).has_value());
}

// installation_only (the request's field) reaches the one calibration path: the harness's
// model in use has the nominal lens, which the full fit of DryRunFitsAndValidatesWithoutApplying
// corrects to the noise floor on these 12 frames (dry_run_done); with the lens held, the
// installation alone cannot, and the held-out RMS bound (2" here) refuses it.
TEST(CalibrationManager, InstallationOnlyRequestHoldsTheLens) {
  Harness h("instonly");
  CalibrationRequestSpec r = leading_request("inst-1", 12);
  r.dry_run = true;
  r.installation_only = true;
  ASSERT_TRUE(h.manager.submit(r));
  h.feed(12);
  const auto final = h.log.wait_final("inst-1");
  ASSERT_TRUE(final.has_value());
  EXPECT_EQ(final->state, CalibrationState::kRejected) << final->reason;
  EXPECT_NE(final->reason.find("held-out RMS"), std::string::npos) << final->reason;
}

TEST(CalibrationManager, DurationEndsTheCollectionOnFrameTime) {
  Harness h("duration");
  CalibrationRequestSpec r = leading_request("dur-1", 0);
  r.duration_s = 3600.0;  // frames 300 s apart: frames 0..12 span 3600 s
  r.dry_run = true;
  ASSERT_TRUE(h.manager.submit(r));
  h.feed(kFrames);
  const auto final = h.log.wait_final("dur-1");
  ASSERT_TRUE(final.has_value());
  EXPECT_EQ(final->state, CalibrationState::kDryRunDone) << final->reason;
  EXPECT_EQ(final->frames_collected, 13u);
  EXPECT_EQ(final->frames_wanted, 0u);
}

TEST(CalibrationManager, UnusableSolutionsAreNotCollected) {
  Harness h("unusable");
  ASSERT_TRUE(h.manager.submit(leading_request("use-1", 8)));
  solve::FrameSolution lost = frames()[0].solution;
  lost.status = solve::SolveStatus::kNotIdentified;
  solve::FrameSolution few = frames()[0].solution;
  few.matched.resize(3);
  FrameInfo no_time = frames()[0].info;
  no_time.conditions.time.reset();
  h.manager.on_frame(lost, frames()[0].info);
  h.manager.on_frame(few, frames()[0].info);
  h.manager.on_frame(frames()[0].solution, no_time);
  h.manager.on_frame(frames()[0].solution, frames()[0].info);
  std::this_thread::sleep_for(250ms);  // past the progress rate limit
  h.manager.on_frame(frames()[1].solution, frames()[1].info);
  const CalibrationStatusUpdate s = h.manager.last_status();
  EXPECT_EQ(s.state, CalibrationState::kCollecting);
  EXPECT_EQ(s.frames_collected, 2u);
  EXPECT_NEAR(s.progress, 2.0 / 8.0, 1e-12);
}

TEST(CalibrationManager, ProgressIsRateLimited) {
  Harness h("rate");
  (void)frames();
  ASSERT_TRUE(h.manager.submit(leading_request("rate-1")));
  const auto t0 = std::chrono::steady_clock::now();
  h.feed(kFrames);
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(h.log.wait_final("rate-1").has_value());
  int collecting = 0;
  for (const auto& u : h.log.of("rate-1")) {
    if (u.state == CalibrationState::kCollecting) ++collecting;
  }
  // The accepting update, the final one, and at most 5 Hz in between.
  EXPECT_LE(collecting, 2 + static_cast<int>(std::ceil(elapsed_s * 5.0)) + 1);
  EXPECT_GE(collecting, 2);
}

TEST(CalibrationManager, SecondRequestWhileOneRunsIsRejectedAndTheFirstCompletes) {
  Harness h("busy");
  ASSERT_TRUE(h.manager.submit(leading_request("first")));
  h.feed(5);
  EXPECT_FALSE(h.manager.submit(leading_request("second")));
  const auto second = h.log.wait_final("second", 2s);
  ASSERT_TRUE(second.has_value());
  EXPECT_EQ(second->state, CalibrationState::kRejected);
  EXPECT_NE(second->reason.find("busy with request 'first'"), std::string::npos) << second->reason;
  EXPECT_NE(second->reason.find("not queued"), std::string::npos);
  // The last state published is the running request's again (the topic keeps one sample).
  EXPECT_EQ(h.manager.last_status().request_id, "first");
  EXPECT_EQ(h.manager.last_status().state, CalibrationState::kCollecting);
  // Frames 5.. go on to the first request.
  for (std::size_t k = 5; k < frames().size(); ++k) {
    h.manager.on_frame(frames()[k].solution, frames()[k].info);
  }
  const auto first = h.log.wait_final("first");
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->state, CalibrationState::kApplied) << first->reason;
  EXPECT_EQ(first->frames_collected, static_cast<std::uint32_t>(kFrames));
}

void expect_rejected(Harness& h, const CalibrationRequestSpec& r, const std::string& reason_part) {
  EXPECT_FALSE(h.manager.submit(r)) << r.request_id;
  const auto u = h.log.wait_final(r.request_id, 2s);
  ASSERT_TRUE(u.has_value()) << r.request_id;
  EXPECT_EQ(u->state, CalibrationState::kRejected) << r.request_id;
  EXPECT_NE(u->reason.find(reason_part), std::string::npos)
      << r.request_id << ": " << u->reason << " (expected \"" << reason_part << "\")";
}

TEST(CalibrationManager, BadRequestsAreRejectedWithTheirReason) {
  Harness h("bad");
  auto r = leading_request("unknown-model");
  r.model = "zernike";
  expect_rejected(h, r, "unknown model");
  r = leading_request("nothing");
  r.frames = 0;
  r.duration_s = 0.0;
  expect_rejected(h, r, "neither frames nor duration_s");
  r = leading_request("huge", 4000000000u);
  expect_rejected(h, r, "huge frame count");
  r = leading_request("few", 3);
  expect_rejected(h, r, "below min_frames");
  r = leading_request("long", 0);
  r.duration_s = 1e9;
  expect_rejected(h, r, "exceeds max_duration_s");
  r = leading_request("nan-duration", 0);
  r.duration_s = std::nan("");
  expect_rejected(h, r, "duration_s");
  r = leading_request("nan-site");
  r.site = astro::Site{std::nan(""), 0.5, 0.0};
  expect_rejected(h, r, "site override: site_lon_rad is not finite");
  r = leading_request("bad-latitude");
  r.site = astro::Site{2.0, 2.0, 0.0};
  expect_rejected(h, r, "latitude");
  r = leading_request("bad-weather");
  r.weather = astro::Weather{5000.0, 10.0, 0.5, 0.55};
  expect_rejected(h, r, "pressure");
  r = leading_request("inf-weather");
  r.weather = astro::Weather{1000.0, std::numeric_limits<double>::infinity(), 0.5, 0.55};
  expect_rejected(h, r, "weather override: temperature_c is not finite");
  r = leading_request("bad-dut1");
  r.dut1_s = 1.5;
  expect_rejected(h, r, "dut1_s");
  r = leading_request("optical-time-offset");
  r.mode = calib::CalibrationMode::kOptical;
  r.estimate_time_offset = true;
  expect_rejected(h, r, "estimate_time_offset is only for leading mode");
  r = leading_request("installation-only-poly14");
  r.model = "poly14";
  r.installation_only = true;
  expect_rejected(h, r, "installation_only needs the physical model");
  r = leading_request("");
  EXPECT_FALSE(h.manager.submit(r));
  EXPECT_EQ(h.manager.last_status().reason, "request_id is empty");
  // None of them started anything; a good one still runs.
  EXPECT_FALSE(h.manager.busy());
  EXPECT_TRUE(h.manager.submit(leading_request("good")));
}

TEST(CalibrationManager, LeadingModeWithoutAnySiteIsRejected) {
  CalibrationConditions no_site = test_conditions();
  no_site.site_available = false;
  Harness h("nosite", no_site);
  expect_rejected(h, leading_request("lead-nosite"), "leading mode needs a site");
  auto r = leading_request("lead-site-given");
  r.site = seed_site();
  EXPECT_TRUE(h.manager.submit(r));
}

TEST(CalibrationManager, LeadingFramesWithoutASiteAreNotCollected) {
  // position.from_dds before the first ShipPosition: solved frames without a site.
  Harness h("framenosite");
  ASSERT_TRUE(h.manager.submit(leading_request("lead-framenosite", 8)));
  FrameInfo no_site = frames()[0].info;
  no_site.conditions.site.reset();
  h.manager.on_frame(frames()[0].solution, no_site);
  h.manager.on_frame(frames()[1].solution, frames()[1].info);
  std::this_thread::sleep_for(250ms);  // past the progress rate limit
  h.manager.on_frame(frames()[2].solution, frames()[2].info);
  EXPECT_EQ(h.manager.last_status().frames_collected, 2u);
}

// The installation of `model` against the truth's, in units of its 1-sigma from the record's
// covariance (per angle: tilt_x, tilt_y, roll), and in arcsec.
struct InstallationError {
  Eigen::Vector3d arcsec;
  Eigen::Vector3d sigmas;
};
InstallationError installation_error(const calib::CalibrationRecord& record) {
  const calib::InstallationAngles d =
      calib::installation_difference(record.model, seed_sensor().true_model());
  const Eigen::Matrix3d cov = calib::installation_covariance(record.model, record.covariance);
  InstallationError e;
  e.arcsec = {rad_to_arcsec(d.tilt_x_rad), rad_to_arcsec(d.tilt_y_rad), rad_to_arcsec(d.roll_rad)};
  for (int k = 0; k < 3; ++k) e.sigmas(k) = e.arcsec(k) / rad_to_arcsec(std::sqrt(cov(k, k)));
  return e;
}

TEST(CalibrationManager, LeadingCalibrationUsesEachFramesOwnEarthOrientation) {
  // The daemon with time.iers_file: the solver's UT1 and polar motion come from the IERS
  // table (here DUT1 0.8 s, polar motion 0.25"/0.35"), far from a configured time.dut1_s of
  // 0. The frames carry those conditions; the fitted installation must match the truth
  // within its noise. Control: the same frames with DUT1 0 and no polar motion in their
  // conditions (what the leading fit used before: time.dut1_s only) tilt the installation by
  // the Earth rotation error (0.8 s = 12" about the polar axis), many sigmas away.
  const astro::EarthOrientation iers{0.8, arcsec_to_rad(0.25), arcsec_to_rad(0.35)};
  const std::vector<SimFrame> right = make_frames(kFrames, 21, 300.0, false, {iers, iers});
  const std::vector<SimFrame> wrong = make_frames(kFrames, 21, 300.0, false, {iers, {}});
  const auto calibrate = [](const std::vector<SimFrame>& sim, const std::string& name) {
    Harness h(name);
    CalibrationRequestSpec r = leading_request(name);
    r.dry_run = true;
    EXPECT_TRUE(h.manager.submit(r));
    for (const auto& f : sim) h.manager.on_frame(f.solution, f.info);
    const auto final = h.log.wait_final(name);
    EXPECT_TRUE(final.has_value());
    EXPECT_EQ(final->state, CalibrationState::kDryRunDone) << final->reason;
    return calib::read_calibration_file(h.dir / (final->calibration_id_new + ".json"));
  };
  const calib::CalibrationRecord with_iers = calibrate(right, "eop-iers");
  const InstallationError e = installation_error(with_iers);
  std::printf(
      "frame conditions from IERS: installation error %.3f\" %.3f\" %.3f\" (%.1f %.1f "
      "%.1f sigma)\n",
      e.arcsec(0), e.arcsec(1), e.arcsec(2), e.sigmas(0), e.sigmas(1), e.sigmas(2));
  for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(e.sigmas(k)), 4.0) << "angle " << k;
  // The record names the conditions each frame was converted with.
  const auto& f0 = with_iers.provenance.at("frames").at(0);
  EXPECT_NEAR(f0.at("dut1_s").get<double>(), 0.8, 1e-12);
  EXPECT_NEAR(f0.at("polar_motion_arcsec").at(1).get<double>(), 0.35, 1e-9);

  const InstallationError old = installation_error(calibrate(wrong, "eop-dut1-zero"));
  std::printf(
      "frame conditions with DUT1 0: installation error %.3f\" %.3f\" %.3f\" (%.1f %.1f "
      "%.1f sigma)\n",
      old.arcsec(0), old.arcsec(1), old.arcsec(2), old.sigmas(0), old.sigmas(1), old.sigmas(2));
  EXPECT_GT(old.sigmas.cwiseAbs().maxCoeff(), 10.0);
}

TEST(CalibrationManager, FloodIsRejected) {
  const fs::path dir = temp_dir("flood");
  CalibrationLimits limits = test_limits(dir);
  limits.max_requests_per_minute = 3;
  StatusLog log;
  CalibrationManager m(
      limits, test_conditions(), nominal_model(), "cal-initial",
      [&](const CalibrationStatusUpdate& u) { log.add(u); }, nullptr);
  EXPECT_TRUE(m.submit(leading_request("f0")));
  EXPECT_FALSE(m.submit(leading_request("f1")));  // busy
  EXPECT_FALSE(m.submit(leading_request("f2")));  // busy
  EXPECT_FALSE(m.submit(leading_request("f3")));  // the 4th in a minute
  const auto u = log.wait_final("f3", 2s);
  ASSERT_TRUE(u.has_value());
  EXPECT_EQ(u->state, CalibrationState::kRejected);
  EXPECT_NE(u->reason.find("flood"), std::string::npos) << u->reason;
  EXPECT_TRUE(m.busy());  // f0 undisturbed
  m.stop();
  fs::remove_all(dir);
}

TEST(CalibrationManager, FitExceptionIsReportedAsFailed) {
  // A site 20 deg away from the one the frames were taken at puts the zenith outside the
  // 2 deg field: the fit refuses it.
  Harness h("failed");
  auto r = leading_request("far-site", 8);
  r.site = astro::make_site_deg(121.4, 58.5, 0.0, "test");
  ASSERT_TRUE(h.manager.submit(r));
  h.feed(8);
  const auto final = h.log.wait_final("far-site");
  ASSERT_TRUE(final.has_value());
  EXPECT_EQ(final->state, CalibrationState::kFailed);
  EXPECT_NE(final->reason.find("zenith"), std::string::npos) << final->reason;
  EXPECT_EQ(h.apply_calls, 0);
}

TEST(CalibrationManager, StopDuringCollectionReturnsPromptly) {
  Harness h("stop");
  ASSERT_TRUE(h.manager.submit(leading_request("stop-1")));
  h.feed(3);
  const auto t0 = std::chrono::steady_clock::now();
  h.manager.stop();
  // The bound is the service's: startrackd must be gone within 2 s of SIGTERM, and stop()
  // is part of that (release builds take milliseconds here; Debug+ASan much longer).
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1500ms);
  const auto final = h.log.wait_final("stop-1", 1s);
  ASSERT_TRUE(final.has_value());
  EXPECT_EQ(final->state, CalibrationState::kFailed);
  EXPECT_NE(final->reason.find("cancelled"), std::string::npos);
  EXPECT_FALSE(h.manager.submit(leading_request("after-stop")));
  h.manager.stop();  // idempotent
}

TEST(CalibrationManager, StopDuringTheFitReturnsPromptly) {
  // 192 frames (the 24 simulated ones, 8 times): a fit of about a second on this machine.
  Harness h("stopfit");
  ASSERT_TRUE(h.manager.submit(leading_request("stopfit-1", 192)));
  for (int round = 0; round < 8; ++round) h.feed(kFrames);
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (h.manager.last_status().state != CalibrationState::kFitting &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(1ms);
  }
  ASSERT_EQ(h.manager.last_status().state, CalibrationState::kFitting);
  std::this_thread::sleep_for(20ms);  // into the Ceres iterations
  const auto t0 = std::chrono::steady_clock::now();
  h.manager.stop();
  // As above: within the 2 s SIGTERM budget. The fit is cancelled at its next Ceres
  // iteration: 40-60 ms in a release build, 1.4 s once in a Debug ASan build on 2 cores.
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2000ms);
  const auto final = h.log.wait_final("stopfit-1", 1s);
  ASSERT_TRUE(final.has_value());
  EXPECT_EQ(final->state, CalibrationState::kFailed) << final->reason;
  EXPECT_NE(final->reason.find("cancelled"), std::string::npos) << final->reason;
  EXPECT_EQ(h.apply_calls, 0);
  std::printf("stop during the fit: %.1f ms: %s\n",
              1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
              final->reason.c_str());
}

TEST(CalibrationManager, FitStoppedByItsTimeLimitIsRejected) {
  const fs::path dir = temp_dir("timelimit");
  CalibrationLimits limits = test_limits(dir);
  limits.max_fit_time_s = 1e-6;  // every Ceres solve stops at its first check
  StatusLog log;
  int applied = 0;
  CalibrationManager m(
      limits, test_conditions(), nominal_model(), "cal-initial",
      [&](const CalibrationStatusUpdate& u) { log.add(u); },
      [&](std::shared_ptr<const calib::SensorModel>, const std::string&) { ++applied; });
  ASSERT_TRUE(m.submit(leading_request("slow-1", 12)));
  for (std::size_t k = 0; k < 12; ++k) m.on_frame(frames()[k].solution, frames()[k].info);
  const auto final = log.wait_final("slow-1");
  ASSERT_TRUE(final.has_value());
  EXPECT_TRUE(final->state == CalibrationState::kRejected ||
              final->state == CalibrationState::kFailed)
      << to_string(final->state);
  EXPECT_TRUE(final->reason.find("did not converge") != std::string::npos ||
              final->reason.find("solver failed") != std::string::npos)
      << final->reason;
  std::printf("time limit: %s: %s\n", to_string(final->state), final->reason.c_str());
  m.stop();
  EXPECT_EQ(applied, 0);
  fs::remove_all(dir);
}

TEST(CalibrationManager, AppliedCalibrationSurvivesARestart) {
  const fs::path dir = temp_dir("restart");
  EXPECT_FALSE(CalibrationManager::load_current(dir).has_value());
  std::string id;
  {
    StatusLog log;
    CalibrationManager m(
        test_limits(dir), test_conditions(), nominal_model(), "cal-initial",
        [&](const CalibrationStatusUpdate& u) { log.add(u); }, nullptr);
    ASSERT_TRUE(m.submit(leading_request("restart-1", 12)));
    for (std::size_t k = 0; k < 12; ++k) m.on_frame(frames()[k].solution, frames()[k].info);
    const auto final = log.wait_final("restart-1");
    ASSERT_TRUE(final.has_value());
    ASSERT_EQ(final->state, CalibrationState::kApplied) << final->reason;
    id = final->calibration_id_new;
  }
  const auto loaded = CalibrationManager::load_current(dir);
  ASSERT_TRUE(loaded.has_value());
  EXPECT_EQ(loaded->id, id);
  ASSERT_TRUE(loaded->model);
  EXPECT_EQ(loaded->model->type(), calib::SensorModelType::kPhysical);
  // The restarted daemon announces it as the id in use.
  StatusLog log;
  CalibrationManager m(
      test_limits(dir), test_conditions(), loaded->model, loaded->id,
      [&](const CalibrationStatusUpdate& u) { log.add(u); }, nullptr);
  EXPECT_EQ(m.last_status().state, CalibrationState::kIdle);
  EXPECT_EQ(m.last_status().calibration_id_in_use, id);
  m.stop();
  fs::remove_all(dir);
}

TEST(CalibrationManager, BadLimitsAreRefused) {
  CalibrationLimits l = test_limits(temp_dir("limits"));
  l.holdout_every = 1;
  EXPECT_THROW(CalibrationManager(l, test_conditions(), nominal_model(), "x", nullptr, nullptr),
               InputError);
  l = test_limits(temp_dir("limits"));
  l.calibration_dir.clear();
  EXPECT_THROW(CalibrationManager(l, test_conditions(), nominal_model(), "x", nullptr, nullptr),
               InputError);
  EXPECT_THROW(CalibrationManager(test_limits(temp_dir("limits")), test_conditions(), nullptr, "x",
                                  nullptr, nullptr),
               InputError);
}

// --- Issue 13: the remote calibration against a hostile or careless requester -------------

// The seed site moved north by `dlat_deg`.
astro::Site site_moved_deg(double dlat_deg) {
  astro::Site s = seed_site();
  s.latitude_rad += deg_to_rad(dlat_deg);
  return s;
}

TEST(CalibrationManager, RatchetOfLeadingSiteOverridesIsCappedByTheCommissionedInstallation) {
  // The installation is commissioned as the true one. Two leading requests with the site
  // moved 0.5 deg, then 1.0 deg north: each moves the installation by ~1800" from the model
  // in use. Against a cap of 2500" on the total change from the commissioned installation the
  // first is applied (1800") and the second rejected (3600"), however many steps it took.
  const fs::path dir = temp_dir("ratchet");
  CalibrationLimits limits = test_limits(dir);
  limits.accept_max_installation_change_arcsec = 2500.0;
  auto commissioned = std::make_shared<const calib::SensorModel>(seed_sensor().true_model());
  limits.commissioned = commissioned;
  limits.commissioned_id = "cal-commissioned";
  StatusLog log;
  std::shared_ptr<const calib::SensorModel> applied = commissioned;
  CalibrationManager m(
      limits, test_conditions(), commissioned, "cal-commissioned",
      [&](const CalibrationStatusUpdate& u) { log.add(u); },
      [&](std::shared_ptr<const calib::SensorModel> model, const std::string&) {
        applied = std::move(model);
      });
  const auto run = [&](const std::string& id, double dlat_deg) {
    auto r = leading_request(id);
    r.requester = "hostile";
    r.site = site_moved_deg(dlat_deg);
    EXPECT_TRUE(m.submit(r));
    for (const SimFrame& f : frames()) m.on_frame(f.solution, f.info);
    const auto final = log.wait_final(id, 60s);
    EXPECT_TRUE(final.has_value());
    return final.value_or(CalibrationStatusUpdate{});
  };
  const auto tilt_from_commissioned_arcsec = [&] {
    const calib::InstallationAngles a = calib::installation_difference(*applied, *commissioned);
    return rad_to_arcsec(std::hypot(a.tilt_x_rad, a.tilt_y_rad));
  };
  const CalibrationStatusUpdate first = run("ratchet-1", 0.5);
  std::printf("first: %s (%s); installation %.0f\" from the commissioned one\n",
              to_string(first.state), first.reason.c_str(), tilt_from_commissioned_arcsec());
  EXPECT_EQ(first.state, CalibrationState::kApplied) << first.reason;
  EXPECT_EQ(first.requester, "hostile");
  EXPECT_EQ(first.overrides, "site");
  // 0.5 deg = 1800" of tilt, to the fit's noise (well under 1%).
  EXPECT_NEAR(tilt_from_commissioned_arcsec(), 1800.0, 20.0);
  const CalibrationStatusUpdate second = run("ratchet-2", 1.0);
  std::printf("second: %s (%s); installation %.0f\" from the commissioned one\n",
              to_string(second.state), second.reason.c_str(), tilt_from_commissioned_arcsec());
  EXPECT_EQ(second.state, CalibrationState::kRejected);
  EXPECT_NE(second.reason.find("commissioned cal-commissioned"), std::string::npos)
      << second.reason;
  EXPECT_EQ(second.overrides, "site");
  EXPECT_EQ(second.calibration_id_in_use, first.calibration_id_new);
  EXPECT_LE(tilt_from_commissioned_arcsec(), limits.accept_max_installation_change_arcsec);
  // The applied record states who asked, what was overridden and the distance from the
  // commissioned installation.
  const calib::CalibrationRecord record =
      calib::read_calibration_file(dir / (first.calibration_id_new + ".json"));
  EXPECT_EQ(record.provenance.at("requester"), "hostile");
  EXPECT_NEAR(record.provenance.at("overrides").at("site").at("latitude_deg").get<double>(),
              rad_to_deg(site_moved_deg(0.5).latitude_rad), 1e-9);
  EXPECT_EQ(record.provenance.at("commissioned_calibration_id"), "cal-commissioned");
  EXPECT_NEAR(record.provenance.at("installation_vs_commissioned_arcsec").at("tilt").get<double>(),
              1800.0, 20.0);
  m.stop();
  fs::remove_all(dir);
}

TEST(CalibrationManager, LeadingOverridesAreRefusedUnlessConfigured) {
  const fs::path dir = temp_dir("nooverride");
  CalibrationLimits limits = test_limits(dir);
  limits.allow_request_overrides = false;  // the configuration's default
  StatusLog log;
  CalibrationManager m(
      limits, test_conditions(), nominal_model(), "cal-initial",
      [&](const CalibrationStatusUpdate& u) { log.add(u); }, nullptr);
  auto site = leading_request("ov-site");
  site.site = site_moved_deg(0.5);
  auto dut1 = leading_request("ov-dut1");
  dut1.dut1_s = 0.3;
  auto weather = leading_request("ov-weather");
  weather.weather = kWeather;
  for (const auto& [r, what] :
       {std::pair{site, "site"}, std::pair{dut1, "dut1"}, std::pair{weather, "weather"}}) {
    EXPECT_FALSE(m.submit(r)) << r.request_id;
    const auto u = log.wait_final(r.request_id, 2s);
    ASSERT_TRUE(u.has_value());
    EXPECT_EQ(u->state, CalibrationState::kRejected);
    EXPECT_NE(u->reason.find("override refused"), std::string::npos) << u->reason;
    EXPECT_NE(u->reason.find("allow_request_overrides"), std::string::npos) << u->reason;
    EXPECT_EQ(u->overrides, what);
  }
  // Optical mode does not depend on the site: its overrides stay allowed.
  auto optical = leading_request("ov-optical");
  optical.mode = calib::CalibrationMode::kOptical;
  optical.dut1_s = 0.3;
  EXPECT_TRUE(m.submit(optical));
  m.stop();
  fs::remove_all(dir);
}

TEST(CalibrationManager, RejectedRequestsOfOneRequesterDoNotLockOutAnother) {
  const fs::path dir = temp_dir("floodby");
  CalibrationLimits limits = test_limits(dir);
  limits.max_requests_per_minute = 5;
  StatusLog log;
  CalibrationManager m(
      limits, test_conditions(), nominal_model(), "cal-initial",
      [&](const CalibrationStatusUpdate& u) { log.add(u); }, nullptr);
  for (int i = 0; i < 100; ++i) {
    auto r = leading_request("hostile-" + std::to_string(i), 1);  // below min_frames
    r.requester = "hostile";
    EXPECT_FALSE(m.submit(r));
  }
  const auto last_hostile = log.wait_final("hostile-99", 2s);
  ASSERT_TRUE(last_hostile.has_value());
  EXPECT_NE(last_hostile->reason.find("flood"), std::string::npos) << last_hostile->reason;
  EXPECT_NE(last_hostile->reason.find("hostile"), std::string::npos) << last_hostile->reason;
  auto legit = leading_request("operator-1");
  legit.requester = "operator@bridge";
  if (!m.submit(legit)) {
    const auto u = log.wait_final("operator-1", 2s);
    ADD_FAILURE() << "the operator's request was rejected: " << (u ? u->reason : "no status");
  }
  m.stop();
  fs::remove_all(dir);
}

TEST(CalibrationManager, CancelEndsACollectionAndFreesTheManager) {
  Harness h("cancel");
  ASSERT_TRUE(h.manager.submit(leading_request("long-1", 200)));
  h.feed(3);
  EXPECT_FALSE(h.manager.cancel("other-id", "operator"));  // not the running one
  const auto not_running = h.log.wait_final("other-id", 2s);
  ASSERT_TRUE(not_running.has_value());
  EXPECT_EQ(not_running->state, CalibrationState::kRejected);
  EXPECT_NE(not_running->reason.find("cancel: request 'other-id' is not running"),
            std::string::npos)
      << not_running->reason;
  EXPECT_TRUE(h.manager.busy());  // undisturbed
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(h.manager.cancel("long-1", "operator"));
  const auto final = h.log.wait_final("long-1", 2s);
  ASSERT_TRUE(final.has_value());
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 500ms);
  EXPECT_EQ(final->state, CalibrationState::kFailed);
  EXPECT_EQ(final->reason, "cancelled by 'operator' while collecting");
  EXPECT_EQ(final->frames_collected, 3u);
  EXPECT_FALSE(h.manager.busy());
  EXPECT_TRUE(h.manager.submit(leading_request("after-cancel")));
  EXPECT_EQ(h.apply_calls, 0);
}

TEST(CalibrationManager, CancelDuringTheFitStopsIt) {
  // 192 frames (the 24 simulated ones, 8 times): a fit of about a second on this machine.
  Harness h("cancelfit");
  ASSERT_TRUE(h.manager.submit(leading_request("fit-1", 192)));
  for (int k = 0; k < 8; ++k) h.feed(kFrames);
  // Wait for the fit to start, then cancel.
  const auto collecting = [&] {
    const auto seen = h.log.of("fit-1");
    return seen.empty() || seen.back().state == CalibrationState::kCollecting;
  };
  for (int i = 0; i < 2000 && collecting(); ++i) std::this_thread::sleep_for(1ms);
  ASSERT_TRUE(h.manager.cancel("fit-1", "operator"));
  const auto final = h.log.wait_final("fit-1", 20s);
  ASSERT_TRUE(final.has_value());
  EXPECT_EQ(final->state, CalibrationState::kFailed);
  EXPECT_EQ(final->reason.rfind("cancelled by 'operator'", 0), 0u) << final->reason;
  EXPECT_EQ(h.apply_calls, 0);
  EXPECT_TRUE(h.manager.submit(leading_request("after-cancel")));
}

TEST(CalibrationManager, CollectionIsBoundedByMaxCollection) {
  const fs::path dir = temp_dir("maxcollect");
  CalibrationLimits limits = test_limits(dir);
  limits.max_collection_s = 0.3;  // wall clock
  StatusLog log;
  CalibrationManager m(
      limits, test_conditions(), nominal_model(), "cal-initial",
      [&](const CalibrationStatusUpdate& u) { log.add(u); }, nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(m.submit(leading_request("slow", 200)));
  for (std::size_t k = 0; k < 3; ++k) m.on_frame(frames()[k].solution, frames()[k].info);
  const auto final = log.wait_final("slow", 5s);
  const double waited_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(final.has_value());
  EXPECT_EQ(final->state, CalibrationState::kFailed);
  EXPECT_NE(final->reason.find("max_collection_s"), std::string::npos) << final->reason;
  // The bound, plus the worker's wake-up (tens of ms even under sanitizers).
  EXPECT_GE(waited_s, 0.3);
  EXPECT_LT(waited_s, 1.3);
  EXPECT_FALSE(m.busy());
  m.stop();
  fs::remove_all(dir);
}

TEST(CalibrationManager, RequesterAndRequestIdMustBePrintableAndBounded) {
  Harness h("identity");
  auto injected = leading_request("inj-1");
  injected.requester = "ops\n[error] FAKE: attitude invalid, call bridge";
  auto bad_id = leading_request("id with space");
  auto long_id = leading_request(std::string(41, 'a'));
  auto control = leading_request("ctl-1");
  control.requester = std::string("ops\x1b[31m");
  auto empty_requester = leading_request("anon-1");
  empty_requester.requester = "";
  for (const auto& r : {injected, bad_id, long_id, control, empty_requester}) {
    EXPECT_FALSE(h.manager.submit(r)) << r.request_id;
    const auto u = h.log.wait_final(r.request_id, 2s);
    ASSERT_TRUE(u.has_value()) << r.request_id;
    EXPECT_EQ(u->state, CalibrationState::kRejected);
    EXPECT_TRUE(u->reason.find("requester") != std::string::npos ||
                u->reason.find("request_id") != std::string::npos)
        << u->reason;
    // The reason quotes the value escaped: one printable line.
    for (char c : u->reason) EXPECT_TRUE(c >= ' ' && c <= '~') << u->reason;
  }
  EXPECT_NE(h.log.of("inj-1").back().reason.find("ops\\n[error] FAKE"), std::string::npos);
  EXPECT_FALSE(h.manager.busy());
  EXPECT_TRUE(h.manager.submit(leading_request("ok_id-1.2:3")));  // the allowed characters
}

TEST(CalibrationManager, EscapeForLogKeepsForeignTextOnOneLine) {
  EXPECT_EQ(escape_for_log("plain text ~!"), "plain text ~!");
  EXPECT_EQ(escape_for_log("a\nb\r\tc\\d"), "a\\nb\\r\\tc\\\\d");
  EXPECT_EQ(escape_for_log(std::string("\x1b[0m\x7f\xff", 6)), "\\x1B[0m\\x7F\\xFF");
  EXPECT_EQ(escape_for_log(std::string("x\0y", 3)), "x\\x00y");
  EXPECT_EQ(escape_for_log("abcdef", 3), "abc...");
}

}  // namespace
}  // namespace startrack::daemon

namespace startrack::daemon {
namespace {

// Rollback (issue 14): a request naming a stored calibration is refused by name unless the
// file exists, reads back with its content id and is not in use; a stored model that is
// worse than the one in use on the fresh frames fails the same acceptance as a refit; a good
// one is applied through the same path (current.json, the apply callback).
TEST(CalibrationManager, RollbackIsValidatedAndAppliedThroughTheApplyPath) {
  const fs::path dir = temp_dir("rollback");
  std::string good_id;
  {
    // A refit of the nominal model: the good calibration, stored and current.
    StatusLog log;
    CalibrationManager m(
        test_limits(dir), test_conditions(), nominal_model(), "cal-initial",
        [&](const CalibrationStatusUpdate& u) { log.add(u); }, nullptr);
    ASSERT_TRUE(m.submit(leading_request("fit", 12)));
    for (std::size_t k = 0; k < 12; ++k) m.on_frame(frames()[k].solution, frames()[k].info);
    const auto final = log.wait_final("fit");
    ASSERT_TRUE(final.has_value());
    ASSERT_EQ(final->state, CalibrationState::kApplied) << final->reason;
    good_id = final->calibration_id_new;
  }
  // The nominal model stored too (as a calibration that was once in use).
  calib::CalibrationRecord nominal;
  nominal.created_utc = "2026-01-01T00:00:00.000Z";
  nominal.software_version = "test";
  nominal.mode = "leading";
  nominal.model = *nominal_model();
  const int n = calib::num_params(nominal.model.type());
  nominal.param_free.assign(static_cast<std::size_t>(n), false);
  nominal.covariance = Eigen::MatrixXd::Zero(n, n);
  calib::finalize_record(nominal);
  store_calibration(nominal, dir);

  // A daemon restarted on the nominal model, with both kept.
  StatusLog log;
  std::string applied_id;
  CalibrationManager m(
      test_limits(dir), test_conditions(), nominal_model(), nominal.id,
      [&](const CalibrationStatusUpdate& u) { log.add(u); },
      [&](std::shared_ptr<const calib::SensorModel>, const std::string& id) { applied_id = id; });
  const auto rollback = [](const std::string& request_id, const std::string& to) {
    CalibrationRequestSpec r = leading_request(request_id, 12);
    r.model = "";  // ignored for a rollback
    r.rollback_id = to;
    return r;
  };
  const auto refused = [&](const CalibrationRequestSpec& r, const std::string& part) {
    EXPECT_FALSE(m.submit(r));
    const auto u = log.wait_final(r.request_id, 2s);
    ASSERT_TRUE(u.has_value());
    EXPECT_EQ(u->state, CalibrationState::kRejected);
    EXPECT_NE(u->reason.find(part), std::string::npos) << u->reason;
  };
  refused(rollback("unknown", "cal-0000000000000000"),
          "rollback: no calibration 'cal-0000000000000000' in " + dir.string());
  refused(rollback("path", "../../etc/passwd"), "is not a calibration id");
  refused(rollback("in-use", nominal.id), "already in use");
  // A copy of the good file edited by hand under another id's name: its content id no
  // longer matches and it is refused, naming the id.
  {
    nlohmann::json doc = nlohmann::json::parse(std::ifstream(dir / (good_id + ".json")));
    doc["software_version"] = "edited";
    std::ofstream(dir / "cal-00000000000000ff.json") << doc.dump();
  }
  refused(rollback("edited", "cal-00000000000000ff"),
          "rollback: calibration 'cal-00000000000000ff'");

  ASSERT_TRUE(m.submit(rollback("back", good_id)));
  for (std::size_t k = 12; k < 24; ++k) m.on_frame(frames()[k].solution, frames()[k].info);
  const auto final = log.wait_final("back");
  ASSERT_TRUE(final.has_value());
  ASSERT_EQ(final->state, CalibrationState::kApplied) << final->reason;
  EXPECT_EQ(final->calibration_id_new, good_id);
  EXPECT_EQ(final->calibration_id_in_use, good_id);
  EXPECT_EQ(applied_id, good_id);
  EXPECT_EQ(m.calibration_id_in_use(), good_id);
  EXPECT_LT(final->rms_out_of_sample_rad, final->rms_before_rad);
  EXPECT_EQ(fs::read_symlink(dir / kCurrentCalibrationName).string(), good_id + ".json");
  bool fitted = false;
  for (const auto& u : log.of("back")) fitted = fitted || u.state == CalibrationState::kFitting;
  EXPECT_FALSE(fitted) << "a rollback does not fit";

  // And back to the nominal one: worse on the fresh frames, refused by the acceptance.
  ASSERT_TRUE(m.submit(rollback("worse", nominal.id)));
  for (std::size_t k = 0; k < 12; ++k) m.on_frame(frames()[k].solution, frames()[k].info);
  const auto worse = log.wait_final("worse");
  ASSERT_TRUE(worse.has_value());
  EXPECT_EQ(worse->state, CalibrationState::kRejected);
  EXPECT_NE(worse->reason.find("rollback validation: held-out RMS"), std::string::npos)
      << worse->reason;
  EXPECT_EQ(m.calibration_id_in_use(), good_id);
  EXPECT_EQ(fs::read_symlink(dir / kCurrentCalibrationName).string(), good_id + ".json");
  m.stop();
  fs::remove_all(dir);
}

// ---- CalibrationRouter: one head of several (daemon/calibration/calibration_router.hpp) ----

// Two heads "a" and "b", each with its own directory, model slot and apply counter; every
// status the router publishes in one log.
struct TwoHeads {
  explicit TwoHeads(const std::string& name) : root(temp_dir(name)) {
    std::vector<CalibrationRouter::Head> heads;
    for (int i = 0; i < 2; ++i) {
      CalibrationRouter::Head h;
      h.id = kIds[i];
      h.limits = test_limits(root / kIds[i]);
      h.conditions = test_conditions();
      h.model_in_use = nominal_model();
      h.calibration_id_in_use = std::string("cal-initial-") + kIds[i];
      h.on_apply = [this, i](std::shared_ptr<const calib::SensorModel> m, const std::string& id) {
        std::lock_guard lock(apply_mutex);
        applied_model[i] = std::move(m);
        applied_id[i] = id;
        ++apply_calls[i];
      };
      heads.push_back(std::move(h));
    }
    router = std::make_unique<CalibrationRouter>(
        std::move(heads), [this](const CalibrationStatusUpdate& u) { log.add(u); });
  }
  ~TwoHeads() {
    router->stop();
    fs::remove_all(root);
  }
  static constexpr const char* kIds[2] = {"a", "b"};
  fs::path root;
  StatusLog log;
  std::mutex apply_mutex;
  std::shared_ptr<const calib::SensorModel> applied_model[2];
  std::string applied_id[2];
  int apply_calls[2] = {0, 0};
  std::unique_ptr<CalibrationRouter> router;
};

TEST(CalibrationRouter, UnknownHeadIsRefusedByNameWithTheConfiguredIds) {
  TwoHeads h("router_unknown");
  CalibrationRequestSpec r = leading_request("who");
  r.head = "side";
  EXPECT_FALSE(h.router->submit(r));
  const auto u = h.log.wait_final("who", 2s);
  ASSERT_TRUE(u.has_value());
  EXPECT_EQ(u->state, CalibrationState::kRejected);
  EXPECT_EQ(u->reason, "head 'side' is not configured (heads: 'a', 'b')");
  EXPECT_EQ(u->head, "side");
  EXPECT_FALSE(h.router->manager(0).busy());
  EXPECT_FALSE(h.router->manager(1).busy());
  // A name that is not printable is escaped in the reason, never copied raw.
  r.request_id = "who2";
  r.head = "x\ny";
  EXPECT_FALSE(h.router->submit(r));
  const auto v = h.log.wait_final("who2", 2s);
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(v->reason, "head 'x\\ny' is not configured (heads: 'a', 'b')");
}

TEST(CalibrationRouter, OneHeadOfSeveralCalibratesThatHeadAlone) {
  TwoHeads h("router_one");
  (void)frames();
  CalibrationRequestSpec r = leading_request("head-b");
  r.head = "b";
  ASSERT_TRUE(h.router->submit(r));
  EXPECT_TRUE(h.router->manager(1).busy());
  EXPECT_FALSE(h.router->manager(0).busy());
  // A request for the other head while b's runs: refused, naming the running one and b.
  CalibrationRequestSpec other = leading_request("head-a");
  other.head = "a";
  EXPECT_FALSE(h.router->submit(other));
  const auto busy = h.log.wait_final("head-a", 2s);
  ASSERT_TRUE(busy.has_value());
  EXPECT_EQ(busy->state, CalibrationState::kRejected);
  EXPECT_NE(busy->reason.find("busy with request 'head-b' from 'unit test' of head 'b'"),
            std::string::npos)
      << busy->reason;
  // Both heads' frames arrive (the same sky here); only b's manager collects.
  for (std::size_t k = 0; k < frames().size(); ++k) {
    h.router->on_frame(0, frames()[k].solution, frames()[k].info);
    h.router->on_frame(1, frames()[k].solution, frames()[k].info);
  }
  const auto final = h.log.wait_final("head-b");
  ASSERT_TRUE(final.has_value());
  ASSERT_EQ(final->state, CalibrationState::kApplied) << final->reason;
  // Every state of the request says it concerns head b.
  for (const auto& u : h.log.of("head-b")) EXPECT_EQ(u.head, "b");
  EXPECT_EQ(final->frames_collected, static_cast<std::uint32_t>(kFrames));
  // Held-out RMS at the noise floor (within 20 %, as the single-head test).
  EXPECT_LT(rad_to_arcsec(final->rms_out_of_sample_rad), 1.2 * floor_total_arcsec());
  {
    std::lock_guard lock(h.apply_mutex);
    EXPECT_EQ(h.apply_calls[0], 0);
    ASSERT_EQ(h.apply_calls[1], 1);
    EXPECT_EQ(h.applied_id[1], final->calibration_id_new);
    const auto error =
        calib::model_error_over_field(*h.applied_model[1], seed_sensor().true_model());
    EXPECT_LT(error.rms_arcsec, fit_tolerance_arcsec(final->stars_used));
  }
  // b's calibration is in b's directory and current there; a's directory has none, a's model
  // in use is unchanged.
  EXPECT_EQ(h.router->calibration_id_in_use("b"), final->calibration_id_new);
  EXPECT_EQ(h.router->calibration_id_in_use("a"), "cal-initial-a");
  EXPECT_TRUE(fs::exists(h.root / "b" / (final->calibration_id_new + ".json")));
  const auto current_b = CalibrationManager::load_current(h.root / "b");
  ASSERT_TRUE(current_b.has_value());
  EXPECT_EQ(current_b->id, final->calibration_id_new);
  EXPECT_FALSE(CalibrationManager::load_current(h.root / "a").has_value());
}

TEST(CalibrationRouter, TheSensorWithOneHeadIsThatHead) {
  const fs::path dir = temp_dir("router_single");
  StatusLog log;
  std::vector<CalibrationRouter::Head> heads(1);
  heads[0].limits = test_limits(dir);
  heads[0].conditions = test_conditions();
  heads[0].model_in_use = nominal_model();
  heads[0].calibration_id_in_use = "cal-initial";
  CalibrationRouter router(std::move(heads), [&](const CalibrationStatusUpdate& u) { log.add(u); });
  // head "": the one head, collecting.
  ASSERT_TRUE(router.submit(leading_request("sensor", 12)));
  EXPECT_TRUE(router.manager(0).busy());
  // Naming a head of a sensor without a `heads:` list is refused, saying so.
  CalibrationRequestSpec named = leading_request("named", 12);
  named.head = "main";
  EXPECT_FALSE(router.submit(named));
  const auto u = log.wait_final("named", 2s);
  ASSERT_TRUE(u.has_value());
  EXPECT_NE(u->reason.find("head 'main': this sensor has one head and no `heads:` list"),
            std::string::npos)
      << u->reason;
  EXPECT_TRUE(router.cancel("sensor", "unit test"));
  const auto cancelled = log.wait_final("sensor", 5s);
  ASSERT_TRUE(cancelled.has_value());
  EXPECT_EQ(cancelled->state, CalibrationState::kFailed);
  router.stop();
  fs::remove_all(dir);
}

// ---- The set of heads (daemon/calibration/head_set_manager.hpp) ----

TEST(HeadSetManager, EpochsArePairedByTime) {
  // Head 0 at 2 Hz; head 1 at its own times: 0.02 s late, 0.01 s early, a frame 0.3 s off
  // (no partner within 0.1 s: head 0's frame at 1.0 s is left out), an extra frame.
  const std::vector<std::vector<double>> times = {{0.0, 0.5, 1.0, 1.5},
                                                  {0.02, 0.49, 1.3, 1.52, 2.0}};
  const auto epochs = pair_epochs(times, 0.1);
  const std::vector<std::vector<std::size_t>> expected = {{0, 0}, {1, 1}, {3, 3}};
  EXPECT_EQ(epochs, expected);
  // The nearest partner within the tolerance, each used once: 0.5 takes 0.51 (not 0.45),
  // and 0.52 then has none left after it.
  EXPECT_EQ(pair_epochs({{0.5, 0.52}, {0.45, 0.51}}, 0.1),
            (std::vector<std::vector<std::size_t>>{{0, 1}}));
  // Three heads: an epoch needs every head.
  EXPECT_EQ(pair_epochs({{0.0, 1.0}, {0.0, 1.0}, {1.01}}, 0.05),
            (std::vector<std::vector<std::size_t>>{{1, 1, 0}}));
  // The tolerance: half the shortest frame period (median interval), a 2 Hz and a 4 Hz head.
  EXPECT_DOUBLE_EQ(epoch_tolerance_s({{0.0, 0.5, 1.0, 1.5}, {0.0, 0.25, 0.5, 0.75, 1.0}}, 9.0),
                   0.125);
  EXPECT_DOUBLE_EQ(epoch_tolerance_s({{0.0}, {0.0, 0.25}}, 9.0), 9.0);
}

// Two heads "a" and "b" with the set: the router with Set, its apply callback counting.
struct TwoHeadSet {
  explicit TwoHeadSet(const std::string& name,
                      std::shared_ptr<const calib::SensorModel> commissioned_b = nullptr)
      : root(temp_dir(name)) {
    std::vector<CalibrationRouter::Head> heads;
    for (int i = 0; i < 2; ++i) {
      CalibrationRouter::Head h;
      h.id = kIds[i];
      h.limits = test_limits(root / kIds[i]);
      h.limits.commissioned = i == 1 && commissioned_b ? commissioned_b : nominal_model();
      h.limits.commissioned_id = std::string("configured-") + kIds[i];
      h.conditions = test_conditions();
      h.model_in_use = nominal_model();
      h.calibration_id_in_use = std::string("cal-initial-") + kIds[i];
      h.on_apply = [this, i](std::shared_ptr<const calib::SensorModel>, const std::string&) {
        std::lock_guard lock(apply_mutex);
        ++head_apply_calls[i];
      };
      heads.push_back(std::move(h));
    }
    CalibrationRouter::Set set;
    set.dir = root / "set.d";
    set.on_apply = [this](const std::vector<std::shared_ptr<const calib::SensorModel>>& m,
                          const std::string& id) {
      std::lock_guard lock(apply_mutex);
      set_models = m;
      set_id = id;
      ++set_apply_calls;
    };
    router = std::make_unique<CalibrationRouter>(
        std::move(heads), [this](const CalibrationStatusUpdate& u) { log.add(u); }, std::move(set));
  }
  ~TwoHeadSet() {
    router->stop();
    fs::remove_all(root);
  }
  // Both heads see the frames at the same times (one zenith field: two heads of one
  // nominal mounting, the degenerate set that is enough for the daemon's part).
  void feed() {
    for (std::size_t k = 0; k < frames().size(); ++k) {
      router->on_frame(0, frames()[k].solution, frames()[k].info);
      router->on_frame(1, frames()[k].solution, frames()[k].info);
    }
  }
  void feed(const std::vector<SimFrame>& sky) {
    for (const SimFrame& f : sky) {
      router->on_frame(0, f.solution, f.info);
      router->on_frame(1, f.solution, f.info);
    }
  }
  static constexpr const char* kIds[2] = {"a", "b"};
  fs::path root;
  StatusLog log;
  std::mutex apply_mutex;
  int head_apply_calls[2] = {0, 0};
  std::vector<std::shared_ptr<const calib::SensorModel>> set_models;
  std::string set_id;
  int set_apply_calls = 0;
  std::unique_ptr<CalibrationRouter> router;
};

TEST(HeadSetManager, TheSetAppliesEveryHeadAsOneUnit) {
  TwoHeadSet h("set_applies");
  (void)frames();
  ASSERT_TRUE(h.router->submit(leading_request("set-1")));  // head "": the set
  ASSERT_NE(h.router->set_manager(), nullptr);
  EXPECT_TRUE(h.router->set_manager()->busy());
  // A head's request while the set runs: refused, naming the set's request.
  CalibrationRequestSpec one = leading_request("one");
  one.head = "a";
  EXPECT_FALSE(h.router->submit(one));
  const auto busy = h.log.wait_final("one", 2s);
  ASSERT_TRUE(busy.has_value());
  EXPECT_NE(busy->reason.find("busy with request 'set-1'"), std::string::npos) << busy->reason;
  h.feed();
  const auto final = h.log.wait_final("set-1", 60s);
  ASSERT_TRUE(final.has_value());
  ASSERT_EQ(final->state, CalibrationState::kApplied) << final->reason;
  EXPECT_EQ(final->head, "");
  EXPECT_EQ(final->frames_collected, static_cast<std::uint32_t>(kFrames));  // epochs
  // The worst head's held-out RMS: at the noise floor within 30 % (the set holds the
  // principal point: its 3.8 px offset is carried by the installation to first order).
  EXPECT_LT(rad_to_arcsec(final->rms_out_of_sample_rad), 1.3 * floor_total_arcsec());
  EXPECT_LT(final->rms_out_of_sample_rad, final->rms_before_rad);
  {
    std::lock_guard lock(h.apply_mutex);
    EXPECT_EQ(h.set_apply_calls, 1);
    EXPECT_EQ(h.head_apply_calls[0], 0);  // not through a head's own path
    EXPECT_EQ(h.head_apply_calls[1], 0);
    ASSERT_EQ(h.set_models.size(), 2u);
    EXPECT_EQ(h.set_id, final->calibration_id_new);
    // Each head's model against the truth over the field, within the bound of a fit of 9
    // free parameters (as the single-head test).
    for (const auto& m : h.set_models) {
      const auto error = calib::model_error_over_field(*m, seed_sensor().true_model());
      EXPECT_LT(error.rms_arcsec, 2.0 * fit_tolerance_arcsec(final->stars_used / 2))
          << error.rms_arcsec;
    }
  }
  // Both heads' calibration in use changed together, to the set's id; the set record is
  // current in the set's directory and reads back whole.
  EXPECT_EQ(h.router->calibration_id_in_use("a"), final->calibration_id_new);
  EXPECT_EQ(h.router->calibration_id_in_use("b"), final->calibration_id_new);
  EXPECT_EQ(h.router->calibration_id_in_use(""), final->calibration_id_new);
  const auto set = load_current_head_set(h.root / "set.d");
  ASSERT_TRUE(set.has_value());
  EXPECT_EQ(set->id, final->calibration_id_new);
  EXPECT_EQ(set->heads.size(), 2u);
}

TEST(HeadSetManager, ASetWithOneHeadRefusedAppliesNothing) {
  // Head b was commissioned 0.01 rad (2063") turned about its boresight: the set's b,
  // fitted to the truth, is off it by more than the 600" installation bound.
  const auto nominal = nominal_model();
  std::vector<double> p(nominal->params().begin(), nominal->params().end());
  p[11] = 0.01;
  auto turned = std::make_shared<const calib::SensorModel>(calib::SensorModelType::kPhysical,
                                                           nominal->geometry(), p);
  TwoHeadSet h("set_refused", turned);
  (void)frames();
  ASSERT_TRUE(h.router->submit(leading_request("set-2")));
  h.feed();
  const auto final = h.log.wait_final("set-2", 60s);
  ASSERT_TRUE(final.has_value());
  ASSERT_EQ(final->state, CalibrationState::kRejected) << final->reason;
  EXPECT_NE(final->reason.find("head 'b': installation off the commissioned configured-b"),
            std::string::npos)
      << final->reason;
  EXPECT_EQ(final->reason.find("head 'a'"), std::string::npos) << final->reason;
  std::lock_guard lock(h.apply_mutex);
  EXPECT_EQ(h.set_apply_calls, 0);
  EXPECT_EQ(h.head_apply_calls[0] + h.head_apply_calls[1], 0);
  EXPECT_EQ(h.router->calibration_id_in_use("a"), "cal-initial-a");
  EXPECT_EQ(h.router->calibration_id_in_use("b"), "cal-initial-b");
  EXPECT_FALSE(fs::exists(h.root / "set.d" / kCurrentCalibrationName));
}

// A dry run writes its set record and applies nothing; a rollback to it (head "") validates
// every head's stored model on fresh epochs and restores both heads together, through the
// one apply path (set.d/current.json, one apply call, every head's manager adopts it).
TEST(HeadSetManager, RollbackOfASetRecordRestoresEveryHeadTogether) {
  TwoHeadSet h("set_rollback");
  (void)frames();
  CalibrationRequestSpec dry = leading_request("set-dry");
  dry.dry_run = true;
  ASSERT_TRUE(h.router->submit(dry));
  h.feed();
  const auto done = h.log.wait_final("set-dry", 60s);
  ASSERT_TRUE(done.has_value());
  ASSERT_EQ(done->state, CalibrationState::kDryRunDone) << done->reason;
  const std::string id = done->calibration_id_new;
  EXPECT_TRUE(fs::exists(h.root / "set.d" / (id + ".json")));
  EXPECT_FALSE(fs::exists(h.root / "set.d" / kCurrentCalibrationName));
  {
    std::lock_guard lock(h.apply_mutex);
    EXPECT_EQ(h.set_apply_calls, 0);
  }
  EXPECT_EQ(h.router->calibration_id_in_use("a"), "cal-initial-a");

  // Refused by name: a set id the sensor does not keep.
  CalibrationRequestSpec unknown = leading_request("back-unknown", 12);
  unknown.model = "";
  unknown.rollback_id = "cal-0000000000000000";
  EXPECT_FALSE(h.router->submit(unknown));
  const auto refused = h.log.wait_final("back-unknown", 2s);
  ASSERT_TRUE(refused.has_value());
  EXPECT_NE(refused->reason.find("rollback: no set calibration 'cal-0000000000000000'"),
            std::string::npos)
      << refused->reason;

  CalibrationRequestSpec back = leading_request("back", 12);
  back.model = "";
  back.rollback_id = id;
  ASSERT_TRUE(h.router->submit(back));
  h.feed();
  const auto final = h.log.wait_final("back", 60s);
  ASSERT_TRUE(final.has_value());
  ASSERT_EQ(final->state, CalibrationState::kApplied) << final->reason;
  EXPECT_EQ(final->calibration_id_new, id);
  EXPECT_LT(final->rms_out_of_sample_rad, final->rms_before_rad);
  std::lock_guard lock(h.apply_mutex);
  EXPECT_EQ(h.set_apply_calls, 1);
  EXPECT_EQ(h.set_models.size(), 2u);
  EXPECT_EQ(h.set_id, id);
  EXPECT_EQ(h.router->calibration_id_in_use("a"), id);
  EXPECT_EQ(h.router->calibration_id_in_use("b"), id);
  EXPECT_EQ(fs::read_symlink(h.root / "set.d" / kCurrentCalibrationName).string(), id + ".json");
}

// Optical mode (apparent references, one shared attitude per epoch, head a's installation the
// gauge): the set applies; both heads see the same sky at the same instants here, so the
// fitted relative alignment is the identity within the noise, and each head's held-out RMS is
// at the floor (20 %, as the single head's optical test).
TEST(HeadSetManager, OpticalSetRequestFitsRandomPointings) {
  const std::vector<SimFrame> sky = make_frames(24, 9, 60.0, true);
  TwoHeadSet h("set_optical");
  CalibrationRequestSpec r = leading_request("set-opt", 24);
  r.mode = calib::CalibrationMode::kOptical;
  ASSERT_TRUE(h.router->submit(r));
  h.feed(sky);
  const auto final = h.log.wait_final("set-opt", 60s);
  ASSERT_TRUE(final.has_value());
  ASSERT_EQ(final->state, CalibrationState::kApplied) << final->reason;
  EXPECT_LT(rad_to_arcsec(final->rms_out_of_sample_rad), 1.2 * floor_total_arcsec());
  std::lock_guard lock(h.apply_mutex);
  ASSERT_EQ(h.set_models.size(), 2u);
  // The two heads' applied models (one nominal mounting): the same directions over the field
  // within the fit's bound (9 lens parameters and 3 per fitted epoch, as the single head's).
  const auto diff = calib::model_error_over_field(*h.set_models[0], *h.set_models[1]);
  EXPECT_LT(diff.rms_arcsec, 2.0 * fit_tolerance_arcsec(final->stars_used / 2, 9 + 3 * 18))
      << diff.rms_arcsec;
}

}  // namespace
}  // namespace startrack::daemon
