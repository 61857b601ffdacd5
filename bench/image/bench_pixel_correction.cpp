// bench_pixel_correction: the solved fraction of hard-class frames (issue 18 item 4: 8-bit,
// 1392 x 1040 px, 15.7"/px, 50 ms, ~1 ADU quantised noise, background near 0, thousands of
// hot pixels of 5-40 ADU) without correction, with a dark frame, with the fixed-pattern map
// learned over the batch (`startrack solve --learn-fixed-pattern`: a first pass) and learned
// while solving (startrackd: pixel_correction.fixed_pattern), all through core/solve's
// SolveSession (the one path of the CLI and the daemon).
//
// Frames: core/sim compute_scene at pointings uniform on the sphere (the catalog to V 8),
// expected electrons + a fixed hot-pixel pattern (log-uniform 5-40 ADU, seeded once: the same
// chip in every frame) + photon and read noise, quantised to 8 bits
// (sim::render_frame_from_expected). The dark frame is the mean of 16 rendered dark
// exposures (no light: bias, the hot pixels and their noise), as a user would take it.
// Solved with `startrack solve`'s default options through the simulator's true (nominal)
// sensor model. --sensor FILE renders that sensor file instead (config/sensors/hard-8bit.yaml
// is the hard set's sensor: its own hot pixels and impulse spikes, core/sim/detector). An
// attitude is WRONG when it is more than 60" from the truth across the boresight, or in roll
// by more than 60" and 5 of its own roll sigmas (a right solution on 5 close stars can be 90"
// off in roll at 2 sigma); z is the chi-square z of the
// errors against the solutions' covariances (3 dof per frame; |z| < 3 = consistent).
//
// usage: bench_pixel_correction [--catalog build/state/catalog.stcat] [--db-dir build/state]
//                               [--frames 100] [--hot-pixels 3000] [--sensor FILE] [--seed 1]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "adapters/sim_output/sensor_file.hpp"
#include "core/attitude/wahba.hpp"
#include "core/catalog/star_catalog.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/ident/catalog_input.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/image/fixed_pattern.hpp"
#include "core/image/pixel_correction.hpp"
#include "core/sim/detector.hpp"
#include "core/sim/sky_scene.hpp"
#include "core/solve/solve_session.hpp"
#include "core/solve/solver_settings.hpp"

using namespace startrack;

namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The hard class of issue 18 item 4.
sim::SensorDescription hard_sensor() {
  sim::SensorDescription s;
  s.name = "hard-8bit-6deg";
  sim::DetectorSpec& d = s.detector;
  d.width_px = 1392;
  d.height_px = 1040;
  d.pixel_pitch_um = 6.45;
  d.bit_depth = 8;
  d.gain_e_per_adu = 4.0;
  d.read_noise_e = 4.0;  // 1 ADU
  d.dark_current_e_per_s = 0.0;
  d.full_well_e = 4000.0;
  d.bias_adu = 2.0;  // a background near 0
  d.psf_sigma_px = 0.8;
  // 15.7"/px: f = 206265 / 15.7 px x 6.45 um.
  s.optics.focal_length_mm = 206264.806 / 15.7 * 6.45e-3;
  // V 7 gives ~100 e in 50 ms: SNR ~7 with 1 ADU (4 e) read noise over the PSF's ~8 px.
  s.optics.zero_point_e_per_s = 1.3e6;
  s.optics.magnitude_limit = 8.0;
  s.sky_mag_per_arcsec2 = 21.0;
  s.exposure_s = 0.05;
  return s;
}

struct HotPixel {
  int x, y;
  double e;  // electrons per exposure
};

std::vector<HotPixel> hot_pattern(const sim::SensorDescription& s, int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> ux(0, s.detector.width_px - 1),
      uy(0, s.detector.height_px - 1);
  std::uniform_real_distribution<double> log_adu(std::log(5.0), std::log(40.0));
  std::vector<HotPixel> out;
  for (int i = 0; i < count; ++i) {
    out.push_back({ux(rng), uy(rng), std::exp(log_adu(rng)) * s.detector.gain_e_per_adu});
  }
  return out;
}

image::Image render_with_hot(const sim::SensorDescription& s, const std::vector<HotPixel>& hot,
                             const std::vector<sim::PointSource>& sources,
                             const sim::ExposureSpec& exposure) {
  image::Raster<double> expected = sim::render_expected_electrons(s.detector, sources, exposure);
  for (const HotPixel& h : hot) expected.at(h.y, h.x) += h.e;
  return sim::render_frame_from_expected(s.detector, expected, exposure);
}

ident::PatternDatabase database(const catalog::StarCatalog& catalog,
                                const std::filesystem::path& dir) {
  // V 8: the stars the hard sensor detects (truth SNR 5, the point-source cut, at V 7.9), as
  // ident_report's hard database, so the faint verification has them to predict.
  const auto path = dir / "bench_pixel_correction_5.0-7.5deg_V8.0.stpdb";
  if (std::filesystem::exists(path)) {
    try {
      return ident::PatternDatabase::open(path);
    } catch (const InputError& e) {
      std::printf("  (rebuilding: %s)\n", e.what());
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  ident::DatabaseBuildOptions o;
  o.fov_min_rad = deg_to_rad(5.0);
  o.fov_max_rad = deg_to_rad(7.5);
  o.mag_limit = 8.0;
  const auto input = ident::database_input_from_catalog(catalog, o.mag_limit);
  ident::write_database_file(path,
                             ident::build_pattern_database(input, o, catalog.source_checksum()));
  std::printf("  database built: %s, %.1f s\n", path.c_str(), ms_since(t0) / 1000.0);
  return ident::PatternDatabase::open(path);
}

struct Frame {
  sim::SceneTruth truth;
  image::Image pixels;
};

struct Tally {
  int solved = 0, wrong = 0, frames = 0;
  double chi = 0.0;
  int chi_frames = 0;
  std::vector<double> error_arcsec, t_ms;
  int masked = 0;
  int no_stars = 0, not_identified = 0;
  int wide_roll = 0;                  // right, roll error > 60" but within 5 of its sigmas
  std::vector<double> point_sources;  // of the frames not solved
  void add(const solve::FrameSolution& s, const sim::SceneTruth& truth, double t) {
    ++frames;
    t_ms.push_back(t);
    if (!solve::has_attitude(s)) {
      ++(s.status == solve::SolveStatus::kNoStars ? no_stars : not_identified);
      point_sources.push_back(s.stars_extracted);
      return;
    }
    const Eigen::Vector3d e = attitude::attitude_error_rad(s.base_from_icrs, truth.base_from_icrs);
    // WRONG: a misidentification, off by arcminutes at least (a star named as its neighbour
    // moves the attitude by pixels, 15.7" each): more than 60" across the boresight, or in
    // roll more than 60" and 5 of the frame's own roll sigmas (a right solution on 5 close
    // stars has a roll sigma of ~50", so 60" alone would call it wrong).
    const double cross_arcsec = rad_to_arcsec(std::hypot(e.x(), e.y()));
    const double roll_arcsec = std::fabs(rad_to_arcsec(e.z()));
    const bool roll_off = roll_arcsec > std::max(60.0, 5.0 * rad_to_arcsec(s.sigma_roll_rad));
    if (cross_arcsec > 60.0 || roll_off) {
      ++wrong;
      std::printf(
          "    WRONG frame %d: error cross-boresight %.1f\" roll %.1f\" (sigma %.1f\" / %.1f\"), "
          "%zu stars matched, false-match probability %.2g, %s\n",
          frames - 1, cross_arcsec, roll_arcsec, rad_to_arcsec(s.sigma_cross_boresight_rad),
          rad_to_arcsec(s.sigma_roll_rad), s.matched.size(), s.false_match_probability,
          solve::to_string(s.status));
      return;
    }
    if (roll_arcsec > 60.0) ++wide_roll;
    ++solved;
    error_arcsec.push_back(rad_to_arcsec(std::hypot(e.x(), e.y())));
    chi += e.dot(s.covariance_rad2.inverse() * e);
    ++chi_frames;
  }
  static double median(std::vector<double> v) {
    if (v.empty()) return std::nan("");
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  }
  void print(const char* label) const {
    const double dof = 3.0 * chi_frames;
    const double z = chi_frames > 0 ? (chi - dof) / std::sqrt(2.0 * dof) : std::nan("");
    std::printf(
        "  %-44s %3d/%-3d solved (%5.1f %%)  %d wrong  z %+6.2f  cross-boresight median "
        "%5.2f\"  %6.1f ms/frame  masked %d px\n",
        label, solved, frames, 100.0 * solved / std::max(frames, 1), wrong, z, median(error_arcsec),
        median(t_ms), masked);
    std::printf(
        "  %-44s not solved: %d no_stars, %d not_identified (median %.0f point sources); "
        "solved with roll > 60\" (< 5 sigma): %d\n",
        "", no_stars, not_identified, median(point_sources), wide_roll);
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::string catalog_path = std::string(STARTRACK_STATE_DIR) + "/catalog.stcat";
  std::string db_dir = STARTRACK_STATE_DIR;
  std::string sensor_file;  // "" = the built-in hard sensor with its own hot-pixel pattern
  int frames = 100, hot_count = 3000;
  std::uint64_t seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw InputError(a + " needs a value");
      return argv[++i];
    };
    if (a == "--catalog")
      catalog_path = next();
    else if (a == "--db-dir")
      db_dir = next();
    else if (a == "--frames")
      frames = std::stoi(next());
    else if (a == "--hot-pixels")
      hot_count = std::stoi(next());
    else if (a == "--sensor")
      sensor_file = next();
    else if (a == "--seed")
      seed = std::stoull(next());
    else {
      std::fprintf(
          stderr,
          "usage: %s [--catalog F] [--db-dir D] [--frames N] [--hot-pixels N] [--sensor FILE] "
          "[--seed S]\n",
          argv[0]);
      return 2;
    }
  }
  try {
    const sim::SensorDescription sensor =
        sensor_file.empty() ? hard_sensor() : sim_output::load_sensor_description(sensor_file);
    sensor.validate("bench_pixel_correction");
    const catalog::StarCatalog catalog = catalog::StarCatalog::open(catalog_path);
    const ident::PatternDatabase db = database(catalog, db_dir);
    const sim::StarSource stars = [&catalog](const Eigen::Vector3d& centre, double radius_rad,
                                             double mag_limit) {
      std::vector<std::uint32_t> indices;
      catalog.cone(centre, radius_rad, mag_limit, indices);
      std::vector<sim::SkyStar> out;
      for (const std::uint32_t i : indices) {
        const catalog::CatalogStar& s = catalog[i];
        out.push_back({s.id, static_cast<double>(s.vmag), catalog::to_astrometry(s)});
      }
      return out;
    };
    // With --sensor, the sensor file's own hot pixels (core/sim/detector) instead.
    const std::vector<HotPixel> hot = sensor_file.empty()
                                          ? hot_pattern(sensor, hot_count, seed * 7919 + 1)
                                          : std::vector<HotPixel>{};
    const std::size_t hot_total =
        sensor_file.empty() ? hot.size() : sim::hot_pixel_positions(sensor.detector).size();
    std::printf(
        "bench_pixel_correction: %s, %d x %d px, 8-bit, %.1f\"/px, %.0f ms, read noise "
        "%.1f ADU, bias %.0f ADU, %zu hot pixels, %d frames, "
        "seed %llu\n",
        sensor.name.c_str(), sensor.detector.width_px, sensor.detector.height_px,
        sensor.plate_scale_arcsec_per_px(), 1e3 * sensor.exposure_s,
        sensor.detector.read_noise_e / sensor.detector.gain_e_per_adu, sensor.detector.bias_adu,
        hot_total, frames, static_cast<unsigned long long>(seed));

    // The frames.
    const auto t_render = std::chrono::steady_clock::now();
    std::vector<Frame> batch;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::vector<double> stars_snr7;
    for (int k = 0; k < frames; ++k) {
      sim::SceneSpec spec;
      sim::IcrsPointing pointing;
      pointing.sky.ra_rad = 2.0 * kPi * unit(rng);
      pointing.sky.dec_rad = std::asin(2.0 * unit(rng) - 1.0);
      pointing.sky.roll_rad = 2.0 * kPi * unit(rng);
      spec.pointing = pointing;
      spec.seed = rng();
      Frame f;
      f.truth = sim::compute_scene(sensor, spec, stars);
      f.pixels =
          render_with_hot(sensor, hot, sim::point_sources(f.truth), sim::exposure_spec(f.truth));
      // Stars above SNR 7 (read noise over 4 pi sigma^2 px, photon noise).
      int n = 0;
      const double area = 4.0 * kPi * sensor.detector.psf_sigma_px * sensor.detector.psf_sigma_px;
      for (const auto& s : f.truth.stars) {
        if (!s.rendered || !s.on_detector) continue;
        const double e =
            sensor.optics.zero_point_e_per_s * std::pow(10.0, -0.4 * s.vmag) * sensor.exposure_s;
        const double noise =
            std::sqrt(e + area * sensor.detector.read_noise_e * sensor.detector.read_noise_e);
        n += e / noise >= 7.0 ? 1 : 0;
      }
      stars_snr7.push_back(n);
      batch.push_back(std::move(f));
    }
    std::sort(stars_snr7.begin(), stars_snr7.end());
    std::printf(
        "  rendered in %.1f s; stars above SNR 7 per frame: median %.0f (10%% %.0f, 90%% %.0f)\n",
        ms_since(t_render) / 1e3, stars_snr7[stars_snr7.size() / 2],
        stars_snr7[stars_snr7.size() / 10], stars_snr7[stars_snr7.size() * 9 / 10]);

    // The dark frame: the mean of 16 dark exposures (float).
    image::Image dark(sensor.detector.width_px, sensor.detector.height_px, image::PixelType::kF32);
    constexpr int kDarks = 16;
    for (int k = 0; k < kDarks; ++k) {
      sim::ExposureSpec e;
      e.exposure_s = sensor.exposure_s;
      e.seed = 1000003u + static_cast<std::uint64_t>(k);
      const image::Image d = render_with_hot(sensor, hot, {}, e);
      for (int y = 0; y < d.height_px(); ++y) {
        for (int x = 0; x < d.width_px(); ++x) {
          dark.at<float>(y, x) += static_cast<float>(d.at<std::uint8_t>(y, x)) / kDarks;
        }
      }
    }
    const image::CalibrationFrameInput dark_in{image::view_of(dark), 32,
                                               "rendered master dark (16 frames)"};
    const auto dark_flat =
        std::make_shared<const image::DarkFlat>(image::make_dark_flat(&dark_in, nullptr));

    const solve::ModelInUse model{std::make_shared<const calib::SensorModel>(sensor.true_model()),
                                  "truth"};
    // `startrack solve`'s defaults (core/solve/solver_settings.hpp), no tracking: every frame
    // lost-in-space (the pointings are independent).
    const solve::SolverOptions options = solve::to_options(solve::SolverSettings{}, false);

    struct Mode {
      const char* label;
      bool dark;
      int map;  // 0 none, 1 learned over the batch first, 2 learned while solving
    };
    const Mode modes[] = {{"no correction", false, 0},
                          {"dark frame (--dark)", true, 0},
                          {"map learned over the batch (first pass)", false, 1},
                          {"map learned while solving (daemon rule)", false, 2},
                          {"dark frame + map over the batch", true, 1}};
    int interior_hot = 0;
    std::vector<image::PixelIndex> hot_positions = sim::hot_pixel_positions(sensor.detector);
    for (const HotPixel& h : hot) hot_positions.push_back({h.x, h.y});
    for (const image::PixelIndex& h : hot_positions) {
      interior_hot += h.x > 0 && h.y > 0 && h.x < sensor.detector.width_px - 1 &&
                      h.y < sensor.detector.height_px - 1;
    }
    for (const Mode& m : modes) {
      solve::SolveSession session(db, options, model);
      if (m.dark) session.set_dark_flat(dark_flat);
      if (m.map == 1) {
        solve::FixedPatternLearning apply_only;
        apply_only.learn = false;
        apply_only.map.time_constant_frames = std::clamp(frames, 3, 16);  // as the CLI
        session.enable_fixed_pattern(apply_only);
        for (const Frame& f : batch) session.learn_fixed_pattern(image::view_of(f.pixels), 8);
      } else if (m.map == 2) {
        // The daemon's rule with every frame eligible (learn_every_frames 1) and the sky
        // moving between frames (independent pointings).
        solve::FixedPatternLearning running;  // learn, learn_every_frames 1, min_motion_px 3
        session.enable_fixed_pattern(running);
      }
      Tally tally;
      for (std::size_t k = 0; k < batch.size(); ++k) {
        const auto t0 = std::chrono::steady_clock::now();
        const solve::SessionResult r = session.solve(image::view_of(batch[k].pixels), 8, k,
                                                     std::nullopt, solve::FrameConditions{});
        tally.add(r.solution, batch[k].truth, ms_since(t0));
      }
      tally.masked = session.fixed_pattern_flagged();
      tally.print(m.label);
      std::fflush(stdout);
    }
    std::printf("  (hot pixels off the border: %d; 'masked' = pixels the map flags at the end)\n",
                interior_hot);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_pixel_correction: %s\n", e.what());
    return 2;
  }
  return 0;
}
