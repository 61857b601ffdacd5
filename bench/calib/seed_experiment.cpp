// seed_experiment: the seed's calibration experiment (Tang, Li, Xu 2015) simulated and
// reproduced, then done rigorously (issue 5, docs/calibration.md).
//
//   2 deg x 2 deg, 1024^2 px, ~7"/px (config/sensors/seed-2deg.yaml), E 121 23'40"
//   N 38 31'20", 2013-12-14 12:00 UTC (20:00 zone time), leveled north-aligned base, upper
//   channel at the zenith, ~20 stars, a physical true sensor with distortion and a few
//   arcminutes of installation error, refraction from the weather.
//
// MEASURED STARS = the simulator's exact truth positions (core/sim compute_scene) plus
// Gaussian centroid noise of 0.1 px: no image rendering, no extraction, no identification
// (they are tested elsewhere). Reference directions: observed places from core/astro with the
// weather given to the fit (refraction on or off).
//
// Usage: seed_experiment [--catalog FILE.stcat] [--frames N] [--seed S] [--write-frames F.json]
//   Without --catalog (or when the file does not exist) the synthetic sky of core/sim is used.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "core/attitude/apparent_directions.hpp"
#include "core/calib/calibration_data.hpp"
#include "core/calib/frames_json.hpp"
#include "core/calib/multi_frame_fit.hpp"
#include "core/calib/single_frame_fit.hpp"
#include "core/calib/validation.hpp"
#include "core/catalog/star_catalog.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/sim/sky_scene.hpp"
#include "core/sim/synthetic_sky.hpp"
#include "tests/accuracy/calib/seed_scenario.hpp"

using namespace startrack;

namespace {

constexpr double kCentroidSigmaPx = 0.1;

sim::SensorDescription seed_sensor(double design_tilt_rad) {
  return calib::seed::seed_sensor(design_tilt_rad, 10.5);  // the limit is tuned below
}

using calib::seed::design_model;

struct Experiment {
  sim::StarSource stars;
  std::string sky_name;
  astro::Site site;
  astro::Weather weather;  // the real weather (the simulation's refraction)
  std::mt19937_64 rng{1};
};

// One frame: simulate truth at `utc`, add centroid noise, compute references with
// `fit_weather` (tests/accuracy/calib/seed_scenario.hpp).
calib::CalibrationFrame make_frame(Experiment& e, const sim::SensorDescription& sensor,
                                   astro::TwoPartJd utc, const astro::Weather& fit_weather,
                                   const std::string& name, sim::SceneTruth* truth_out = nullptr) {
  return calib::seed::leading_frame(e.stars, sensor,
                                    {e.site, utc, e.weather, fit_weather, kCentroidSigmaPx, name},
                                    e.rng, truth_out);
}

// An optical-mode frame: arbitrary ICRS pointing at `utc`, stars' apparent places (GCRS axes).
calib::CalibrationFrame make_optical_frame(Experiment& e, const sim::SensorDescription& sensor,
                                           astro::TwoPartJd utc, const frames::SkyPointing& sky,
                                           const std::string& name) {
  sim::IcrsPointing pointing;
  pointing.sky = sky;
  pointing.utc = utc;
  sim::SceneSpec spec;
  spec.pointing = pointing;
  const sim::SceneTruth truth = sim::compute_scene(sensor, spec, e.stars);
  const std::map<std::uint32_t, sim::SkyStar> by_id =
      calib::seed::stars_about_centre(e.stars, sensor, truth);
  const attitude::ApparentDirections apparent(astro::time_scales_from_utc(utc, 0.0, "DUT1"));
  calib::CalibrationFrame f;
  f.name = name;
  f.reference_frame = calib::ReferenceFrame::kGcrsApparent;
  f.utc = utc;
  std::normal_distribution<double> noise(0.0, kCentroidSigmaPx);
  for (const sim::TruthStar& t : truth.stars) {
    if (!t.on_detector) continue;
    const auto it = by_id.find(t.id);
    if (it == by_id.end()) continue;
    calib::MatchedStar m;
    m.catalog_id = t.id;
    m.vmag = t.vmag;
    m.x_px = t.x_px + noise(e.rng);
    m.y_px = t.y_px + noise(e.rng);
    m.sigma_px = kCentroidSigmaPx;
    m.reference_unit = apparent.apparent(it->second.astrometry);
    f.stars.push_back(m);
  }
  return f;
}

void print_table1(const char* label, const calib::Table1Statistics& t) {
  std::printf(
      "  %-34s n=%3d  RA: max %5.2f\" mean|.| %5.2f\" rms %5.2f\"   Dec: max %5.2f\" "
      "mean|.| %5.2f\" rms %5.2f\"   sigma_s(eq.10) %5.2f\"  true(dRA cosDec) %5.2f\"\n",
      label, t.count, t.ra.largest_abs_arcsec, t.ra.mean_abs_arcsec, t.ra.rms_arcsec,
      t.dec.largest_abs_arcsec, t.dec.mean_abs_arcsec, t.dec.rms_arcsec, t.total_sigma_arcsec,
      t.total_true_rms_arcsec);
}

std::vector<calib::StarComparison> compare_all(std::span<const calib::CalibrationFrame> frames,
                                               const calib::SensorModel& model) {
  std::vector<calib::StarComparison> all;
  for (const auto& f : frames) {
    const auto c = calib::compare_frame(f, model, Eigen::Matrix3d::Identity());
    all.insert(all.end(), c.begin(), c.end());
  }
  return all;
}

astro::TwoPartJd utc_at(double hours_after_12) {
  return calib::seed::seed_utc(hours_after_12);
}

struct ChannelResult {
  calib::MultiFrameResult fit;
  calib::Table1Statistics out_of_sample;
  calib::ModelError model_error;
  calib::InstallationAngles install_error;  // fitted relative to truth
  Eigen::Matrix3d install_cov;
};

// Leading-mode multi-frame physical fit on `train`, scored on `test`.
ChannelResult run_channel(Experiment& e, const sim::SensorDescription& sensor, double tilt_rad,
                          const std::vector<calib::CalibrationFrame>& train,
                          const std::vector<calib::CalibrationFrame>& test) {
  calib::MultiFrameOptions o;
  o.mode = calib::CalibrationMode::kLeading;
  o.initial = design_model(sensor, tilt_rad);
  ChannelResult r{calib::fit_multi_frame(train, o), {}, {}, {}, Eigen::Matrix3d::Zero()};
  (void)e;
  const auto oos = compare_all(test, r.fit.model);
  r.out_of_sample = calib::table1_statistics(oos);
  r.model_error = calib::model_error_over_field(r.fit.model, sensor.true_model());
  r.install_error = calib::installation_difference(r.fit.model, sensor.true_model());
  if (r.fit.covariance_ok)
    r.install_cov = calib::installation_covariance(r.fit.model, r.fit.covariance);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::optional<std::filesystem::path> catalog_path;
    int total_frames = 144;
    std::uint64_t seed = 1;
    std::optional<std::filesystem::path> write_frames;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--catalog" && i + 1 < argc) {
        catalog_path = argv[++i];
      } else if (a == "--frames" && i + 1 < argc) {
        total_frames = std::max(8, std::atoi(argv[++i]));
      } else if (a == "--write-frames" && i + 1 < argc) {
        write_frames = argv[++i];
      } else if (a == "--seed" && i + 1 < argc) {
        seed = std::strtoull(argv[++i], nullptr, 10);
      } else {
        std::fprintf(stderr,
                     "usage: seed_experiment [--catalog FILE.stcat] [--frames N] [--seed S] "
                     "[--write-frames FILE.json]\n");
        return 2;
      }
    }
    Experiment e;
    e.rng.seed(seed);
    e.site = calib::seed::seed_site();
    e.weather = {1013.0, 0.0, 0.6, 0.55};  // a December night at sea level
    std::unique_ptr<catalog::StarCatalog> cat;
    if (catalog_path && std::filesystem::exists(*catalog_path)) {
      cat = std::make_unique<catalog::StarCatalog>(catalog::StarCatalog::open(*catalog_path));
      e.sky_name = "catalog " + catalog_path->string();
      const catalog::StarCatalog* c = cat.get();
      e.stars = [c](const Eigen::Vector3d& centre, double radius, double mag) {
        std::vector<std::uint32_t> idx;
        c->cone(centre, radius, mag, idx);
        std::vector<sim::SkyStar> out;
        for (std::uint32_t k : idx) {
          const auto& s = (*c)[k];
          out.push_back({s.id, static_cast<double>(s.vmag), catalog::to_astrometry(s)});
        }
        return out;
      };
    } else {
      e.sky_name = "synthetic sky (core/sim synthetic_sky, 60 stars/deg^2 V 4-10.5)";
      e.stars = sim::synthetic_sky({});
    }
    const astro::Weather no_refraction{0.0, 0.0, 0.6, 0.55};

    sim::SensorDescription sensor = seed_sensor(0.0);
    const double plate_scale = sensor.plate_scale_arcsec_per_px();
    const double floor_axis = kCentroidSigmaPx * plate_scale;
    // Magnitude limit for about 20 stars per frame on average over the night.
    for (double lim = 4.0; lim <= 10.5; lim += 0.1) {
      sensor.optics.magnitude_limit = lim;
      std::size_t n = 0;
      for (int k = 0; k < 12; ++k) {
        n += make_frame(e, sensor, utc_at(-3.0 + k), e.weather, "probe").stars.size();
      }
      if (n >= 12 * 20) break;
    }
    std::printf("seed_experiment: the seed's calibration (Tang, Li, Xu 2015) simulated\n");
    std::printf("  sky: %s; magnitude limit V <= %.1f (about 20 stars per frame over the night)\n",
                e.sky_name.c_str(), sensor.optics.magnitude_limit);
    std::printf(
        "  measured stars = simulator truth positions + Gaussian centroid noise %.1f px "
        "(no rendering/extraction)\n",
        kCentroidSigmaPx);
    std::printf(
        "  site E 121 23'40\" N 38 31'20\", 2013-12-14 12:00 UTC, leveled north-aligned "
        "base, weather %.0f hPa %.0f C\n",
        e.weather.pressure_hpa, e.weather.temperature_c);
    std::printf(
        "  plate scale %.3f\"/px; NOISE FLOOR %.3f\" per axis (%.1f px x plate scale), "
        "%.3f\" total\n",
        plate_scale, floor_axis, kCentroidSigmaPx, std::sqrt(2.0) * floor_axis);
    const calib::SensorModel truth = sensor.true_model();
    const calib::SensorModel design = design_model(sensor, 0.0);
    const auto true_install = calib::installation_difference(truth, design);
    std::printf(
        "  true installation vs design: tilt_x %.2f\" tilt_y %.2f\" roll %.2f\"; true k1 "
        "2.0, f +0.08%%\n\n",
        rad_to_arcsec(true_install.tilt_x_rad), rad_to_arcsec(true_install.tilt_y_rad),
        rad_to_arcsec(true_install.roll_rad));

    // ---- 1. The seed's single frame ----------------------------------------------------
    sim::SceneTruth truth0;
    const calib::CalibrationFrame f0 =
        make_frame(e, sensor, utc_at(0.0), e.weather, "seed frame", &truth0);
    std::vector<calib::CalibrationFrame> later;  // other frames for out-of-sample scoring
    for (int k = 1; k <= 6; ++k)
      later.push_back(make_frame(e, sensor, utc_at(0.25 * k), e.weather, "later"));
    std::printf("1. SINGLE FRAME, as the seed (%zu stars, 12:00 UTC)\n", f0.stars.size());
    {
      // 1a. optical: eq. 2 about the star nearest the centre, eq. 4 iteration.
      for (auto type : {calib::SensorModelType::kAffine6, calib::SensorModelType::kPoly14}) {
        const calib::SeedFitResult fit =
            calib::seed_single_frame_fit(f0, sensor.nominal_geometry(), {type, 1e-10, 30});
        std::vector<calib::StarComparison> in, loo;
        for (const auto& s : f0.stars) {
          in.push_back(calib::compare_directions(
              s.catalog_id, s.vmag, calib::seed_calibrated_direction(fit, {s.x_px, s.y_px}),
              calib::equatorial_reference(f0, s)));
        }
        for (std::size_t h = 0; h < f0.stars.size(); ++h) {
          std::vector<std::size_t> use;
          for (std::size_t k = 0; k < f0.stars.size(); ++k)
            if (k != h) use.push_back(k);
          const auto fh =
              calib::seed_single_frame_fit(f0, sensor.nominal_geometry(), {type, 1e-10, 30}, use);
          const auto& s = f0.stars[h];
          loo.push_back(calib::compare_directions(
              s.catalog_id, s.vmag, calib::seed_calibrated_direction(fh, {s.x_px, s.y_px}),
              calib::equatorial_reference(f0, s)));
        }
        std::printf(
            " 1a. optical %s, boresight iteration (eq. 4): %d fits, last |(c,f)| %.1e rad, "
            "observed RA/Dec\n",
            calib::to_string(type), fit.iterations, fit.last_shift_rad);
        print_table1("IN-SAMPLE (all stars fitted)", calib::table1_statistics(in));
        print_table1("OUT-OF-SAMPLE (leave-one-out)", calib::table1_statistics(loo));
        for (const auto& w : fit.diagnostics.warnings) std::printf("    warning: %s\n", w.c_str());
      }
      // 1b. leading building: zenith tangent frame, poly14 = pixel -> base.
      const auto lead = calib::leading_single_frame_fit(f0, sensor.nominal_geometry(),
                                                        calib::SensorModelType::kPoly14);
      std::vector<calib::StarComparison> loo;
      for (std::size_t h = 0; h < f0.stars.size(); ++h) {
        std::vector<std::size_t> use;
        for (std::size_t k = 0; k < f0.stars.size(); ++k)
          if (k != h) use.push_back(k);
        const auto fh = calib::leading_single_frame_fit(f0, sensor.nominal_geometry(),
                                                        calib::SensorModelType::kPoly14, use);
        const std::vector<std::size_t> one = {h};
        const auto c = calib::compare_frame(f0, fh.model, Eigen::Matrix3d::Identity(), one);
        loo.insert(loo.end(), c.begin(), c.end());
      }
      std::printf(
          " 1b. leading building poly14 (seed eq. 9) on the zenith frame, observed RA/Dec "
          "(the seed's Table 1)\n");
      print_table1("IN-SAMPLE (the seed's figure)",
                   calib::table1_statistics(compare_all({&f0, 1}, lead.model)));
      print_table1("OUT-OF-SAMPLE (leave-one-out)", calib::table1_statistics(loo));
      print_table1("OUT-OF-SAMPLE (6 later frames)",
                   calib::table1_statistics(compare_all(later, lead.model)));
      const auto me = calib::model_error_over_field(lead.model, truth);
      std::printf(
          "  MODEL ERROR vs truth over a 33x33 grid: rms %.2f\" max %.2f\"   (seed: 1.4\" / 1.1\" "
          "rms, 1.8\" total, in-sample)\n",
          me.rms_arcsec, me.max_arcsec);
      for (const auto& w : lead.diagnostics.warnings) std::printf("    warning: %s\n", w.c_str());
    }

    // ---- 2. Many frames, physical model ---------------------------------------------------
    std::vector<calib::CalibrationFrame> train, test;
    for (int k = 0; k < total_frames; ++k) {
      // Evenly from 09:00 to 21:00 UTC (17:00-05:00 zone time; 5 min apart by default): the
      // sky drifts 1.2 deg in 5 min, so each frame sees the stars at new places, often new stars.
      auto f = make_frame(e, sensor, utc_at(-3.0 + 12.0 * k / total_frames), e.weather,
                          "frame " + std::to_string(k));
      (k % 4 == 3 ? test : train).push_back(std::move(f));
    }
    if (write_frames) {
      // The zenith channel's frames (refraction on) as a calibration-frames document for
      // `startrack calibrate`, with the design model as the start.
      calib::FramesDocument doc{sensor.nominal_geometry(), design_model(sensor, 0.0), {}};
      for (int k = 0; k < total_frames; ++k) {
        doc.frames.push_back(make_frame(e, sensor, utc_at(-3.0 + 12.0 * k / total_frames),
                                        e.weather, "sim frame " + std::to_string(k)));
      }
      std::ofstream out(*write_frames);
      out << calib::to_json(doc).dump(1) << "\n";
      if (!out) throw InputError("cannot write " + write_frames->string());
      std::printf("  (wrote %d frames to %s)\n", total_frames, write_frames->c_str());
    }
    std::size_t train_stars = 0;
    for (const auto& f : train) train_stars += f.stars.size();
    std::printf(
        "\n2. MANY FRAMES, leading mode, physical model (Ceres, Huber, outlier rejection): "
        "%zu frames (%zu stars) fitted, %zu frames held out\n",
        train.size(), train_stars, test.size());
    const ChannelResult main = run_channel(e, sensor, 0.0, train, test);
    print_table1("IN-SAMPLE", calib::table1_statistics(compare_all(train, main.fit.model)));
    print_table1("OUT-OF-SAMPLE (held-out frames)", main.out_of_sample);
    std::printf(
        "  out-of-sample total (dRA cosDec, dDec) %.3f\" vs noise floor %.3f\": ratio %.3f "
        "(target <= 1.10)\n",
        main.out_of_sample.total_true_rms_arcsec, std::sqrt(2.0) * floor_axis,
        main.out_of_sample.total_true_rms_arcsec / (std::sqrt(2.0) * floor_axis));
    std::printf(
        "  MODEL ERROR vs truth over the field: rms %.3f\" max %.3f\" (target <= 0.2\" rms)\n",
        main.model_error.rms_arcsec, main.model_error.max_arcsec);
    std::printf(
        "  fit: %d stars used, %d outliers rejected, rms %.4f px, chi2/dof %.3f, %d solver "
        "iterations\n",
        main.fit.stars_used, main.fit.outliers_rejected, main.fit.rms_px,
        main.fit.chi_square / main.fit.degrees_of_freedom, main.fit.solver_iterations);
    const auto fit_install = calib::installation_difference(main.fit.model, design);
    std::printf(
        "  INSTALLATION (centre ray vs design) fitted: tilt_x %.2f\" tilt_y %.2f\" roll %.2f\"\n",
        rad_to_arcsec(fit_install.tilt_x_rad), rad_to_arcsec(fit_install.tilt_y_rad),
        rad_to_arcsec(fit_install.roll_rad));
    std::printf(
        "  installation error (fitted - truth): tilt_x %+.3f\" (sigma %.3f\") tilt_y %+.3f\" "
        "(sigma %.3f\") [target 1\"]; roll %+.2f\" (sigma %.2f\", %.1f sigma) [target 3 sigma]\n",
        rad_to_arcsec(main.install_error.tilt_x_rad),
        rad_to_arcsec(std::sqrt(main.install_cov(0, 0))),
        rad_to_arcsec(main.install_error.tilt_y_rad),
        rad_to_arcsec(std::sqrt(main.install_cov(1, 1))),
        rad_to_arcsec(main.install_error.roll_rad),
        rad_to_arcsec(std::sqrt(main.install_cov(2, 2))),
        std::fabs(main.install_error.roll_rad) / std::sqrt(main.install_cov(2, 2)));
    for (const auto& w : main.fit.warnings) std::printf("    warning: %s\n", w.c_str());

    std::printf(
        "\n  frames needed (first N training frames; out-of-sample on the held-out frames):\n");
    std::printf("     N  stars  roll sigma  |roll err|  |tilt err|  model err  oos total\n");
    int frames_for_2arcsec = -1;
    for (int n : {1, 2, 3, 5, 10, 20, 30, 40, static_cast<int>(train.size())}) {
      if (n > static_cast<int>(train.size())) continue;
      const std::vector<calib::CalibrationFrame> sub(train.begin(), train.begin() + n);
      std::size_t ns = 0;
      for (const auto& f : sub) ns += f.stars.size();
      try {
        const ChannelResult r = run_channel(e, sensor, 0.0, sub, test);
        const double roll_sigma = rad_to_arcsec(std::sqrt(r.install_cov(2, 2)));
        if (frames_for_2arcsec < 0 && r.fit.covariance_ok && roll_sigma < 2.0)
          frames_for_2arcsec = n;
        std::printf(
            "  %4d  %5zu  %9.2f\"  %9.2f\"  %9.3f\"  %8.3f\"  %8.3f\"%s\n", n, ns, roll_sigma,
            std::fabs(rad_to_arcsec(r.install_error.roll_rad)),
            rad_to_arcsec(std::hypot(r.install_error.tilt_x_rad, r.install_error.tilt_y_rad)),
            r.model_error.rms_arcsec, r.out_of_sample.total_true_rms_arcsec,
            r.fit.warnings.empty() ? "" : "  (warnings: not observable)");
      } catch (const InputError& err) {
        std::printf("  %4d  %5zu  error: %s\n", n, ns, err.what());
      }
    }
    if (frames_for_2arcsec > 0) {
      std::printf("  => rotation about the boresight under 2\" (1 sigma) from N = %d frames\n",
                  frames_for_2arcsec);
    } else {
      const double s_all = rad_to_arcsec(std::sqrt(main.install_cov(2, 2)));
      std::printf(
          "  => rotation about the boresight not under 2\" with %zu frames; sigma ~ 1/sqrt(N) "
          "extrapolates to N = %.0f frames\n",
          train.size(),
          std::ceil(static_cast<double>(train.size()) * (s_all / 2.0) * (s_all / 2.0)));
    }

    // ---- 3. Refraction, and channels off the zenith ---------------------------------------
    std::printf(
        "\n3. REFRACTION (on in the simulation, %.0f hPa %.0f C) and channels off the zenith "
        "(same base), physical, %zu frames\n",
        e.weather.pressure_hpa, e.weather.temperature_c, train.size());
    std::printf(
        "  channel  fit refraction  oos total  model err  tilt err (x, y)        roll err\n");
    for (double zd_deg : {0.0, 10.0, 30.0}) {
      const double tilt = deg_to_rad(zd_deg);
      const sim::SensorDescription ch = seed_sensor(tilt);
      ch.validate("channel");
      for (bool on : {false, true}) {
        std::vector<calib::CalibrationFrame> tr, te;
        for (int k = 0; k < total_frames; ++k) {
          auto f = make_frame(e, ch, utc_at(-3.0 + 12.0 * k / total_frames),
                              on ? e.weather : no_refraction, "frame " + std::to_string(k));
          (k % 4 == 3 ? te : tr).push_back(std::move(f));
        }
        const ChannelResult r = run_channel(e, ch, tilt, tr, te);
        std::printf("  z=%4.0f deg  %-14s %8.3f\"  %8.3f\"  %+8.2f\" %+8.2f\"   %+7.2f\"\n", zd_deg,
                    on ? "on (weather)" : "OFF", r.out_of_sample.total_true_rms_arcsec,
                    r.model_error.rms_arcsec, rad_to_arcsec(r.install_error.tilt_x_rad),
                    rad_to_arcsec(r.install_error.tilt_y_rad),
                    rad_to_arcsec(r.install_error.roll_rad));
      }
    }
    std::printf(
        "  (refraction off in the fit: the mean refraction of the field goes into the tilt, its\n"
        "   gradient into the focal lengths; the residuals barely show it, the model error and\n"
        "   installation angles do)\n");
    // ---- 4. Optical mode: arbitrary pointings, attitude per frame --------------------------
    {
      std::uniform_real_distribution<double> u(0.0, 1.0);
      std::vector<calib::CalibrationFrame> tr, te;
      for (int k = 0; k < total_frames; ++k) {
        const frames::SkyPointing sky{kTwoPi * u(e.rng), std::asin(2.0 * u(e.rng) - 1.0),
                                      kTwoPi * u(e.rng)};
        auto f = make_optical_frame(e, sensor, utc_at(0.0), sky, "optical " + std::to_string(k));
        (k % 4 == 3 ? te : tr).push_back(std::move(f));
      }
      calib::MultiFrameOptions o;
      o.mode = calib::CalibrationMode::kOptical;
      o.initial = design_model(sensor, 0.0);
      const calib::MultiFrameResult r = calib::fit_multi_frame(tr, o);
      std::vector<calib::StarComparison> in, oos;
      for (std::size_t k = 0; k < tr.size(); ++k) {
        if (!r.frames[k].used) continue;
        const auto c = calib::compare_frame(tr[k], r.model, r.frames[k].base_from_reference);
        in.insert(in.end(), c.begin(), c.end());
      }
      for (const auto& f : te) {
        if (f.stars.size() < 3) continue;
        const auto c = calib::compare_frame(f, r.model, calib::solve_frame_attitude(f, r.model));
        oos.insert(oos.end(), c.begin(), c.end());
      }
      std::printf(
          "\n4. OPTICAL MODE, arbitrary pointings (apparent places, attitude per frame, gauge: "
          "model rotation held): %zu frames fitted, %zu held out\n",
          tr.size(), te.size());
      print_table1("IN-SAMPLE", calib::table1_statistics(in));
      print_table1("OUT-OF-SAMPLE (held-out frames*)", calib::table1_statistics(oos));
      std::printf(
          "  (* their attitude is solved from their own stars with the calibrated model)\n");
      const auto me = calib::model_error_over_field(r.model, truth, 33, true);
      std::printf(
          "  MODEL ERROR vs truth (common rotation removed): rms %.3f\" max %.3f\"; %d stars, "
          "%d outliers rejected, %zu warnings\n",
          me.rms_arcsec, me.max_arcsec, r.stars_used, r.outliers_rejected, r.warnings.size());
      for (const auto& w : r.warnings) std::printf("    warning: %s\n", w.c_str());
    }
    return 0;
  } catch (const std::exception& err) {
    std::fprintf(stderr, "seed_experiment: %s\n", err.what());
    return 1;
  }
}
