// head_set_calibration: the joint calibration of two heads on one base (issue 16 item 3,
// docs/calibration.md "Several heads: the set calibration") on RENDERED frames.
//
// Two heads of the seed's sensor (config/sensors/seed-2deg.yaml: 2 deg, 1024^2, V <= 10.5)
// on one base with one truth: head A at the zenith, head B at 45 deg elevation (the seed's
// arrangement; --apart: B at the horizon, 90 deg apart). Each head's TRUE installation is its
// nominal one times a known misalignment of a few arcminutes (sim::SensorDescription::
// base_from_head), each true lens has its own known errors (fx, fy, principal point, k1, p1,
// p2; the detector rotation is zero: the installation carries it). Per epoch, the base at a
// random inertial attitude; both heads imaged at the same instant (core/sim SkySequence,
// static profile: apparent places), stars extracted (core/image extract_stars) and matched to
// the truth by position (< 1.5 px; identification is tested elsewhere), references = the
// stars' apparent directions, sigma = the extractor's per-star fit error.
//
// Calibration: run_head_set_calibration (core/calib/head_set_fit.hpp) from the NOMINAL lens
// and installation, every --holdout-th epoch held out. Reported:
//   - the relative alignment of B to A (centre-ray frames) against the truth, per axis, with
//     the fit's 1-sigma and z; PASS when |z| <= 3 and |error| <= 0.5" on every axis;
//   - the held-out fused error: the held-out epochs fused (core/attitude/fusion fuse_heads)
//     through the calibrated models and installations (with the installation covariance),
//     per base axis against the truth; the NOISE FLOOR is the same frames' stars fused
//     through the TRUE models and installations (a perfect-model solve: its error is the
//     noise alone, and its star covariance the Cramer-Rao bound of the stars' noise), both
//     as RMS over the held-out epochs and as the RMS of the predicted 1-sigma; PASS when the
//     calibrated RMS per axis is within 20 % + the floor's own sampling spread of the floor;
//     and the same through the nominal models (what the calibration removes).
//
// Usage: head_set_calibration [--sensor config/sensors/seed-2deg.yaml] [--epochs 60]
//                             [--holdout 3] [--seed 1] [--apart] [--record OUT.json]

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "adapters/sim_output/sensor_file.hpp"
#include "core/astro/posix_time.hpp"
#include "core/astro/time_scales.hpp"
#include "core/attitude/fusion.hpp"
#include "core/attitude/mounting.hpp"
#include "core/attitude/wahba.hpp"
#include "core/calib/head_set_fit.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/image/extract.hpp"
#include "core/image/image.hpp"
#include "core/sim/sky_sequence.hpp"
#include "core/sim/synthetic_sky.hpp"

using namespace startrack;

namespace {

struct Options {
  std::string sensor = "config/sensors/seed-2deg.yaml";
  int epochs = 60;
  std::size_t holdout = 3;
  std::uint64_t seed = 1;
  bool apart = false;
  std::string record;
};

Eigen::Matrix3d small_rotation(double x_arcsec, double y_arcsec, double z_arcsec) {
  const Eigen::Vector3d v(arcsec_to_rad(x_arcsec), arcsec_to_rad(y_arcsec),
                          arcsec_to_rad(z_arcsec));
  return Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix();
}

struct Head {
  std::string id;
  sim::SensorDescription sensor;  // the TRUE sensor (model, mounting)
  Eigen::Matrix3d nominal_base_from_head;
};

// One head's frame at one epoch: rendered, extracted, matched to the truth.
calib::CalibrationFrame head_frame(const Head& head, const sim::StarSource& stars,
                                   const frames::SkyPointing& base, std::int64_t utc_ns,
                                   std::uint64_t seed, const std::string& name) {
  sim::SequenceSpec spec;
  spec.motion.profile = sim::MotionProfile::kStatic;
  spec.motion.ra_rad = base.ra_rad;
  spec.motion.dec_rad = base.dec_rad;
  spec.motion.roll_rad = base.roll_rad;
  spec.epoch_utc_ns = utc_ns;
  spec.seed = seed;
  const sim::SkySequence sequence(head.sensor, stars, spec);
  const sim::SequenceFrame f = sequence.render(0, utc_ns, head.sensor.exposure_s);
  image::ExtractOptions eo;
  eo.bit_depth = f.bit_depth;
  const image::ExtractionResult ex = image::extract_stars(image::view_of(f.pixels), eo);
  calib::CalibrationFrame frame;
  frame.name = name;
  frame.reference_frame = calib::ReferenceFrame::kGcrsApparent;
  frame.utc = f.scene.utc;
  for (const sim::TruthStar& t : f.scene.stars) {
    if (!t.rendered || !t.on_detector) continue;
    const image::Star* best = nullptr;
    double best_d = 1.5;
    for (const image::Star& s : ex.stars) {
      const double d = std::hypot(s.x_px - t.x_px, s.y_px - t.y_px);
      if (d < best_d) {
        best_d = d;
        best = &s;
      }
    }
    if (!best || !(best->x_err_px > 0.0)) continue;
    calib::MatchedStar m;
    m.catalog_id = t.id;
    m.vmag = t.vmag;
    m.x_px = best->x_px;
    m.y_px = best->y_px;
    m.sigma_px = std::max(0.5 * (best->x_err_px + best->y_err_px), 0.01);
    m.reference_unit =
        Eigen::Vector3d(std::cos(t.dec_rad) * std::cos(t.ra_rad),
                        std::cos(t.dec_rad) * std::sin(t.ra_rad), std::sin(t.dec_rad));
    frame.stars.push_back(m);
  }
  return frame;
}

attitude::HeadObservation observation(const calib::CalibrationFrame& frame,
                                      const calib::SensorModel& model,
                                      const Eigen::Matrix3d& base_from_head,
                                      const Eigen::Matrix3d& installation_cov_base,
                                      std::int64_t utc_ns, const std::string& id) {
  attitude::HeadObservation o;
  o.head = id;
  o.base_from_head = base_from_head;
  o.installation_covariance_rad2 = installation_cov_base;
  o.utc_mid_exposure_ns = utc_ns;
  for (const calib::MatchedStar& s : frame.stars) {
    const auto d = model.pixel_to_base_direction({s.x_px, s.y_px});
    if (!d) continue;
    o.stars.push_back(
        {d->normalized(), s.reference_unit, s.sigma_px / model.geometry().focal_length_px});
  }
  return o;
}

double rms(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x * x;
  return v.empty() ? 0.0 : std::sqrt(s / static_cast<double>(v.size()));
}

int run(const Options& opt) {
  const sim::SensorDescription seed = sim_output::load_sensor_description(opt.sensor);
  const calib::NominalGeometry g = seed.nominal_geometry();
  const double f0 = g.focal_length_px;
  // Head A: zenith; head B: 45 deg elevation (or the horizon), azimuth 90 deg.
  const Eigen::Matrix3d nominal_a = Eigen::Matrix3d::Identity();
  frames::MountingAngles mb;
  mb.boresight_elevation_rad = deg_to_rad(opt.apart ? 0.0 : 45.0);
  mb.boresight_azimuth_rad = deg_to_rad(90.0);
  const Eigen::Matrix3d nominal_b = frames::base_from_head_of(mb, "bench head B");
  Head a{"A", seed, nominal_a}, b{"B", seed, nominal_b};
  // Known lens errors (fx, fy, cx, cy, k1, k2, k3, p1, p2, rx, ry, rz) and misalignments.
  a.sensor.true_model_params = {f0 * 1.0008, f0 * 1.0009, 515.3,   508.1, 2.0, 0.0,
                                0.0,         2.0e-5,      -3.0e-5, 0.0,   0.0, 0.0};
  b.sensor.true_model_params = {f0 * 0.9995, f0 * 0.9994, 508.4,  514.0, -1.5, 0.0,
                                0.0,         -1.0e-5,     2.0e-5, 0.0,   0.0,  0.0};
  a.sensor.base_from_head = nominal_a * small_rotation(60.0, -40.0, 90.0);
  b.sensor.base_from_head = nominal_b * small_rotation(-150.0, 100.0, 200.0);
  const std::vector<Head> heads = {a, b};

  sim::SyntheticSkySpec sky;
  sky.stars_per_sq_deg = 15.0;  // ~ the real density to V 10.5 at mid galactic latitudes
  sky.mag_max = seed.optics.magnitude_limit;
  sky.seed = opt.seed;
  const sim::StarSource stars = sim::synthetic_sky(sky);

  std::mt19937_64 rng(opt.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const std::int64_t t0 =
      astro::posix_ns_from_utc(astro::utc_from_calendar(2026, 12, 22, 0, 0, 0.0, "bench"));
  std::vector<calib::HeadSetHead> input(heads.size());
  std::vector<Eigen::Matrix3d> truth_attitude;
  std::vector<std::int64_t> times;
  for (std::size_t h = 0; h < heads.size(); ++h) {
    input[h].id = heads[h].id;
    input[h].nominal_base_from_head = heads[h].nominal_base_from_head;
    input[h].initial = calib::SensorModel::nominal(calib::SensorModelType::kPhysical, g);
  }
  const auto wall0 = std::chrono::steady_clock::now();
  for (int k = 0; k < opt.epochs; ++k) {
    frames::SkyPointing base;
    base.ra_rad = kTwoPi * u(rng);
    base.dec_rad = std::asin(2.0 * u(rng) - 1.0) * 0.8;
    base.roll_rad = kTwoPi * u(rng);
    const std::int64_t t = t0 + static_cast<std::int64_t>(k) * 60'000'000'000LL;
    times.push_back(t);
    for (std::size_t h = 0; h < heads.size(); ++h) {
      input[h].frames.push_back(head_frame(heads[h], stars, base, t,
                                           opt.seed * 1000 + static_cast<std::uint64_t>(k) * 2 + h,
                                           "epoch " + std::to_string(k) + " head " + heads[h].id));
    }
    truth_attitude.push_back(frames::base_from_icrs_of(base));
  }
  const double render_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  calib::HeadSetRunOptions ro;
  ro.set.fit.mode = calib::CalibrationMode::kOptical;
  ro.holdout_every = opt.holdout;
  const auto wall1 = std::chrono::steady_clock::now();
  const calib::HeadSetRun run = calib::run_head_set_calibration(input, ro);
  const double fit_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall1).count();
  const calib::HeadSetFit& fit = run.fit;

  std::printf("head_set_calibration: two heads of %s, %s, %d epochs (%zu fitted, %zu held out)\n",
              seed.name.c_str(),
              opt.apart ? "zenith + horizon (90 deg apart)" : "zenith + 45 deg elevation (seed)",
              opt.epochs, run.fitted.size(), run.held_out.size());
  std::printf("  rendered + extracted in %.1f s, joint fit in %.1f s (shared 2-core machine)\n",
              render_s, fit_s);
  std::printf(
      "  joint fit: %d stars, rms %.4f px, chi2/dof %.3f (%d dof), %d outliers, "
      "covariance %s, converged %s\n",
      fit.stars_used, fit.rms_px, fit.chi_square / std::max(1, fit.degrees_of_freedom),
      fit.degrees_of_freedom, fit.outliers_rejected, fit.covariance_ok ? "ok" : "NOT ok",
      fit.converged ? "yes" : "no");
  for (const std::string& w : fit.warnings) std::printf("  warning: %s\n", w.c_str());
  const std::vector<std::string> names = calib::param_names(calib::SensorModelType::kPhysical);
  for (std::size_t h = 0; h < heads.size(); ++h) {
    const calib::HeadSetHeadFit& hf = fit.heads[h];
    const calib::SensorModel truth = heads[h].sensor.true_model();
    std::printf("  head %s: %d stars, rms %.4f px; lens fitted - true (1-sigma):", hf.id.c_str(),
                hf.stars_used, hf.rms_px);
    for (std::size_t k = 0; k < names.size(); ++k) {
      if (!hf.param_free[k]) continue;
      std::printf(
          " %s %.3g (%.2g)", names[k].c_str(), hf.model.params()[k] - truth.params()[k],
          std::sqrt(std::max(0.0, hf.covariance(static_cast<long>(k), static_cast<long>(k)))));
    }
    const calib::ModelError me = calib::model_error_over_field(hf.model, truth, 33, true);
    std::printf(
        "\n           model error over the field (rotation removed): rms %.3f\" max %.3f\"\n",
        me.rms_arcsec, me.max_arcsec);
  }

  // Relative alignment.
  const Eigen::Matrix3d rel_truth =
      calib::centre_ray_frame(heads[0].sensor.true_model(), heads[0].sensor.base_from_head)
          .transpose() *
      calib::centre_ray_frame(heads[1].sensor.true_model(), heads[1].sensor.base_from_head);
  const Eigen::Matrix3d rel_est = calib::relative_alignment(fit, 0, 1);
  const Eigen::Vector3d err = calib::alignment_error_rad(rel_est, rel_truth);
  const Eigen::Vector3d sig =
      calib::relative_alignment_covariance(fit, 0, 1).diagonal().cwiseMax(0.0).cwiseSqrt();
  const Eigen::Vector3d nominal_err =
      calib::alignment_error_rad(calib::centre_ray_frame(input[0].initial, nominal_a).transpose() *
                                     calib::centre_ray_frame(input[1].initial, nominal_b),
                                 rel_truth);
  bool alignment_pass = fit.covariance_ok;
  std::printf("  relative alignment of B to A (B's centre-ray frame), arcsec:\n");
  const char* axis[3] = {"tilt about x", "tilt about y", "roll about ray"};
  for (int i = 0; i < 3; ++i) {
    const double e = rad_to_arcsec(err[i]), s = rad_to_arcsec(sig[i]);
    const bool ok = std::fabs(e) <= 0.5 && std::fabs(e) <= 3.0 * s;
    alignment_pass = alignment_pass && ok;
    std::printf(
        "    %-15s nominal off by %8.2f; calibrated error %+7.3f, 1-sigma %.3f, z %+5.2f  %s\n",
        axis[i], rad_to_arcsec(nominal_err[i]), e, s, s > 0 ? e / s : 0.0, ok ? "ok" : "FAIL");
  }

  // Held-out fused error: calibrated, perfect model (the floor), nominal. Without an external
  // reference the set's absolute orientation is the reference head's nominal installation
  // (the gauge): its error is removed with the truth (M takes the estimated base into the
  // true one through head A's centre-ray frame); the leading calibration of the set sets it.
  const auto gauge = [&](const calib::SensorModel& model, const Eigen::Matrix3d& base_from_head) {
    return Eigen::Matrix3d(
        calib::centre_ray_frame(heads[0].sensor.true_model(), heads[0].sensor.base_from_head) *
        calib::centre_ray_frame(model, base_from_head).transpose());
  };
  const Eigen::Matrix3d m_cal = gauge(fit.heads[0].model, fit.heads[0].base_from_head);
  const Eigen::Matrix3d m_nom = gauge(input[0].initial, input[0].nominal_base_from_head);
  std::printf(
      "  gauge (reference head A's installation, not observable without an external "
      "reference): %.1f\" (calibrated), %.1f\" (nominal)\n",
      rad_to_arcsec(Eigen::AngleAxisd(m_cal).angle()),
      rad_to_arcsec(Eigen::AngleAxisd(m_nom).angle()));
  std::vector<double> cal[3], floor_err[3], nom[3], floor_sigma[3], cal_sigma[3], calib_term[3];
  double chi2_cal = 0.0;
  int fused = 0;
  for (std::size_t k : run.held_out) {
    std::vector<attitude::HeadObservation> oc, of, on;
    for (std::size_t h = 0; h < heads.size(); ++h) {
      const calib::CalibrationFrame& fr = input[h].frames[k];
      if (fr.stars.size() < 3) continue;
      const calib::HeadSetHeadFit& hf = fit.heads[h];
      const Eigen::Matrix3d c_head =
          fit.correction_covariance.block<3, 3>(static_cast<long>(3 * h), static_cast<long>(3 * h));
      oc.push_back(observation(fr, hf.model, hf.base_from_head,
                               hf.base_from_head * c_head * hf.base_from_head.transpose(), times[k],
                               hf.id));
      of.push_back(observation(fr, heads[h].sensor.true_model(), heads[h].sensor.base_from_head,
                               Eigen::Matrix3d::Zero(), times[k], hf.id));
      on.push_back(observation(fr, input[h].initial, input[h].nominal_base_from_head,
                               Eigen::Matrix3d::Zero(), times[k], hf.id));
    }
    attitude::FusionOptions fo;
    fo.max_residual_ratio = 1e9;  // the nominal lens must fuse too, to be compared
    fo.disagreement_chi2 = 1e12;
    const auto fc = attitude::fuse_heads(oc, times[k], std::nullopt, fo);
    const auto ff = attitude::fuse_heads(of, times[k], std::nullopt, fo);
    const auto fn = attitude::fuse_heads(on, times[k], std::nullopt, fo);
    if (!fc.valid || !ff.valid || !fn.valid || fc.heads_used != 2 || ff.heads_used != 2) continue;
    const Eigen::Vector3d ec =
        attitude::attitude_error_rad(m_cal * fc.base_from_icrs, truth_attitude[k]);
    const Eigen::Vector3d ef = attitude::attitude_error_rad(ff.base_from_icrs, truth_attitude[k]);
    const Eigen::Vector3d en =
        attitude::attitude_error_rad(m_nom * fn.base_from_icrs, truth_attitude[k]);
    chi2_cal += ec.dot(fc.covariance_rad2.inverse() * ec);
    for (int i = 0; i < 3; ++i) {
      cal[i].push_back(rad_to_arcsec(ec[i]));
      floor_err[i].push_back(rad_to_arcsec(ef[i]));
      nom[i].push_back(rad_to_arcsec(en[i]));
      floor_sigma[i].push_back(rad_to_arcsec(std::sqrt(ff.star_covariance_rad2(i, i))));
      cal_sigma[i].push_back(rad_to_arcsec(std::sqrt(fc.covariance_rad2(i, i))));
      calib_term[i].push_back(rad_to_arcsec(
          std::sqrt(std::max(0.0, fc.covariance_rad2(i, i) - fc.star_covariance_rad2(i, i)))));
    }
    ++fused;
  }
  bool fused_pass = fused >= 5;
  std::printf("  held-out fused error over %d epochs, per base axis (RMS, arcsec):\n", fused);
  const char* base_axis[3] = {"x (roll)", "y (pitch)", "z (yaw)"};
  for (int i = 0; i < 3; ++i) {
    const double rc = rms(cal[i]), rf = rms(floor_err[i]), sf = rms(floor_sigma[i]);
    const double sc = rms(calib_term[i]);
    // The floor of a set calibrated from these epochs: the held-out stars' noise (the
    // perfect-model fusion of the same frames; its RMS from n epochs has a relative sampling
    // spread ~ 1/sqrt(2n), hence 20 % + 3 spreads) plus the calibration's own uncertainty
    // propagated into the fused attitude (fuse's J Q J^T of the installation covariance Q of
    // the joint fit: one draw common to all held-out epochs, so up to 3 of its sigmas).
    const double spread = 1.0 / std::sqrt(2.0 * std::max(1, fused));
    const double star_floor = std::max(rf, sf) * (1.2 + 3.0 * spread);
    const double bound = std::hypot(star_floor, 3.0 * sc);
    const bool ok = rc <= bound;
    fused_pass = fused_pass && ok;
    std::printf(
        "    %-10s calibrated %.3f (predicted %.3f) | floor: perfect model %.3f, "
        "Cramer-Rao %.3f; calibration term %.3f; bound %.3f | nominal %.2f  %s\n",
        base_axis[i], rc, rms(cal_sigma[i]), rf, sf, sc, bound, rms(nom[i]), ok ? "ok" : "FAIL");
  }
  const double dof = 3.0 * fused;
  std::printf("  chi-square of the calibrated fused errors: %.1f for %.0f dof (z = %.2f)\n",
              chi2_cal, dof, (chi2_cal - dof) / std::sqrt(2.0 * std::max(1.0, dof)));
  if (!opt.record.empty()) {
    std::ofstream out(opt.record);
    out << calib::head_set_record_json(run, std::chrono::system_clock::now(), "bench").dump(2)
        << "\n";
    std::printf("  set record written to %s\n", opt.record.c_str());
  }
  std::printf("  relative alignment %s; held-out fused error at the floor %s\n",
              alignment_pass ? "PASS" : "FAIL", fused_pass ? "PASS" : "FAIL");
  return alignment_pass && fused_pass ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw InputError(a + " needs a value");
      return argv[++i];
    };
    if (a == "--sensor")
      opt.sensor = next();
    else if (a == "--epochs")
      opt.epochs = std::stoi(next());
    else if (a == "--holdout")
      opt.holdout = static_cast<std::size_t>(std::stoul(next()));
    else if (a == "--seed")
      opt.seed = std::stoull(next());
    else if (a == "--apart")
      opt.apart = true;
    else if (a == "--record")
      opt.record = next();
    else {
      std::fprintf(stderr, "head_set_calibration: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  try {
    return run(opt);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "head_set_calibration: %s\n", e.what());
    return 2;
  }
}
