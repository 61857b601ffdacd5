// ident_report: accuracy and speed of lost-in-space identification, tracking and attitude
// (issue 4's "must show" report), in two modes:
//
//   --frames-from stars (default): star LISTS generated directly from the catalog (pinhole
//     projection of the true attitude, Gaussian centroid noise, magnitude noise, 10 % missing
//     stars, 2 false stars). Pixel rendering and extraction (core/sim, core/image) are
//     bypassed, so this measures identification and attitude alone.
//   --frames-from render: every frame is RENDERED by the simulator (core/sim compute_scene +
//     render_scene with the sensor file config/sensors/<sensor>.yaml: PSF, photon, read and
//     dark noise, sky background, the sensor's fixed hot pixels; 10 % of the catalog stars
//     dropped before rendering, 2 false stars rendered as point sources through the PSF at
//     random positions, V in [limit - 4, limit - 0.5]) and solved by core/solve's FrameSolver
//     (extraction, point-source selection, identification, attitude: the path of
//     `startrack solve --calibration`) with the simulator's TRUE sensor model (a perfect
//     calibration), against the simulator's truth attitude (base_from_icrs). The covariance
//     is FrameSolver's: the median extractor centroid error of the matched stars times the
//     a-posteriori variance factor (>= 1).
//
// usage: ident_report --catalog build/state/catalog.stcat [--frames 1000] [--config
// all|2|10|20|hard]
//                     [--db-dir DIR] [--seed N] [--centroid-sigma-px 0.2]
//                     [--frames-from stars|render] [--threads T] [--sensor-dir DIR]
//                     [--gain-known] [--pattern-stars N] [--first-frame F]
//                     [--min-snr S] [--no-shape-test] [--db-mag-limit V] [--config ...|hard]
//                     [--dump PREFIX]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Dense>

#include "adapters/sim_output/sensor_file.hpp"
#include "core/attitude/boresight.hpp"
#include "core/attitude/wahba.hpp"
#include "core/catalog/star_catalog.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/ident/catalog_input.hpp"
#include "core/ident/identifier.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/ident/star_list_simulation.hpp"
#include "core/image/extract.hpp"
#include "core/image/image.hpp"
#include "core/image/image_view.hpp"
#include "core/sim/sky_scene.hpp"
#include "core/solve/frame_solver.hpp"

using namespace startrack;

namespace {

struct Config {
  const char* name;
  int width, height;
  double fov_deg, mag_limit, db_fov_min_deg, db_fov_max_deg, ratio_tolerance;
  const char* sensor_file;  // config/sensors/ file of --frames-from render
  int false_stars;          // false point sources rendered per frame (--frames-from render)
  double missing_fraction;  // catalog stars left out of the rendering
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const std::size_t j = std::min(v.size() - 1, i + 1);
  return v[i] + (pos - static_cast<double>(i)) * (v[j] - v[i]);
}

// CPU time of the calling thread, ms (unaffected by other processes taking the cores).
double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

ident::PatternDatabase database_for(const Config& c, const catalog::StarCatalog& catalog,
                                    const std::filesystem::path& dir) {
  char name[128];
  std::snprintf(name, sizeof name, "bench_%.1f-%.1fdeg_V%.1f_t%.3f.stpdb", c.db_fov_min_deg,
                c.db_fov_max_deg, c.mag_limit, c.ratio_tolerance);
  const auto path = dir / name;
  if (std::filesystem::exists(path)) {
    try {
      return ident::PatternDatabase::open(path);
    } catch (const InputError& e) {
      std::printf("  (rebuilding: %s)\n", e.what());
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  ident::DatabaseBuildOptions o;
  o.fov_min_rad = deg_to_rad(c.db_fov_min_deg);
  o.fov_max_rad = deg_to_rad(c.db_fov_max_deg);
  o.mag_limit = c.mag_limit;
  o.ratio_tolerance = c.ratio_tolerance;
  const auto input = ident::database_input_from_catalog(catalog, c.mag_limit);
  const auto image = ident::build_pattern_database(input, o, catalog.source_checksum());
  ident::write_database_file(path, image);
  std::printf("  database built: %s, %.1f s\n", path.c_str(), ms_since(t0) / 1000.0);
  return ident::PatternDatabase::open(path);
}

void run(const Config& c, const catalog::StarCatalog& catalog, const std::filesystem::path& dir,
         int frames, unsigned seed, double centroid_sigma_px) {
  std::printf("\n== %s: %dx%d px, FOV %.1f deg, V <= %.1f; database FOV %.1f-%.1f deg ==\n", c.name,
              c.width, c.height, c.fov_deg, c.mag_limit, c.db_fov_min_deg, c.db_fov_max_deg);
  const auto db = database_for(c, catalog, dir);
  std::printf("  database: %u stars, %u patterns, %.1f MB\n", db.header().star_count,
              db.header().pattern_count, static_cast<double>(db.file_bytes()) / 1e6);
  ident::StarListSimOptions sim;
  sim.camera = ident::PinholeCamera::centred(
      c.width, c.height,
      ident::PinholeCamera::focal_for_fov(c.width, c.height, deg_to_rad(c.fov_deg)));
  sim.mag_limit = c.mag_limit;
  sim.centroid_sigma_px = centroid_sigma_px;
  sim.mag_sigma = 0.2;
  sim.missing_fraction = 0.1;
  sim.false_stars = 2;
  std::mt19937_64 rng(seed);
  int solved = 0, wrong = 0, tracked = 0, tracked_wrong = 0;
  std::vector<double> t_solve, t_track, cross_err, roll_err, cross_sigma, roll_sigma, stars_in;
  double chi_square = 0.0;
  int chi_count = 0;
  std::vector<double> candidates, patterns_tried, verifications;
  std::vector<std::string> failures;
  for (int f = 0; f < frames; ++f) {
    const Eigen::Matrix3d truth = ident::random_attitude(rng);
    const auto frame = ident::simulate_star_list(db, truth, sim, rng);
    stars_in.push_back(static_cast<double>(frame.stars.size()));
    const auto t0 = std::chrono::steady_clock::now();
    const auto id = ident::identify_lost_in_space(db, frame.stars, c.width, c.height);
    attitude::AttitudeSolution sol;
    if (id.solved)
      sol = ident::solve_identified_attitude(db, frame.stars, id, centroid_sigma_px, nullptr);
    t_solve.push_back(ms_since(t0));
    candidates.push_back(id.candidates_verified);
    verifications.push_back(id.full_verifications);
    patterns_tried.push_back(id.patterns_tried);
    if (!id.solved) {
      if (failures.size() < 5)
        failures.push_back(std::to_string(frame.stars.size()) + " stars: " + id.reason);
      continue;
    }
    ++solved;
    bool right = true;
    for (const auto& m : id.matches) {
      if (frame.truth[static_cast<std::size_t>(m.image_index)] !=
          static_cast<std::int64_t>(m.db_star))
        right = false;
    }
    const Eigen::Vector3d e = attitude::attitude_error_rad(sol.sensor_from_reference, truth);
    // A wrong identification either names a wrong star or gives an attitude off by far more
    // than its sigma (10 sigma on any axis).
    const Eigen::Vector3d z = e.cwiseQuotient(sol.covariance_rad2.diagonal().cwiseSqrt());
    if (!right || z.cwiseAbs().maxCoeff() > 10.0) {
      ++wrong;
      if (std::getenv("IDENT_DEBUG") != nullptr) {
        int bad = 0;
        for (const auto& m : id.matches) {
          const auto t = frame.truth[static_cast<std::size_t>(m.image_index)];
          if (t != static_cast<std::int64_t>(m.db_star)) {
            ++bad;
            const double sep = t < 0 ? -1.0
                                     : rad_to_arcsec(std::acos(
                                           std::min(1.0, db.star_unit(static_cast<std::uint32_t>(t))
                                                             .dot(db.star_unit(m.db_star)))));
            std::printf("    mismatch: image %d truth %lld db %u sep %.1f\" vmag %.2f\n",
                        m.image_index, static_cast<long long>(t), m.db_star, sep,
                        static_cast<double>(db.stars()[m.db_star].vmag));
          }
        }
        std::printf("   wrong frame: %zu matches, %d mismatched, max |z| %.1f, fmp %.3g\n",
                    id.matches.size(), bad, z.cwiseAbs().maxCoeff(), id.false_match_probability);
      }
      continue;
    }
    cross_err.push_back(rad_to_arcsec(std::fabs(e.x())));
    cross_err.push_back(rad_to_arcsec(std::fabs(e.y())));
    roll_err.push_back(rad_to_arcsec(std::fabs(e.z())));
    const auto s = attitude::attitude_sigma(sol.covariance_rad2);
    cross_sigma.push_back(rad_to_arcsec(s.cross_boresight_rad));
    roll_sigma.push_back(rad_to_arcsec(s.roll_rad));
    chi_square += e.dot(sol.covariance_rad2.inverse() * e);
    ++chi_count;

    // Tracking: the prior is this frame's truth rotated by 1 % of the field of view (10 px)
    // about a random axis
    // (a propagated previous attitude with an imperfect rate).
    std::normal_distribution<double> normal(0.0, 1.0);
    const Eigen::Vector3d axis =
        Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    const Eigen::Matrix3d prior =
        ident::propagate_attitude(truth, axis * deg_to_rad(0.01 * c.fov_deg), 1.0);
    const auto t1 = std::chrono::steady_clock::now();
    const auto tr = ident::track(db, frame.stars, sim.camera, prior);
    t_track.push_back(ms_since(t1));
    if (tr.solved) {
      ++tracked;
      for (const auto& m : tr.matches) {
        if (frame.truth[static_cast<std::size_t>(m.image_index)] !=
            static_cast<std::int64_t>(m.db_star)) {
          ++tracked_wrong;
          break;
        }
      }
    }
  }
  std::printf(
      "  frames %d (stars per frame: median %.0f, min %.0f), centroid noise %.2f px, 2 false, 10%% "
      "missing\n",
      frames, percentile(stars_in, 0.5), percentile(stars_in, 0.0), centroid_sigma_px);
  std::printf("  lost-in-space solved %d / %d = %.2f %%, wrong accepted %d\n", solved, frames,
              100.0 * solved / frames, wrong);
  std::printf(
      "  solve time (identification + attitude, one core): median %.3f ms, p99 %.3f ms, max %.3f "
      "ms\n",
      percentile(t_solve, 0.5), percentile(t_solve, 0.99), percentile(t_solve, 1.0));
  std::printf(
      "  attitude error, cross-boresight per axis: median %.3f\", p99 %.3f\"  (predicted sigma "
      "median %.3f\": expected median 0.674 sigma = %.3f\", p99 2.576 sigma = %.3f\")\n",
      percentile(cross_err, 0.5), percentile(cross_err, 0.99), percentile(cross_sigma, 0.5),
      0.674 * percentile(cross_sigma, 0.5), 2.576 * percentile(cross_sigma, 0.5));
  std::printf(
      "  attitude error, roll about boresight:      median %.3f\", p99 %.3f\"  (predicted sigma "
      "median %.3f\": expected median %.3f\", p99 %.3f\")\n",
      percentile(roll_err, 0.5), percentile(roll_err, 0.99), percentile(roll_sigma, 0.5),
      0.674 * percentile(roll_sigma, 0.5), 2.576 * percentile(roll_sigma, 0.5));
  std::printf(
      "  per frame: image patterns looked up median %.0f (p99 %.0f), candidates screened median "
      "%.0f (p99 %.0f), fully verified median %.0f (p99 %.0f)\n",
      percentile(patterns_tried, 0.5), percentile(patterns_tried, 0.99),
      percentile(candidates, 0.5), percentile(candidates, 0.99), percentile(verifications, 0.5),
      percentile(verifications, 0.99));
  const double dof = 3.0 * chi_count;
  const double z = (chi_square - dof) / std::sqrt(2.0 * dof);
  std::printf("  chi-square of errors against covariance: %.1f for %.0f dof (z = %.2f): %s\n",
              chi_square, dof, z, std::fabs(z) < 3.0 ? "PASS (|z| < 3)" : "FAIL");
  std::printf(
      "  tracking (prior 1 %% of the FOV off): %d / %d, wrong %d, time median %.3f ms, p99 %.3f "
      "ms\n",
      tracked, chi_count, tracked_wrong, percentile(t_track, 0.5), percentile(t_track, 0.99));
  for (const auto& s : failures) std::printf("  failure: %s\n", s.c_str());
}

// ---- --frames-from render ------------------------------------------------------------------

struct RenderedFrame {
  sim::SceneTruth truth;
  image::Image pixels;
  double t_render_ms = 0.0;
  std::string error;  // a rendering failure (reported by the consumer)
};

// Frame `index` of sensor `config_index`: a pointing uniform on the sphere with a uniform
// roll, 2 false stars, 10 % missing stars; its own seed, so frames do not depend on the order
// (or thread) they are rendered in.
RenderedFrame render_frame(const sim::SensorDescription& sensor, const sim::StarSource& stars,
                           std::uint64_t seed, int config_index, int index, int false_stars,
                           double missing_fraction) {
  RenderedFrame out;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                      static_cast<std::uint32_t>(config_index), static_cast<std::uint32_t>(index)};
    std::mt19937_64 rng(seq);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    sim::IcrsPointing pointing;
    pointing.sky.ra_rad = 2.0 * kPi * unit(rng);
    pointing.sky.dec_rad = std::asin(2.0 * unit(rng) - 1.0);
    pointing.sky.roll_rad = 2.0 * kPi * unit(rng);
    sim::SceneSpec spec;
    spec.pointing = pointing;
    spec.extras.false_stars = false_stars;
    spec.extras.missing_fraction = missing_fraction;
    spec.seed = rng();
    out.truth = sim::compute_scene(sensor, spec, stars);
    out.pixels = sim::render_scene(sensor, out.truth);
  } catch (const std::exception& e) {
    out.error = e.what();
  }
  out.t_render_ms = ms_since(t0);
  return out;
}

// Renders frames 0..count-1 on `threads` worker threads (at most 2 * threads frames ahead of
// the consumer) and hands them out in order. threads <= 0: rendered by the caller on take().
class FramePipeline {
 public:
  FramePipeline(const sim::SensorDescription& sensor, const sim::StarSource& stars,
                std::uint64_t seed, int config_index, int first, int count, int threads,
                int false_stars, double missing_fraction)
      : sensor_(sensor),
        stars_(stars),
        seed_(seed),
        config_index_(config_index),
        first_(first),
        count_(count),
        ahead_(2 * std::max(1, threads)),
        false_stars_(false_stars),
        missing_fraction_(missing_fraction) {
    for (int t = 0; t < threads; ++t) workers_.emplace_back([this] { work(); });
  }
  ~FramePipeline() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    changed_.notify_all();
    for (auto& w : workers_) w.join();
  }
  FramePipeline(const FramePipeline&) = delete;
  FramePipeline& operator=(const FramePipeline&) = delete;

  RenderedFrame take(int index) {
    if (workers_.empty())
      return render_frame(sensor_, stars_, seed_, config_index_, first_ + index, false_stars_,
                          missing_fraction_);
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return ready_.count(index) > 0; });
    RenderedFrame f = std::move(ready_[index]);
    ready_.erase(index);
    consumed_ = index + 1;
    changed_.notify_all();
    return f;
  }

 private:
  void work() {
    for (;;) {
      int index = 0;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        changed_.wait(lock, [&] { return stop_ || next_ - consumed_ < ahead_; });
        if (stop_ || next_ >= count_) return;
        index = next_++;
      }
      RenderedFrame f = render_frame(sensor_, stars_, seed_, config_index_, first_ + index,
                                     false_stars_, missing_fraction_);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        ready_[index] = std::move(f);
      }
      changed_.notify_all();
    }
  }

  const sim::SensorDescription& sensor_;
  const sim::StarSource& stars_;
  std::uint64_t seed_;
  int config_index_, first_, count_, ahead_;
  int false_stars_;
  double missing_fraction_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::map<int, RenderedFrame> ready_;
  int next_ = 0, consumed_ = 0;
  bool stop_ = false;
};

// Sum of e^T P^-1 e over frames -> z of the chi-square with 3 dof per frame.
struct ChiSquare {
  double sum = 0.0;
  int frames = 0;
  void add(const Eigen::Vector3d& e, const Eigen::Matrix3d& p) {
    sum += e.dot(p.inverse() * e);
    ++frames;
  }
  double dof() const { return 3.0 * frames; }
  double z() const { return frames > 0 ? (sum - dof()) / std::sqrt(2.0 * dof()) : std::nan(""); }
};

// Centroid errors of the matched stars against the truth, normalised by a stated sigma.
struct CentroidErrors {
  std::vector<double> error_px;    // per axis
  std::vector<double> normalised;  // per axis, by the extractor's own error
  std::vector<double> by_median;   // per axis, by the sigma the solver used (frame median)
  void add(double dx_px, double dy_px, double x_err_px, double y_err_px, double used_px) {
    error_px.push_back(dx_px);
    error_px.push_back(dy_px);
    if (x_err_px > 0.0 && y_err_px > 0.0) {
      normalised.push_back(dx_px / x_err_px);
      normalised.push_back(dy_px / y_err_px);
    }
    by_median.push_back(dx_px / used_px);
    by_median.push_back(dy_px / used_px);
  }
  static double rms(const std::vector<double>& v) {
    if (v.empty()) return std::nan("");
    double s = 0.0;
    for (double x : v) s += x * x;
    return std::sqrt(s / static_cast<double>(v.size()));
  }
  // A robust sigma (1.4826 x the median absolute value): tells outliers from a scale error.
  static double robust(const std::vector<double>& v) {
    std::vector<double> a;
    a.reserve(v.size());
    for (double x : v) a.push_back(std::fabs(x));
    return 1.4826 * percentile(a, 0.5);
  }
  void print(const char* label) const {
    if (error_px.empty()) return;
    std::printf(
        "    %-32s %6zu stars: error RMS %.3f px (robust %.3f); / extractor sigma: RMS %.2f "
        "(robust %.2f); / solver sigma: RMS %.2f (robust %.2f)\n",
        label, error_px.size() / 2, rms(error_px), robust(error_px), rms(normalised),
        robust(normalised), rms(by_median), robust(by_median));
  }
};

struct RenderOptions {
  int threads = 1;             // rendering threads
  bool gain_known = false;     // give the extractor the detector's gain
  int pattern_stars = 12;      // brightest image stars combined into LIS patterns (solve's default)
  int first_frame = 0;         // frames first_frame .. first_frame + frames - 1 (debugging)
  double min_snr = -1.0;       // --min-snr: the solver's point-source SNR cut (< 0 = default)
  double db_mag_limit = 0.0;   // --db-mag-limit: the database's V limit (0 = the config's)
  bool no_shape_test = false;  // --no-shape-test: solver min_psf_chi2 off (-1000)
  std::string dump;            // --dump PREFIX: PREFIX.frames.csv and PREFIX.stars.csv
};

void run_rendered(const Config& c, int config_index, const catalog::StarCatalog& catalog,
                  const std::filesystem::path& dir, const std::filesystem::path& sensor_file,
                  int frames, unsigned seed, const RenderOptions& ro) {
  const sim::SensorDescription sensor = sim_output::load_sensor_description(sensor_file);
  const calib::NominalGeometry geometry = sensor.nominal_geometry();
  std::printf(
      "\n== %s: sensor %s (%s): %dx%d px, FOV %.2f deg, V <= %.1f, PSF sigma %.2f px, "
      "exposure %.3f s; database FOV %.1f-%.1f deg ==\n",
      c.name, sensor.name.c_str(), sensor_file.c_str(), sensor.detector.width_px,
      sensor.detector.height_px,
      rad_to_deg(2.0 * std::atan(0.5 * sensor.detector.width_px / geometry.focal_length_px)),
      sensor.optics.magnitude_limit, sensor.detector.psf_sigma_px, sensor.exposure_s,
      c.db_fov_min_deg, c.db_fov_max_deg);
  const auto db = database_for(c, catalog, dir);
  std::printf("  database: %u stars, %u patterns, %.1f MB\n", db.header().star_count,
              db.header().pattern_count, static_cast<double>(db.file_bytes()) / 1e6);
  const sim::StarSource stars = [&catalog](const Eigen::Vector3d& centre, double radius_rad,
                                           double mag_limit) {
    std::vector<std::uint32_t> indices;
    catalog.cone(centre, radius_rad, mag_limit, indices);
    std::vector<sim::SkyStar> out;
    out.reserve(indices.size());
    for (const std::uint32_t i : indices) {
      const catalog::CatalogStar& s = catalog[i];
      out.push_back({s.id, static_cast<double>(s.vmag), catalog::to_astrometry(s)});
    }
    return out;
  };
  // The options of `startrack solve --calibration` with its defaults (tools/startrack).
  solve::SolverOptions options;
  options.identify.fov_tolerance = 0.1;
  // `startrack solve` does not know the gain: the fit then leaves the stars' photon noise out
  // of its weights and its errors. --gain-known gives the extractor the detector's gain.
  if (ro.gain_known) options.extract.gain_e_per_adu = sensor.detector.gain_e_per_adu;
  options.identify.pattern_image_stars = ro.pattern_stars;
  if (ro.min_snr >= 0.0) options.points.min_snr = ro.min_snr;
  if (ro.no_shape_test) options.points.min_psf_chi2 = -std::numeric_limits<double>::infinity();
  std::printf("  extractor gain: %s\n",
              ro.gain_known ? "the detector's (--gain-known)" : "unknown (as startrack solve)");
  if (ro.min_snr >= 0.0 || ro.no_shape_test) {
    std::printf("  NOT the defaults: min_snr %.1f, shape test %s\n", options.points.min_snr,
                ro.no_shape_test ? "off" : "on");
  }
  if (ro.pattern_stars != 12 || ro.first_frame != 0) {
    std::printf("  NOT the defaults: --pattern-stars %d, --first-frame %d\n", ro.pattern_stars,
                ro.first_frame);
  }
  options.tracking = true;  // used only when a previous solution is passed
  const solve::FrameSolver solver(db, options);
  image::ExtractOptions extract_options = options.extract;  // for the centroid diagnostics
  extract_options.bit_depth = sensor.detector.bit_depth;
  extract_options.max_stars = std::max(4 * options.points.max_stars, 300);

  int solved = 0, degraded = 0, wrong_frames = 0, gross = 0, tracked = 0, tracked_wrong = 0;
  int wrong_stars = 0, false_object_matches = 0, wrong_valid = 0;
  std::vector<double> t_render, t_extract, t_solve, t_track, cross_err, roll_err, cross_sigma,
      roll_sigma, stars_used, stars_rendered, matched_count, variance_factor, centroid_sigma;
  int class_frames = 0, class_solved = 0;   // frames with >= 8 stars measured at SNR >= 7
  double v_at_snr7 = 0.0, v_at_snr5 = 0.0;  // the magnitude at truth SNR 7 and 5
  std::vector<double> faint_predicted, faint_matched;  // faint verification of solved frames
  std::vector<double> stars_above_snr7, stars_measured_snr7, detections_all,
      detections_single_pixel, detections_rejected_sharp, detections_snr7;
  std::vector<double> cross_err_w, roll_err_w, cross_sigma_w, roll_sigma_w;
  std::vector<double> cross_norm, roll_norm;
  std::vector<double> gain_estimate;  // the extractor's, when the gain is not given
  std::vector<double> t_cpu;  // thread CPU time of the whole solve call (extraction included)  //
                              // |error| / the frame's own sigma
  ChiSquare chi, chi_raw, chi_weighted;
  ChiSquare chi_sparse, chi_rich;  // frames with < 8 / >= 8 stars matched
  CentroidErrors all, isolated, blended, faint, middle, bright;
  std::vector<std::string> failures;
  std::normal_distribution<double> normal(0.0, 1.0);
  std::mt19937_64 track_rng(seed + 7u * static_cast<unsigned>(config_index));
  // --dump: one row per solved right frame (its chi-square contribution and what it is made
  // of) and one per matched star (its centroid error against the truth and stated sigma).
  std::FILE* dump_frames = nullptr;
  std::FILE* dump_stars = nullptr;
  if (!ro.dump.empty()) {
    dump_frames = std::fopen((ro.dump + ".frames.csv").c_str(), "w");
    dump_stars = std::fopen((ro.dump + ".stars.csv").c_str(), "w");
    if (dump_frames == nullptr || dump_stars == nullptr)
      throw InputError("--dump " + ro.dump + ": cannot write its .frames.csv / .stars.csv");
    std::fprintf(dump_frames,
                 "frame,matched,sigma_px,variance_factor,chi2,zx,zy,zroll,chi2_raw,chi2_weighted,"
                 "gain_estimate\n");
    std::fprintf(dump_stars,
                 "frame,flux_adu,snr,x_err_px,y_err_px,dx_px,dy_px,blended,peak_adu,fwhm_px,"
                 "truth_flux_e,sigma_used_px\n");
  }
  const auto start = std::chrono::steady_clock::now();
  FramePipeline pipeline(sensor, stars, seed, config_index, ro.first_frame, frames,
                         ro.threads > 1 ? ro.threads : 0, c.false_stars, c.missing_fraction);
  for (int k = 0; k < frames; ++k) {
    const int f = ro.first_frame + k;  // the frame's number (its seed)
    RenderedFrame frame = pipeline.take(k);
    if (!frame.error.empty())
      throw InputError("rendering frame " + std::to_string(f) + ": " + frame.error);
    t_render.push_back(frame.t_render_ms);
    const sim::SceneTruth& truth = frame.truth;
    int rendered_on_detector = 0;
    for (const auto& s : truth.stars) rendered_on_detector += s.rendered && s.on_detector;
    stars_rendered.push_back(rendered_on_detector);
    {
      // Stars above SNR 7 (the best achievable flux SNR of a Gaussian PSF, background-limited
      // form of docs/image-and-extraction.md: var = F + 4 pi sigma^2 (b + r^2 + g^2/12), e-).
      const sim::DetectorSpec& d = sensor.detector;
      const double scale = sensor.plate_scale_arcsec_per_px();
      const double sky_e = sensor.optics.zero_point_e_per_s *
                               std::pow(10.0, -0.4 * sensor.sky_mag_per_arcsec2) * scale * scale *
                               sensor.exposure_s +
                           d.dark_current_e_per_s * sensor.exposure_s;
      const double v_b =
          sky_e + d.read_noise_e * d.read_noise_e + d.gain_e_per_adu * d.gain_e_per_adu / 12.0;
      int above = 0;
      for (const auto& s : truth.stars) {
        if (!s.rendered || !s.on_detector) continue;
        const double var = s.flux_e + 4.0 * kPi * d.psf_sigma_px * d.psf_sigma_px * v_b;
        above += s.flux_e / std::sqrt(var) >= 7.0 ? 1 : 0;
      }
      stars_above_snr7.push_back(above);
      // The magnitude at that SNR: F / sqrt(F + n v_b) = S gives F = (S^2 + sqrt(S^4 +
      // 4 S^2 n v_b)) / 2 e-, V = -2.5 log10(F / (zero point x exposure)).
      const double n_vb = 4.0 * kPi * d.psf_sigma_px * d.psf_sigma_px * v_b;
      auto v_at = [&](double snr) {
        const double f_e = 0.5 * (snr * snr + std::sqrt(std::pow(snr, 4) + 4.0 * snr * snr * n_vb));
        return -2.5 * std::log10(f_e / (sensor.optics.zero_point_e_per_s * sensor.exposure_s));
      };
      v_at_snr7 = v_at(7.0);
      v_at_snr5 = v_at(5.0);
      // The same as the extractor measures it, and what else it finds (hot pixels, spikes).
      image::ExtractOptions every = extract_options;
      every.max_stars = 0;  // all detections
      const image::ExtractionResult ex = image::extract_stars(image::view_of(frame.pixels), every);
      int measured = 0, single_pixel = 0;
      for (const auto& st : ex.stars) single_pixel += st.psf_over_pixel_chi2 < 0.0 ? 1 : 0;
      for (const auto& t : truth.stars) {
        if (!t.rendered || !t.on_detector) continue;
        for (const auto& st : ex.stars) {
          if (std::hypot(st.x_px - t.x_px, st.y_px - t.y_px) < 1.5 && st.snr >= 7.0) {
            ++measured;
            break;
          }
        }
      }
      stars_measured_snr7.push_back(measured);
      detections_all.push_back(static_cast<double>(ex.stars.size()));
      detections_single_pixel.push_back(single_pixel);
      detections_rejected_sharp.push_back(ex.rejected_sharp);
      detections_snr7.push_back(static_cast<double>(std::count_if(
          ex.stars.begin(), ex.stars.end(), [](const image::Star& st) { return st.snr >= 7.0; })));
    }
    const calib::SensorModel model = truth.model();
    const image::ImageView view = image::view_of(frame.pixels);

    const double cpu0 = thread_cpu_ms();
    const solve::FrameSolution sol =
        solver.solve(view, sensor.detector.bit_depth, model, solve::FrameConditions{}, nullptr);
    t_cpu.push_back(thread_cpu_ms() - cpu0);
    t_extract.push_back(sol.t_extract_ms);
    t_solve.push_back(sol.t_identify_ms + sol.t_attitude_ms);
    stars_used.push_back(sol.stars_extracted);
    const bool ok =
        sol.status == solve::SolveStatus::kValid || sol.status == solve::SolveStatus::kDegraded;
    if (stars_measured_snr7.back() >= 8.0) {  // issue 18's class: 8-12 stars above SNR 7
      ++class_frames;
      class_solved += ok ? 1 : 0;
    }
    if (k % 10 == 9 || k + 1 == frames) {
      const double elapsed_s = ms_since(start) / 1000.0;
      std::fprintf(stderr,
                   "\r  [%s deg] frame %d/%d  solved %d  wrong %d  render %.0f ms  extract %.1f ms"
                   "  %.0f s left   ",
                   c.name, k + 1, frames, solved + ok, wrong_frames, percentile(t_render, 0.5),
                   percentile(t_extract, 0.5), elapsed_s / (k + 1) * (frames - k - 1));
      if (k + 1 == frames) std::fprintf(stderr, "\n");
    }
    if (!ok) {
      if (failures.size() < 8) {
        failures.push_back("frame " + std::to_string(f) + ", " +
                           std::to_string(sol.stars_extracted) + " stars (" +
                           std::to_string(rendered_on_detector) +
                           " rendered): " + solve::to_string(sol.status) + ": " + sol.reason);
      }
      if (std::getenv("IDENT_DEBUG") != nullptr) {
        // The brightest point sources as the solver saw them, against the truth.
        const image::ExtractionResult ex = image::extract_stars(view, extract_options);
        std::vector<ident::Detection> detections;
        for (const auto& s : ex.stars) {
          detections.push_back(
              {s.x_px, s.y_px, s.flux_adu, s.snr, s.fwhm_px, s.psf_over_pixel_chi2});
        }
        const ident::PointSources points = ident::select_point_sources(detections, options.points);
        std::printf("  not solved: frame %d, %zu point sources (rejected wide %d, faint %d):\n", f,
                    points.stars.size(), points.rejected_wide, points.rejected_faint);
        for (std::size_t i = 0; i < points.stars.size() && i < 16; ++i) {
          const auto& d = ex.stars[static_cast<std::size_t>(points.detection_index[i])];
          const sim::TruthStar* nearest = nullptr;
          double nearest_px = 1e9;
          for (const auto& t : truth.stars) {
            const double dist = std::hypot(t.x_px - d.x_px, t.y_px - d.y_px);
            if (t.rendered && dist < nearest_px) {
              nearest_px = dist;
              nearest = &t;
            }
          }
          std::printf(
              "    (%7.2f, %7.2f) flux %8.0f snr %5.0f fwhm %.2f %s: nearest star %u V %.2f at "
              "%.1f px\n",
              d.x_px, d.y_px, d.flux_adu, d.snr, d.fwhm_px, image::describe_flags(d.flags).c_str(),
              nearest ? nearest->id : 0u, nearest ? nearest->vmag : 0.0, nearest_px);
        }
        for (const auto& o : truth.false_objects)
          std::printf("    false object %s at (%.1f, %.1f)\n", o.kind.c_str(), o.x_px, o.y_px);
      }
      continue;
    }
    ++solved;
    faint_predicted.push_back(sol.identification.faint_predicted);
    faint_matched.push_back(sol.identification.faint_matched);
    if (sol.status == solve::SolveStatus::kDegraded) ++degraded;
    matched_count.push_back(static_cast<double>(sol.matched.size()));

    // Right: every named star has a rendered star of that id within the match radius (3 px)
    // of its measured centroid.
    bool right = true;
    std::vector<std::pair<double, double>> misnamed_at;
    for (const auto& m : sol.matched) {
      bool found = false;
      for (const auto& t : truth.stars) {
        if (t.rendered && t.id == m.catalog_id &&
            std::hypot(t.x_px - m.x_px, t.y_px - m.y_px) < 3.0)
          found = true;
      }
      if (!found) {
        right = false;
        ++wrong_stars;
        misnamed_at.emplace_back(m.x_px, m.y_px);
        for (const auto& o : truth.false_objects) {
          if (std::hypot(o.x_px - m.x_px, o.y_px - m.y_px) < 3.0) ++false_object_matches;
        }
        // What was there: the named star's truth, and the nearest rendered truth star.
        const sim::TruthStar* named = nullptr;
        const sim::TruthStar* nearest = nullptr;
        double nearest_px = 1e9;
        for (const auto& t : truth.stars) {
          if (t.id == m.catalog_id) named = &t;
          const double d = std::hypot(t.x_px - m.x_px, t.y_px - m.y_px);
          if (t.rendered && d < nearest_px) {
            nearest_px = d;
            nearest = &t;
          }
        }
        std::printf(
            "  misnamed: frame %d, %s, %zu matched, P(false) %.2g: star %u (V %.2f) at (%.1f, "
            "%.1f) residual %.1f\": its truth %s; nearest rendered star %u (V %.2f) %.1f px "
            "away\n",
            f, ident::to_string(sol.mode), sol.matched.size(), sol.false_match_probability,
            m.catalog_id, m.vmag, m.x_px, m.y_px, m.residual_arcsec,
            named == nullptr ? "not in the scene"
            : named->rendered
                ? ("rendered at " +
                   std::to_string(std::hypot(named->x_px - m.x_px, named->y_px - m.y_px)) + " px")
                      .c_str()
                : "NOT rendered (a missing star)",
            nearest != nullptr ? nearest->id : 0u, nearest != nullptr ? nearest->vmag : 0.0,
            nearest_px);
      }
    }
    const Eigen::Vector3d e =
        attitude::attitude_error_rad(sol.base_from_icrs, truth.base_from_icrs);
    const Eigen::Vector3d z = e.cwiseQuotient(sol.covariance_rad2.diagonal().cwiseSqrt());
    if (!right) {
      ++wrong_frames;
      if (sol.status == solve::SolveStatus::kValid) ++wrong_valid;
      std::printf(
          "  wrong frame %d: status %s (%s), attitude error (%.1f\", %.1f\", %.1f\") = (%.1f, "
          "%.1f, %.1f) sigma, residual RMS %.2f\", ident focal %.2f px (nominal %.2f)\n",
          f, solve::to_string(sol.status), sol.reason.c_str(), rad_to_arcsec(e.x()),
          rad_to_arcsec(e.y()), rad_to_arcsec(e.z()), z.x(), z.y(), z.z(), sol.residual_rms_arcsec,
          sol.identification.camera.focal_px, geometry.focal_length_px);
      if (std::getenv("IDENT_DEBUG") != nullptr) {
        for (const auto& m : sol.matched) {
          const sim::TruthStar* t = nullptr;
          for (const auto& ts : truth.stars) {
            if (ts.id == m.catalog_id) t = &ts;
          }
          std::printf(
              "    matched %6u V %5.2f at (%7.2f, %7.2f) residual %7.1f\" truth %s (%7.2f, "
              "%7.2f)\n",
              m.catalog_id, m.vmag, m.x_px, m.y_px, m.residual_arcsec,
              t == nullptr  ? "none"
              : t->rendered ? "rendered"
                            : "MISSING",
              t ? t->x_px : 0.0, t ? t->y_px : 0.0);
        }
        const image::ExtractionResult ex = image::extract_stars(view, extract_options);
        for (const auto& [mx, my] : misnamed_at) {
          std::printf("    around the misnamed star at (%.1f, %.1f):\n", mx, my);
          for (const auto& ts : truth.stars) {
            if (std::hypot(ts.x_px - mx, ts.y_px - my) < 40.0)
              std::printf("    truth %6u V %5.2f at (%7.2f, %7.2f) %s\n", ts.id, ts.vmag, ts.x_px,
                          ts.y_px, ts.rendered ? "rendered" : "MISSING");
          }
          for (const auto& s : ex.stars) {
            if (std::hypot(s.x_px - mx, s.y_px - my) < 40.0)
              std::printf("    extracted (%7.2f, %7.2f) flux %.0f snr %.0f fwhm %.2f flags %s\n",
                          s.x_px, s.y_px, s.flux_adu, s.snr, s.fwhm_px,
                          image::describe_flags(s.flags).c_str());
          }
        }
      }
      continue;
    }
    if (z.cwiseAbs().maxCoeff() > 10.0) ++gross;
    cross_err.push_back(rad_to_arcsec(std::fabs(e.x())));
    cross_err.push_back(rad_to_arcsec(std::fabs(e.y())));
    roll_err.push_back(rad_to_arcsec(std::fabs(e.z())));
    cross_sigma.push_back(rad_to_arcsec(sol.sigma_cross_boresight_rad));
    roll_sigma.push_back(rad_to_arcsec(sol.sigma_roll_rad));
    cross_norm.push_back(std::fabs(z.x()));
    cross_norm.push_back(std::fabs(z.y()));
    roll_norm.push_back(std::fabs(z.z()));
    chi.add(e, sol.covariance_rad2);
    (sol.matched.size() < 8 ? chi_sparse : chi_rich).add(e, sol.covariance_rad2);

    // Diagnostics: the covariance before the variance factor, the centroid errors against
    // the truth, and an attitude weighted star by star with the extractor's own errors.
    const double sigma_px = sol.matched.empty() ? 0.0 : sol.matched.front().sigma_px;
    centroid_sigma.push_back(sigma_px);
    const image::ExtractionResult extracted = image::extract_stars(view, extract_options);
    if (extracted.gain_estimate_e_per_adu > 0.0)
      gain_estimate.push_back(extracted.gain_estimate_e_per_adu);
    std::vector<attitude::VectorObservation> equal, weighted;
    for (const auto& m : sol.matched) {
      const auto body = model.pixel_to_base_direction({m.x_px, m.y_px});
      if (!body) continue;
      const image::Star* star = nullptr;
      for (const auto& s : extracted.stars) {
        if (s.x_px == m.x_px && s.y_px == m.y_px) star = &s;
      }
      const sim::TruthStar* t = nullptr;
      for (const auto& s : truth.stars) {
        if (s.rendered && s.id == m.catalog_id) t = &s;
      }
      equal.push_back({*body, m.reference_unit, sigma_px / geometry.focal_length_px});
      if (star == nullptr || t == nullptr) continue;
      const double star_sigma_px =
          std::sqrt(0.5 * (star->x_err_px * star->x_err_px + star->y_err_px * star->y_err_px));
      weighted.push_back(
          {*body, m.reference_unit,
           std::max(star_sigma_px, options.min_centroid_sigma_px) / geometry.focal_length_px});
      // A neighbour (another rendered star or a false object) within 4 PSF sigma plus 2 px
      // pulls the centroid: "blended".
      const double near_px = 4.0 * sensor.detector.psf_sigma_px + 2.0;
      bool near = false;
      for (const auto& s : truth.stars) {
        if (&s != t && s.rendered && std::hypot(s.x_px - t->x_px, s.y_px - t->y_px) < near_px)
          near = true;
      }
      for (const auto& o : truth.false_objects) {
        if (std::hypot(o.x_px - t->x_px, o.y_px - t->y_px) < near_px) near = true;
      }
      const double dx = m.x_px - t->x_px, dy = m.y_px - t->y_px;
      if (dump_stars != nullptr) {
        std::fprintf(dump_stars, "%d,%.4f,%.3f,%.5f,%.5f,%.5f,%.5f,%d,%.3f,%.4f,%.2f,%.5f\n", f,
                     star->flux_adu, star->snr, star->x_err_px, star->y_err_px, dx, dy,
                     near ? 1 : 0, star->peak_adu, star->fwhm_px, t->flux_e, sigma_px);
      }
      all.add(dx, dy, star->x_err_px, star->y_err_px, sigma_px);
      (near ? blended : isolated).add(dx, dy, star->x_err_px, star->y_err_px, sigma_px);
      (star->snr < 30.0    ? faint
       : star->snr < 300.0 ? middle
                           : bright)
          .add(dx, dy, star->x_err_px, star->y_err_px, sigma_px);
    }
    if (equal.size() >= 3) {
      const Eigen::Matrix3d raw = attitude::wahba_covariance_rad2(equal);
      variance_factor.push_back(sol.covariance_rad2.trace() / raw.trace());
      chi_raw.add(e, raw);
    }
    if (dump_frames != nullptr) {
      double chi_w = std::nan(""), chi_r = std::nan(""), vf = std::nan("");
      if (weighted.size() >= 3) {
        const attitude::AttitudeSolution w = attitude::solve_wahba(weighted);
        const Eigen::Vector3d ew =
            attitude::attitude_error_rad(w.sensor_from_reference, truth.base_from_icrs);
        chi_w = ew.dot(w.covariance_rad2.inverse() * ew);
      }
      if (equal.size() >= 3) {
        chi_r = e.dot(attitude::wahba_covariance_rad2(equal).inverse() * e);
        vf = variance_factor.back();
      }
      std::fprintf(dump_frames, "%d,%zu,%.5f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.3f\n", f,
                   sol.matched.size(), sigma_px, vf, e.dot(sol.covariance_rad2.inverse() * e),
                   z.x(), z.y(), z.z(), chi_r, chi_w, extracted.gain_estimate_e_per_adu);
    }
    if (weighted.size() >= 3) {
      const attitude::AttitudeSolution w = attitude::solve_wahba(weighted);
      const Eigen::Vector3d ew =
          attitude::attitude_error_rad(w.sensor_from_reference, truth.base_from_icrs);
      cross_err_w.push_back(rad_to_arcsec(std::fabs(ew.x())));
      cross_err_w.push_back(rad_to_arcsec(std::fabs(ew.y())));
      roll_err_w.push_back(rad_to_arcsec(std::fabs(ew.z())));
      const auto sw = attitude::attitude_sigma(w.covariance_rad2);
      cross_sigma_w.push_back(rad_to_arcsec(sw.cross_boresight_rad));
      roll_sigma_w.push_back(rad_to_arcsec(sw.roll_rad));
      chi_weighted.add(ew, w.covariance_rad2);
    }

    // Tracking: the same frame again with a prior 1 % of the FOV off about a random axis (a
    // propagated previous attitude with an imperfect rate); time = identification + attitude.
    solve::FrameSolution previous = sol;
    const Eigen::Vector3d axis =
        Eigen::Vector3d(normal(track_rng), normal(track_rng), normal(track_rng)).normalized();
    previous.identification.sensor_from_icrs = ident::propagate_attitude(
        sol.identification.sensor_from_icrs, axis * deg_to_rad(0.01 * c.fov_deg), 1.0);
    const solve::FrameSolution tr =
        solver.solve(view, sensor.detector.bit_depth, model, solve::FrameConditions{}, &previous);
    if (tr.mode == solve::SolveMode::kTracking &&
        (tr.status == solve::SolveStatus::kValid || tr.status == solve::SolveStatus::kDegraded)) {
      ++tracked;
      t_track.push_back(tr.t_identify_ms + tr.t_attitude_ms);
      for (const auto& m : tr.matched) {
        bool found = false;
        for (const auto& t : truth.stars) {
          if (t.rendered && t.id == m.catalog_id &&
              std::hypot(t.x_px - m.x_px, t.y_px - m.y_px) < 3.0)
            found = true;
        }
        if (!found) {
          ++tracked_wrong;
          break;
        }
      }
    }
  }
  std::printf(
      "  frames %d rendered by core/sim and solved by core/solve FrameSolver (true sensor "
      "model); %d false stars (PSF point sources), %.0f%% missing, the sensor's hot pixels\n",
      frames, c.false_stars, 100.0 * c.missing_fraction);
  std::printf(
      "  stars above SNR 7 per frame (expected, from the truth): median %.0f, 5-95 %% "
      "%.0f-%.0f, min %.0f\n",
      percentile(stars_above_snr7, 0.5), percentile(stars_above_snr7, 0.05),
      percentile(stars_above_snr7, 0.95), percentile(stars_above_snr7, 0.0));
  if (v_at_snr7 != 0.0) {
    std::printf(
        "  truth SNR 7 reached at V %.2f, SNR 5 at V %.2f (the catalog depth the sensor sees)\n",
        v_at_snr7, v_at_snr5);
  }
  if (!faint_predicted.empty()) {
    std::printf(
        "  faint verification of the solved frames (catalog stars looked up among the detections "
        "below the SNR cut): predicted median %.0f, found median %.0f (p90 %.0f)\n",
        percentile(faint_predicted, 0.5), percentile(faint_matched, 0.5),
        percentile(faint_matched, 0.9));
  }
  std::printf(
      "  stars measured at SNR >= 7 by the extractor (its snr, within 1.5 px of a rendered "
      "star): median %.0f, 5-95 %% %.0f-%.0f, min %.0f\n",
      percentile(stars_measured_snr7, 0.5), percentile(stars_measured_snr7, 0.05),
      percentile(stars_measured_snr7, 0.95), percentile(stars_measured_snr7, 0.0));
  std::printf(
      "  extractor per frame (median): %.0f components rejected as sharp, %.0f detections "
      "kept (%.0f at SNR >= 7), of which %.0f fail the shape test (psf_over_pixel_chi2 < "
      "0)\n",
      percentile(detections_rejected_sharp, 0.5), percentile(detections_all, 0.5),
      percentile(detections_snr7, 0.5), percentile(detections_single_pixel, 0.5));
  std::printf(
      "  stars per frame: rendered on the detector median %.0f (min %.0f); point sources used "
      "median %.0f (min %.0f); matched median %.0f (min %.0f)\n",
      percentile(stars_rendered, 0.5), percentile(stars_rendered, 0.0), percentile(stars_used, 0.5),
      percentile(stars_used, 0.0), percentile(matched_count, 0.5), percentile(matched_count, 0.0));
  std::printf(
      "  lost-in-space solved %d / %d = %.2f %% (%d of them DEGRADED), wrong accepted %d "
      "(%d of them VALID, the others DEGRADED; %d stars misnamed, %d of them on false objects); "
      "right but > 10 sigma off: %d\n",
      solved, frames, 100.0 * solved / frames, degraded, wrong_frames, wrong_valid, wrong_stars,
      false_object_matches, gross);
  std::printf(
      "  of them with >= 8 stars measured at SNR >= 7 (issue 18's class: 8-12): solved %d "
      "/ %d = %.2f %%\n",
      class_solved, class_frames, class_frames > 0 ? 100.0 * class_solved / class_frames : 0.0);
  std::printf("  render time (not part of the solve): median %.0f ms, p99 %.0f ms\n",
              percentile(t_render, 0.5), percentile(t_render, 0.99));
  std::printf("  extraction time (one core): median %.3f ms, p99 %.3f ms, max %.3f ms\n",
              percentile(t_extract, 0.5), percentile(t_extract, 0.99), percentile(t_extract, 1.0));
  std::printf(
      "  solve time after extraction (point selection + identification + attitude, one core): "
      "median %.3f ms, p99 %.3f ms, max %.3f ms\n",
      percentile(t_solve, 0.5), percentile(t_solve, 0.99), percentile(t_solve, 1.0));
  std::printf(
      "  CPU time of the whole solve call (extraction + solve, this thread's CPU clock, so not "
      "inflated by other processes): median %.3f ms, p99 %.3f ms\n",
      percentile(t_cpu, 0.5), percentile(t_cpu, 0.99));
  std::printf(
      "  attitude error, cross-boresight per axis: median %.3f\", p99 %.3f\"  (predicted sigma "
      "median %.3f\": expected median 0.674 sigma = %.3f\", p99 2.576 sigma = %.3f\")\n",
      percentile(cross_err, 0.5), percentile(cross_err, 0.99), percentile(cross_sigma, 0.5),
      0.674 * percentile(cross_sigma, 0.5), 2.576 * percentile(cross_sigma, 0.5));
  std::printf(
      "  attitude error, roll about boresight:      median %.3f\", p99 %.3f\"  (predicted sigma "
      "median %.3f\": expected median %.3f\", p99 %.3f\")\n",
      percentile(roll_err, 0.5), percentile(roll_err, 0.99), percentile(roll_sigma, 0.5),
      0.674 * percentile(roll_sigma, 0.5), 2.576 * percentile(roll_sigma, 0.5));
  std::printf(
      "  |error| / the frame's own sigma: cross-boresight median %.3f, p99 %.3f; roll median "
      "%.3f, p99 %.3f  (Gaussian: median 0.674, p99 2.576)\n",
      percentile(cross_norm, 0.5), percentile(cross_norm, 0.99), percentile(roll_norm, 0.5),
      percentile(roll_norm, 0.99));
  std::printf(
      "  chi-square of errors against FrameSolver's covariance: %.1f for %.0f dof (z = %.2f): %s\n",
      chi.sum, chi.dof(), chi.z(), std::fabs(chi.z()) < 3.0 ? "PASS (|z| < 3)" : "FAIL");
  std::printf(
      "  tracking (prior 1 %% of the FOV off): %d / %d, wrong %d, time after extraction median "
      "%.3f ms, p99 %.3f ms\n",
      tracked, solved - wrong_frames, tracked_wrong, percentile(t_track, 0.5),
      percentile(t_track, 0.99));
  std::printf("  diagnostics:\n");
  std::printf(
      "    centroid sigma used by the solver (median extractor error of the matched stars): "
      "median %.3f px; variance factor applied: median %.2f, p90 %.2f\n",
      percentile(centroid_sigma, 0.5), percentile(variance_factor, 0.5),
      percentile(variance_factor, 0.9));
  std::printf("    chi-square without the variance factor: z = %.2f\n", chi_raw.z());
  if (!gain_estimate.empty()) {
    std::printf(
        "    gain estimated by the extractor from the stars' fits (the detector's %.2f e-/ADU): "
        "median %.2f, 5-95 %% %.2f-%.2f e-/ADU over %zu frames\n",
        sensor.detector.gain_e_per_adu, percentile(gain_estimate, 0.5),
        percentile(gain_estimate, 0.05), percentile(gain_estimate, 0.95), gain_estimate.size());
  }
  std::printf(
      "    chi-square by stars matched: < 8: %.1f for %.0f dof (z = %.2f); >= 8: %.1f for %.0f "
      "dof (z = %.2f)\n",
      chi_sparse.sum, chi_sparse.dof(), chi_sparse.z(), chi_rich.sum, chi_rich.dof(), chi_rich.z());
  all.print("centroid vs truth, all matched:");
  isolated.print("  isolated:");
  blended.print("  blended (neighbour < 4 sigma+2 px):");
  faint.print("  SNR < 30:");
  middle.print("  SNR 30-300:");
  bright.print("  SNR >= 300:");
  std::printf(
      "    per-star weights (each star's extractor sigma, floor 0.01 px, no variance factor): "
      "cross-boresight "
      "median %.3f\" (sigma %.3f\"), roll median %.3f\" (sigma %.3f\"), chi-square z = %.2f\n",
      percentile(cross_err_w, 0.5), percentile(cross_sigma_w, 0.5), percentile(roll_err_w, 0.5),
      percentile(roll_sigma_w, 0.5), chi_weighted.z());
  for (const auto& s : failures) std::printf("  failure: %s\n", s.c_str());
  if (dump_frames != nullptr) std::fclose(dump_frames);
  if (dump_stars != nullptr) std::fclose(dump_stars);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::string catalog_path, config = "all", db_dir, frames_from = "stars",
                            sensor_dir = STARTRACK_SENSOR_DIR;
  int frames = 1000;
  RenderOptions ro;
  unsigned seed = 20261213;
  double sigma = 0.2;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "ident_report: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--catalog")
      catalog_path = next();
    else if (a == "--frames")
      frames = std::stoi(next());
    else if (a == "--config")
      config = next();
    else if (a == "--db-dir")
      db_dir = next();
    else if (a == "--seed")
      seed = static_cast<unsigned>(std::stoul(next()));
    else if (a == "--centroid-sigma-px")
      sigma = std::stod(next());
    else if (a == "--frames-from")
      frames_from = next();
    else if (a == "--threads")
      ro.threads = std::stoi(next());
    else if (a == "--pattern-stars")
      ro.pattern_stars = std::stoi(next());
    else if (a == "--first-frame")
      ro.first_frame = std::stoi(next());
    else if (a == "--sensor-dir")
      sensor_dir = next();
    else if (a == "--gain-known")
      ro.gain_known = true;
    else if (a == "--min-snr")
      ro.min_snr = std::stod(next());
    else if (a == "--no-shape-test")
      ro.no_shape_test = true;
    else if (a == "--db-mag-limit")
      ro.db_mag_limit = std::stod(next());
    else if (a == "--dump")
      ro.dump = next();
    else {
      std::fprintf(
          stderr,
          "usage: ident_report --catalog FILE [--frames N] [--config all|2|10|20|hard] "
          "[--db-dir DIR] [--seed N] [--centroid-sigma-px S] [--frames-from "
          "stars|render] [--threads T] [--sensor-dir DIR] [--gain-known] [--pattern-stars N] "
          "[--first-frame F] [--min-snr S] [--no-shape-test] [--db-mag-limit V] [--dump PREFIX]\n"
          "  --frames-from stars: star lists from the catalog (no pixels; default)\n"
          "  --frames-from render: frames rendered by core/sim, solved by core/solve "
          "(--threads: rendering threads; each solve is timed on its own; --gain-known: the "
          "extractor is given the detector's gain, which startrack solve does not do; "
          "--pattern-stars: LIS pattern stars, default 12 as startrack solve; --first-frame: start "
          "at frame F, for debugging one frame; --min-snr: the solver's min_snr; --no-shape-test: "
          "solver min_psf_chi2 -1000; --db-mag-limit: the database's V limit instead of the "
          "config's)\n");
      return 2;
    }
  }
  if (frames_from != "stars" && frames_from != "render") {
    std::fprintf(stderr, "ident_report: --frames-from %s: expected stars or render\n",
                 frames_from.c_str());
    return 2;
  }
  if (frames < 1 || ro.threads < 1 || ro.threads > 64 || ro.pattern_stars < 4 ||
      ro.pattern_stars > 40 || ro.first_frame < 0) {
    std::fprintf(stderr,
                 "ident_report: --frames must be >= 1, --threads in 1..64, --pattern-stars in "
                 "4..40, --first-frame >= 0\n");
    return 2;
  }
  try {
    if (catalog_path.empty()) catalog_path = std::string(STARTRACK_STATE_DIR) + "/catalog.stcat";
    if (db_dir.empty()) db_dir = STARTRACK_STATE_DIR;
    const auto catalog = catalog::StarCatalog::open(catalog_path);
    const bool render = frames_from == "render";
    if (render) {
      std::printf(
          "ident_report: %d frames per sensor, seed %u; frames RENDERED by core/sim and solved "
          "by core/solve (extraction included), %d rendering thread(s)\n",
          frames, seed, ro.threads);
    } else {
      std::printf(
          "ident_report: %d frames per sensor, seed %u; star lists from the catalog (pixel "
          "rendering and extraction BYPASSED)\n",
          frames, seed);
    }
    const Config configs[] = {
        {"2", 1024, 1024, 2.0, 10.5, 1.8, 2.4, 0.005, "seed-2deg.yaml", 2, 0.1},
        {"10", 1024, 1024, 10.0, 7.0, 8.0, 12.0, 0.01, "wide-10deg.yaml", 2, 0.1},
        {"20", 1024, 1024, 20.0, 6.0, 16.0, 24.0, 0.01, "wide-20deg.yaml", 2, 0.1},
        // Issue 18's hard class (not in "all"): 8-bit, ~1 ADU quantised noise, background
        // near 0, 2895 hot pixels and ~1450 impulse spikes of 5-40 ADU per frame.
        {"hard", 1392, 1040, 6.07, 8.0, 5.0, 7.5, 0.01, "hard-8bit.yaml", 0, 0.0},
    };
    int index = 0;
    for (const auto& c : configs) {
      if ((config == "all" && std::string(c.name) != "hard") || config == c.name) {
        if (render) {
          Config deeper = c;
          if (ro.db_mag_limit > 0.0) deeper.mag_limit = ro.db_mag_limit;
          run_rendered(deeper, index, catalog, db_dir,
                       std::filesystem::path(sensor_dir) / c.sensor_file, frames, seed, ro);
        } else {
          run(c, catalog, db_dir, frames, seed, sigma);
        }
      }
      ++index;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ident_report: %s\n", e.what());
    return 2;
  }
  return 0;
}
