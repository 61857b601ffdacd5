// fusion_report: accuracy of the fused attitude of two heads of the seed's sensor (issue 16's
// "must show"), on RENDERED frames:
//
//   every head frame is rendered by core/sim (compute_scene + render_scene, the sensor file
//   config/sensors/seed-2deg.yaml: 2 deg, 1024^2, V <= 10.5, PSF, photon, read and dark noise,
//   sky, hot pixels, its true lens model) with the head's mounting on the base
//   (SensorDescription::base_from_head, core/attitude/mounting.hpp), solved by core/solve's
//   FrameSolver (the one solve path, with the solver settings' defaults and the head's true
//   model: a perfect calibration; the frame's time, so apparent places), turned into the
//   fusion's input by solve::head_observation_of and fused by attitude::fuse_heads.
//
// Scenarios (1000 fused frames each by default):
//   perpendicular  head "zenith" (elevation 90 deg) and head "beam" (elevation 0, azimuth
//                  90 deg: starboard), boresights 90 deg apart; a random base attitude
//                  (uniform on the sphere) per frame, both heads exposed at the same instant.
//   seed           the seed's arrangement: "zenith" and "bow45" (elevation 45 deg, azimuth 0).
//   moving         the seed's arrangement on a ship (core/sim/sky_sequence's ship profile:
//                  its truth attitude along the motion), "zenith" at 10 Hz, "bow45" at 5 Hz
//                  exposed 20 ms (--offset-ms) after every second zenith frame; fused at each
//                  bow45 frame with the zenith frame 20 ms older, brought over at the body rate
//                  (a) from tracking: attitude::mean_rate_between over the zenith head's three
//                  latest solutions, the fused one included (its own frames in the base frame,
//                  quadratic: a constant angular acceleration; the rate then shares that
//                  frame's noise, which the fusion's covariance takes as independent), (b) of an
//                  INS: the true mean rate plus 1"/s noise per axis, (c) none: the heads' own
//                  frames (attitude::fuse_head_histories): the zenith head's attitude
//                  interpolated to the bow45 frame through 3 (quadratic) or 4 (cubic) of its
//                  frames around it, at the latency of its next frame(s). The floor: the same
//                  zenith frames fused with a bow45 frame exposed at the same instant (no
//                  alignment), whose fused covariance (star noise only) is the floor's
//                  prediction.
//
// Per scenario: the fused error per base axis (median, p99) against the truth, the chi-square
// of the fused covariance (z = (chi2 - 3N) / sqrt(6N)), each head alone (its roll about its
// boresight, its cross-boresight axes, each base axis), the ratio of a head's roll error to
// the fused error about that head's boresight, and the fused error per base axis against the
// better single head's.
//
// usage: fusion_report [--catalog FILE] [--db FILE] [--sensor FILE] [--frames N]
//                      [--scenario all|perpendicular|seed|moving] [--seed N] [--threads T]
//                      [--offset-ms MS]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Dense>

#include "adapters/sim_output/sensor_file.hpp"
#include "core/astro/posix_time.hpp"
#include "core/astro/time_scales.hpp"
#include "core/attitude/frames.hpp"
#include "core/attitude/fusion.hpp"
#include "core/attitude/mounting.hpp"
#include "core/attitude/wahba.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/image/image_view.hpp"
#include "core/sim/sky_scene.hpp"
#include "core/sim/sky_sequence.hpp"
#include "core/solve/frame_solver.hpp"
#include "core/solve/head_observation.hpp"
#include "core/solve/solver_settings.hpp"

using namespace startrack;

namespace {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const std::size_t j = std::min(v.size() - 1, i + 1);
  return v[i] + (pos - static_cast<double>(i)) * (v[j] - v[i]);
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

struct Head {
  std::string name;
  frames::MountingAngles angles;
  Eigen::Matrix3d base_from_head = Eigen::Matrix3d::Identity();
  sim::SensorDescription sensor;  // the seed's, with this mounting
};

Head make_head(const sim::SensorDescription& seed_sensor, std::string name, double elevation_deg,
               double azimuth_deg) {
  Head h;
  h.name = std::move(name);
  h.angles.boresight_elevation_rad = deg_to_rad(elevation_deg);
  h.angles.boresight_azimuth_rad = deg_to_rad(azimuth_deg);
  h.base_from_head = frames::base_from_head_of(h.angles, "fusion_report head " + h.name);
  h.sensor = seed_sensor;
  h.sensor.base_from_head = h.base_from_head;
  return h;
}

// One head frame: rendered at the base attitude `truth` at `utc_ns`, solved.
struct HeadFrame {
  std::int64_t utc_ns = 0;
  Eigen::Matrix3d truth = Eigen::Matrix3d::Identity();  // base_from_icrs
  solve::FrameSolution solution;
  double t_ms = 0.0;
  std::string error;
};

HeadFrame render_and_solve(const Head& head, const sim::StarSource& stars,
                           const solve::FrameSolver& solver, const Eigen::Matrix3d& truth,
                           std::int64_t utc_ns, std::uint64_t seed) {
  HeadFrame out;
  out.utc_ns = utc_ns;
  out.truth = truth;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    sim::IcrsPointing pointing;
    pointing.sky = frames::sky_pointing_of(truth);
    pointing.utc = astro::utc_from_posix_ns(utc_ns);
    sim::SceneSpec spec;
    spec.pointing = pointing;
    spec.seed = seed;
    const sim::SceneTruth scene = sim::compute_scene(head.sensor, spec, stars);
    const image::Image pixels = sim::render_scene(head.sensor, scene);
    solve::FrameConditions conditions;
    conditions.time = astro::time_scales_from_utc(*scene.utc, scene.dut1_s, "fusion_report");
    out.solution =
        solver.solve(image::view_of(pixels), head.sensor.detector.bit_depth, scene.model(),
                     conditions, static_cast<const solve::FrameSolution*>(nullptr));
  } catch (const std::exception& e) {
    out.error = e.what();
  }
  out.t_ms = ms_since(t0);
  return out;
}

// Runs `job(i)` for i in [0, count) on `threads` threads (results stored by the job).
template <typename Job>
void parallel_for(std::size_t count, int threads, const char* label, const Job& job) {
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex print_mutex;
  const auto start = std::chrono::steady_clock::now();
  auto work = [&] {
    for (;;) {
      const std::size_t i = next++;
      if (i >= count) return;
      job(i);
      const std::size_t d = ++done;
      if (d % 20 == 0 || d == count) {
        std::lock_guard<std::mutex> lock(print_mutex);
        const double s = ms_since(start) / 1000.0;
        std::fprintf(stderr, "\r  [%s] %zu/%zu head frames, %.0f s, %.0f s left   ", label, d,
                     count, s, s / static_cast<double>(d) * static_cast<double>(count - d));
        if (d == count) std::fprintf(stderr, "\n");
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
}

// |error| per axis collections and the chi-square of errors against a covariance.
struct AxisErrors {
  std::vector<double> a[3];  // arcsec
  void add(const Eigen::Vector3d& e_rad) {
    for (int k = 0; k < 3; ++k) a[k].push_back(rad_to_arcsec(std::fabs(e_rad[k])));
  }
  double median(int k) const { return percentile(a[k], 0.5); }
  double p99(int k) const { return percentile(a[k], 0.99); }
};
struct ChiSquare {
  double sum = 0.0;
  int n = 0;
  void add(const Eigen::Vector3d& e, const Eigen::Matrix3d& p) {
    sum += e.dot(p.ldlt().solve(e));
    ++n;
  }
  double z() const { return n > 0 ? (sum - 3.0 * n) / std::sqrt(6.0 * n) : std::nan(""); }
};

// Errors of one head alone in its own axes (cross x, cross y, roll about the boresight) and
// in the base axes.
struct HeadStats {
  AxisErrors own;        // head x, head y, boresight
  AxisErrors base;       // base x, y, z
  AxisErrors fused_own;  // the FUSED error in this head's axes
  ChiSquare chi;
  std::vector<double> sigma_roll_arcsec, sigma_cross_arcsec;
  int solved = 0, used = 0;
  std::vector<std::string> drops;
};

struct Report {
  AxisErrors fused;
  ChiSquare chi;
  std::vector<double> sigma[3];
  std::vector<double> fused_stars;
  int fused_frames = 0, invalid = 0, both = 0;
  std::vector<HeadStats> heads;
};

// Head axes in the base: columns x, y of the head and its boresight (-z of the head).
Eigen::Matrix3d head_axes_in_base(const Eigen::Matrix3d& base_from_head) {
  Eigen::Matrix3d m;
  m.col(0) = base_from_head.col(0);
  m.col(1) = base_from_head.col(1);
  m.col(2) = frames::boresight_in_base(base_from_head);
  return m;
}

// Adds one fused frame to the report: `frames[h]` is head h's frame (nullptr: none), `truth`
// the base attitude at the fusion time.
void account(Report& r, const std::vector<Head>& heads, const std::vector<const HeadFrame*>& frames,
             const attitude::FusedAttitude& fused, const Eigen::Matrix3d& truth) {
  ++r.fused_frames;
  for (std::size_t h = 0; h < heads.size(); ++h) {
    HeadStats& s = r.heads[h];
    const HeadFrame* f = frames[h];
    if (fused.heads[h].outcome == attitude::HeadOutcome::kUsed)
      ++s.used;
    else if (s.drops.size() < 6)
      s.drops.push_back(std::string(attitude::to_string(fused.heads[h].outcome)) + ": " +
                        fused.heads[h].reason);
    if (f == nullptr || !solve::has_attitude(f->solution)) continue;
    ++s.solved;
    // The head alone, in the base frame, against the truth at ITS time.
    const Eigen::Matrix3d own = heads[h].base_from_head * f->solution.base_from_icrs;
    const Eigen::Vector3d e = attitude::attitude_error_rad(own, f->truth);
    const Eigen::Matrix3d p =
        frames::covariance_in_frame(heads[h].base_from_head, f->solution.covariance_rad2);
    const Eigen::Matrix3d axes = head_axes_in_base(heads[h].base_from_head);
    s.own.add(axes.transpose() * e);
    s.base.add(e);
    s.chi.add(e, p);
    s.sigma_roll_arcsec.push_back(rad_to_arcsec(std::sqrt(axes.col(2).dot(p * axes.col(2)))));
    s.sigma_cross_arcsec.push_back(rad_to_arcsec(std::sqrt(axes.col(0).dot(p * axes.col(0)))));
  }
  if (!fused.valid) {
    ++r.invalid;
    return;
  }
  r.both += fused.heads_used == static_cast<int>(heads.size());
  const Eigen::Vector3d e = attitude::attitude_error_rad(fused.base_from_icrs, truth);
  r.fused.add(e);
  r.chi.add(e, fused.covariance_rad2);
  for (int k = 0; k < 3; ++k)
    r.sigma[k].push_back(rad_to_arcsec(std::sqrt(fused.covariance_rad2(k, k))));
  r.fused_stars.push_back(fused.stars);
  for (std::size_t h = 0; h < heads.size(); ++h) {
    r.heads[h].fused_own.add(head_axes_in_base(heads[h].base_from_head).transpose() * e);
  }
}

void print(const Report& r, const std::vector<Head>& heads) {
  const char* axis[3] = {"x (bow)", "y (starboard)", "z (down)"};
  std::printf(
      "  fused frames %d: valid %d (both heads %d), not valid %d; stars per fused frame median "
      "%.0f\n",
      r.fused_frames, r.fused_frames - r.invalid, r.both, r.invalid,
      percentile(r.fused_stars, 0.5));
  std::printf("  fused error per base axis (median / p99, predicted sigma median):\n");
  for (int k = 0; k < 3; ++k) {
    std::printf("    %-14s %.3f\" / %.3f\"  (sigma %.3f\": expected median %.3f\", p99 %.3f\")\n",
                axis[k], r.fused.median(k), r.fused.p99(k), percentile(r.sigma[k], 0.5),
                0.674 * percentile(r.sigma[k], 0.5), 2.576 * percentile(r.sigma[k], 0.5));
  }
  std::printf(
      "  chi-square of the fused errors against the fused covariance: %.1f for %d dof, z = %.2f: "
      "%s\n",
      r.chi.sum, 3 * r.chi.n, r.chi.z(), std::fabs(r.chi.z()) <= 3.0 ? "PASS (|z| <= 3)" : "FAIL");
  for (std::size_t h = 0; h < heads.size(); ++h) {
    const HeadStats& s = r.heads[h];
    std::printf(
        "  head %s (elevation %.0f deg, azimuth %.0f deg): solved %d, used in the fusion %d; "
        "alone: "
        "cross x %.3f\" / %.3f\", cross y %.3f\" / %.3f\", roll %.3f\" / %.3f\" (median / p99; "
        "sigma "
        "cross %.3f\", roll %.3f\"), chi-square z %.2f\n",
        heads[h].name.c_str(), rad_to_deg(heads[h].angles.boresight_elevation_rad),
        rad_to_deg(heads[h].angles.boresight_azimuth_rad), s.solved, s.used, s.own.median(0),
        s.own.p99(0), s.own.median(1), s.own.p99(1), s.own.median(2), s.own.p99(2),
        percentile(s.sigma_cross_arcsec, 0.5), percentile(s.sigma_roll_arcsec, 0.5), s.chi.z());
    const double ratio = s.own.median(2) / r.heads[h].fused_own.median(2);
    std::printf(
        "    fused about this head's boresight: %.3f\" / %.3f\"; head roll / fused = %.1fx: %s; "
        "fused "
        "across it: %.3f\", %.3f\"\n",
        s.fused_own.median(2), s.fused_own.p99(2), ratio, ratio >= 20.0 ? "PASS (>= 20x)" : "FAIL",
        s.fused_own.median(0), s.fused_own.median(1));
    for (const auto& d : s.drops) std::printf("    dropped: %s\n", d.c_str());
  }
  std::printf("  fused against the better single head per base axis (median):\n");
  for (int k = 0; k < 3; ++k) {
    double best = 1e300;
    std::string who;
    for (std::size_t h = 0; h < heads.size(); ++h) {
      if (r.heads[h].base.median(k) < best) {
        best = r.heads[h].base.median(k);
        who = heads[h].name;
      }
    }
    // An axis only one head determines cannot improve: fused and head then differ by the
    // other head's weak information only, so "not worse" allows 2 % (the medians' sampling).
    std::printf("    %-14s fused %.3f\", best head (%s) %.3f\": ratio %.3f %s\n", axis[k],
                r.fused.median(k), who.c_str(), best, r.fused.median(k) / best,
                r.fused.median(k) <= 1.02 * best ? "PASS (not worse, <= 1.02)" : "FAIL");
  }
  std::fflush(stdout);
}

struct Setup {
  const solve::FrameSolver* solver = nullptr;
  const sim::StarSource* stars = nullptr;
  std::size_t frames = 1000;
  int threads = 2;
  std::uint64_t seed = 20261222;
  std::int64_t epoch_ns = 0;
};

// Static scenarios: a random base attitude per frame, both heads at one instant.
void run_static(const Setup& setup, const char* title, std::vector<Head> heads, int scenario) {
  std::printf(
      "\n== %s: %s at %.0f/%.0f deg elevation, %s at %.0f/%.0f; %zu fused frames, random "
      "base attitude per frame, simultaneous exposures ==\n",
      title, heads[0].name.c_str(), rad_to_deg(heads[0].angles.boresight_elevation_rad),
      rad_to_deg(heads[0].angles.boresight_azimuth_rad), heads[1].name.c_str(),
      rad_to_deg(heads[1].angles.boresight_elevation_rad),
      rad_to_deg(heads[1].angles.boresight_azimuth_rad), setup.frames);
  std::vector<std::vector<HeadFrame>> frames(heads.size(), std::vector<HeadFrame>(setup.frames));
  std::vector<Eigen::Matrix3d> truths(setup.frames);
  for (std::size_t i = 0; i < setup.frames; ++i) {
    std::seed_seq seq{static_cast<std::uint32_t>(setup.seed), static_cast<std::uint32_t>(scenario),
                      static_cast<std::uint32_t>(i)};
    std::mt19937_64 rng(seq);
    std::normal_distribution<double> normal(0.0, 1.0);
    truths[i] = Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng))
                    .normalized()
                    .toRotationMatrix();
  }
  const std::size_t count = setup.frames * heads.size();
  parallel_for(count, setup.threads, title, [&](std::size_t j) {
    const std::size_t i = j / heads.size();
    const std::size_t h = j % heads.size();
    const std::int64_t t = setup.epoch_ns + static_cast<std::int64_t>(i) * 100'000'000;
    frames[h][i] = render_and_solve(heads[h], *setup.stars, *setup.solver, truths[i], t,
                                    setup.seed * 1000003u +
                                        static_cast<std::uint64_t>(scenario * 7 + 1) * 100000u +
                                        static_cast<std::uint64_t>(j));
  });
  Report r;
  r.heads.resize(heads.size());
  std::size_t histories_differ = 0;
  for (std::size_t i = 0; i < setup.frames; ++i) {
    std::vector<attitude::HeadObservation> obs;
    std::vector<const HeadFrame*> used;
    for (std::size_t h = 0; h < heads.size(); ++h) {
      const HeadFrame& f = frames[h][i];
      if (!f.error.empty()) throw InputError("frame " + std::to_string(i) + ": " + f.error);
      obs.push_back(
          solve::head_observation_of(f.solution, heads[h].name, heads[h].base_from_head, f.utc_ns));
      used.push_back(&f);
    }
    const attitude::FusedAttitude fused =
        attitude::fuse_heads(obs, frames[0][i].utc_ns, std::nullopt);
    // The daemon's path from frame histories: simultaneous frames are taken as is, so it must
    // be the same fusion.
    std::vector<attitude::HeadHistory> histories(obs.size());
    for (std::size_t h = 0; h < obs.size(); ++h) histories[h].frames = {obs[h]};
    const attitude::FusedAttitude from_histories =
        attitude::fuse_head_histories(histories, frames[0][i].utc_ns, std::nullopt);
    if (from_histories.valid != fused.valid ||
        (fused.valid &&
         (attitude::attitude_error_rad(from_histories.base_from_icrs, fused.base_from_icrs).norm() >
              1e-12 ||
          (from_histories.covariance_rad2 - fused.covariance_rad2).norm() >
              1e-9 * fused.covariance_rad2.norm())))
      ++histories_differ;
    account(r, heads, used, fused, truths[i]);
  }
  print(r, heads);
  std::printf("  fuse_head_histories (one frame per head) differs from fuse_heads in %zu of %zu\n",
              histories_differ, setup.frames);
}

// The moving base: the ship profile's truth, zenith at 10 Hz, bow45 at 5 Hz offset by
// `offset_ms` after every second zenith frame, fused at each bow45 frame; three fusions of
// the same zenith frames: the floor (bow45 exposed WITH the zenith frame), the offset with the
// rate from tracking, the offset with the rate of an INS.
void run_moving(const Setup& setup, std::vector<Head> heads, double offset_ms,
                const sim::StarSource& stars) {
  sim::SequenceSpec spec;
  spec.motion.profile = sim::MotionProfile::kShip;
  spec.motion.heading_rad = deg_to_rad(30.0);
  spec.motion.heading_rate_rad_per_s = deg_to_rad(0.5);
  spec.motion.roll_amplitude_rad = deg_to_rad(1.0);
  spec.motion.roll_period_s = 12.0;
  spec.motion.pitch_amplitude_rad = deg_to_rad(0.5);
  spec.motion.pitch_period_s = 9.0;
  astro::Site site;  // the seed's site (E 121 23'40", N 38 31'20")
  site.longitude_rad = deg_to_rad(121.0 + 23.0 / 60 + 40.0 / 3600);
  site.latitude_rad = deg_to_rad(38.0 + 31.0 / 60 + 20.0 / 3600);
  spec.site = site;
  spec.epoch_utc_ns = setup.epoch_ns;
  const sim::SkySequence ship(heads[0].sensor, stars, spec);
  const auto offset_ns = static_cast<std::int64_t>(std::llround(offset_ms * 1e6));
  std::printf(
      "\n== moving: ship profile (heading 30 deg turning 0.5 deg/s, roll 1 deg / 12 s, pitch 0.5 "
      "deg / 9 s, at the seed's site); %s at 10 Hz, %s at 5 Hz %.0f ms after every second %s "
      "frame; %zu fused frames at the %s frames ==\n",
      heads[0].name.c_str(), heads[1].name.c_str(), offset_ms, heads[0].name.c_str(), setup.frames,
      heads[1].name.c_str());
  // Zenith frames j at 0.1 j s; fused frame i pairs zenith frame k = 2 i + 3 with the bow45
  // frame `offset` after it (and, for the floor, one exposed with it). Frames k-3 .. k-1 are
  // the track the rate comes from.
  const std::size_t zenith_count = 2 * setup.frames + 4;  // k + 2 for the cubic interpolation
  std::vector<HeadFrame> zenith(zenith_count), bow(setup.frames), bow_with(setup.frames);
  auto truth_at = [&](std::int64_t t) {
    return ship.scene(0, t, heads[0].sensor.exposure_s).base_from_icrs;
  };
  auto zenith_time = [&](std::size_t j) {
    return setup.epoch_ns + static_cast<std::int64_t>(j) * 100'000'000;
  };
  parallel_for(zenith_count + 2 * setup.frames, setup.threads, "moving", [&](std::size_t j) {
    if (j < zenith_count) {
      const std::int64_t t = zenith_time(j);
      zenith[j] = render_and_solve(heads[0], stars, *setup.solver, truth_at(t), t,
                                   setup.seed * 7919u + 5000000u + j);
      return;
    }
    const std::size_t i = (j - zenith_count) / 2;
    const bool with = (j - zenith_count) % 2 == 1;
    const std::int64_t t = zenith_time(2 * i + 3) + (with ? 0 : offset_ns);
    (with ? bow_with : bow)[i] = render_and_solve(heads[1], stars, *setup.solver, truth_at(t), t,
                                                  setup.seed * 7919u + 9000000u + j);
  });
  for (const auto* set : {&zenith, &bow, &bow_with}) {
    for (const auto& f : *set) {
      if (!f.error.empty()) throw InputError("moving: " + f.error);
    }
  }
  auto observation = [&](std::size_t h, const HeadFrame& f) {
    return solve::head_observation_of(f.solution, heads[h].name, heads[h].base_from_head, f.utc_ns);
  };
  auto in_base = [&](const HeadFrame& f) {
    return attitude::TimedAttitude{
        f.utc_ns, heads[0].base_from_head * f.solution.base_from_icrs,
        frames::covariance_in_frame(heads[0].base_from_head, f.solution.covariance_rad2)};
  };
  const double ins_sigma = arcsec_to_rad(1.0);  // rad/s per axis: a marine INS's rate, 1"/s
  std::mt19937_64 ins_rng(setup.seed + 77u);
  std::normal_distribution<double> ins_noise(0.0, ins_sigma);
  Report floor, tracked, ins, interpolated[2];
  for (Report* r : {&floor, &tracked, &ins, &interpolated[0], &interpolated[1]})
    r->heads.resize(heads.size());
  std::vector<double> lead_ms[2];
  std::vector<double> rate_sigma_arcsec_s, rate_error_arcsec_s;
  for (std::size_t i = 0; i < setup.frames; ++i) {
    const std::size_t k = 2 * i + 3;
    const HeadFrame& z = zenith[k];
    // The floor: both heads exposed together, no rate needed.
    {
      const std::vector<attitude::HeadObservation> obs = {observation(0, z),
                                                          observation(1, bow_with[i])};
      account(floor, heads, {&z, &bow_with[i]}, attitude::fuse_heads(obs, z.utc_ns, std::nullopt),
              z.truth);
    }
    const HeadFrame& b = bow[i];
    const std::vector<attitude::HeadObservation> obs = {observation(0, z), observation(1, b)};
    // The rate from tracking: the zenith head's three latest solutions, this frame's
    // included (base frame), as the daemon has them when the bow45 frame arrives.
    std::vector<attitude::TimedAttitude> track;
    for (std::size_t m = k - 2; m <= k; ++m) {
      if (solve::has_attitude(zenith[m].solution)) track.push_back(in_base(zenith[m]));
    }
    std::optional<frames::AngularVelocity> rate;
    if (track.size() >= 2 && offset_ns != 0)
      rate = attitude::mean_rate_between(track, z.utc_ns, b.utc_ns);
    // The exact mean rate over the interval from the truth.
    std::optional<frames::AngularVelocity> exact;
    if (offset_ns != 0) {
      const std::vector<attitude::TimedAttitude> truths = {
          {z.utc_ns, z.truth, Eigen::Matrix3d::Zero()},
          {b.utc_ns, b.truth, Eigen::Matrix3d::Zero()}};
      exact = attitude::mean_rate_between(truths, z.utc_ns, b.utc_ns);
    }
    if (rate) {
      rate_sigma_arcsec_s.push_back(
          rad_to_arcsec(std::sqrt(rate->covariance_rad2_s2.trace() / 3.0)));
      rate_error_arcsec_s.push_back(rad_to_arcsec((rate->base_rad_s - exact->base_rad_s).norm()));
    }
    account(tracked, heads, {&z, &b}, attitude::fuse_heads(obs, b.utc_ns, rate), b.truth);
    std::optional<frames::AngularVelocity> measured = exact;
    if (measured) {
      measured->base_rad_s +=
          Eigen::Vector3d(ins_noise(ins_rng), ins_noise(ins_rng), ins_noise(ins_rng));
      measured->covariance_rad2_s2 = Eigen::Matrix3d::Identity() * ins_sigma * ins_sigma;
    }
    account(ins, heads, {&z, &b}, attitude::fuse_heads(obs, b.utc_ns, measured), b.truth);
    // No rate: each head's own frames around the fusion time (fuse_head_histories), the
    // zenith frames the daemon holds once the one after the bow45 frame is in (k - 2 .. k + 1
    // for the quadratic, .. k + 2 for the cubic), the fusion time the newest all heads bracket.
    for (int order = 0; order < 2; ++order) {
      std::vector<attitude::HeadHistory> histories(2);
      for (std::size_t m = k - 2; m <= k + 1 + static_cast<std::size_t>(order); ++m)
        histories[0].frames.push_back(observation(0, zenith[m]));
      histories[1].frames.push_back(observation(1, b));
      attitude::FusionOptions options;
      options.interpolation_frames = 3 + order;
      const std::optional<std::int64_t> t_f =
          attitude::interpolation_fusion_utc_ns(histories, options);
      if (t_f != b.utc_ns) {
        throw InputError("moving: the interpolation's fusion time is not the bow45 frame's (" +
                         std::to_string(t_f.value_or(0) - b.utc_ns) + " ns off)");
      }
      const attitude::FusedAttitude fused =
          attitude::fuse_head_histories(histories, *t_f, std::nullopt, options);
      if (fused.heads[0].alignment == attitude::HeadAlignment::kInterpolated)
        lead_ms[order].push_back(1e3 * fused.heads[0].lead_s);
      account(interpolated[order], heads, {&z, &b}, fused, b.truth);
    }
  }
  std::printf(
      "\n-- the floor: %s exposed WITH the %s frame (same scenario, no time alignment) --\n",
      heads[1].name.c_str(), heads[0].name.c_str());
  print(floor, heads);
  std::printf(
      "\n-- %.0f ms offset, body rate from tracking (mean_rate_between over the %s head's three "
      "latest solutions, the fused one included, quadratic): rate sigma per axis median %.1f\"/s, "
      "|rate error| median %.1f\"/s --\n",
      offset_ms, heads[0].name.c_str(), percentile(rate_sigma_arcsec_s, 0.5),
      percentile(rate_error_arcsec_s, 0.5));
  print(tracked, heads);
  std::printf("\n-- %.0f ms offset, body rate of an INS (the true mean rate + 1\"/s per axis) --\n",
              offset_ms);
  print(ins, heads);
  for (int order = 0; order < 2; ++order) {
    std::printf(
        "\n-- %.0f ms offset, no rate: fuse_head_histories, the %s head's attitude interpolated "
        "through %d of its own frames around the fusion time (%s), its covariance through the "
        "same weights; latency (wait for its frame after the fusion time) median %.0f ms, "
        "interpolated in %zu of %zu fused frames --\n",
        offset_ms, heads[0].name.c_str(), 3 + order, order == 0 ? "quadratic" : "cubic",
        percentile(lead_ms[order], 0.5), lead_ms[order].size(), setup.frames);
    print(interpolated[order], heads);
  }
  const char* axis[3] = {"x", "y", "z"};
  std::printf("\n  fused median error per base axis, offset / floor:");
  for (int a = 0; a < 3; ++a) {
    std::printf(
        "  %s: tracking-rate %.3f\" (%.2fx), INS %.3f\" (%.2fx), interpolated quadratic %.3f\" "
        "(%.2fx), cubic %.3f\" (%.2fx), floor %.3f\";",
        axis[a], tracked.fused.median(a), tracked.fused.median(a) / floor.fused.median(a),
        ins.fused.median(a), ins.fused.median(a) / floor.fused.median(a),
        interpolated[0].fused.median(a), interpolated[0].fused.median(a) / floor.fused.median(a),
        interpolated[1].fused.median(a), interpolated[1].fused.median(a) / floor.fused.median(a),
        floor.fused.median(a));
  }
  std::printf(
      "\n  chi-square z: floor %.2f, tracking-rate %.2f, INS %.2f, quadratic %.2f, cubic %.2f",
      floor.chi.z(), tracked.chi.z(), ins.chi.z(), interpolated[0].chi.z(),
      interpolated[1].chi.z());
  std::printf("\n");
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::string catalog_path = std::string(STARTRACK_STATE_DIR) + "/catalog.stcat";
  std::string db_path = std::string(STARTRACK_STATE_DIR) + "/bench_1.8-2.4deg_V10.5_t0.005.stpdb";
  std::string sensor_path = std::string(STARTRACK_SENSOR_DIR) + "/seed-2deg.yaml";
  std::string scenario = "all";
  Setup setup;
  double offset_ms = 20.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "fusion_report: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--catalog")
      catalog_path = next();
    else if (a == "--db")
      db_path = next();
    else if (a == "--sensor")
      sensor_path = next();
    else if (a == "--frames")
      setup.frames = std::stoul(next());
    else if (a == "--scenario")
      scenario = next();
    else if (a == "--seed")
      setup.seed = std::stoull(next());
    else if (a == "--threads")
      setup.threads = std::stoi(next());
    else if (a == "--offset-ms")
      offset_ms = std::stod(next());
    else {
      std::fprintf(stderr,
                   "usage: fusion_report [--catalog FILE] [--db FILE] [--sensor FILE] [--frames N] "
                   "[--scenario all|perpendicular|seed|moving] [--seed N] [--threads T] "
                   "[--offset-ms MS]\n"
                   "  --db: the 2 deg pattern database (ident_report builds "
                   "bench_1.8-2.4deg_V10.5_t0.005.stpdb)\n");
      return 2;
    }
  }
  if (setup.frames < 1 || setup.frames > 100000 || setup.threads < 1 || setup.threads > 64 ||
      (scenario != "all" && scenario != "perpendicular" && scenario != "seed" &&
       scenario != "moving") ||
      !(offset_ms >= 0.0 && offset_ms < 100.0)) {
    std::fprintf(stderr,
                 "fusion_report: --frames >= 1, --threads 1..64, --scenario "
                 "all|perpendicular|seed|moving, --offset-ms in [0, 100)\n");
    return 2;
  }
  try {
    const sim::StarSource stars = sim::catalog_star_source(std::filesystem::path(catalog_path));
    const auto db = ident::PatternDatabase::open(db_path);
    const sim::SensorDescription sensor = sim_output::load_sensor_description(sensor_path);
    const solve::FrameSolver solver(db, solve::to_options(solve::SolverSettings{}, false));
    setup.solver = &solver;
    setup.stars = &stars;
    setup.epoch_ns = astro::posix_ns_from_iso8601("2013-12-14T12:00:00Z", "fusion_report epoch");
    std::printf(
        "fusion_report: sensor %s (%s), database %s, seed %llu, %d thread(s); every head frame "
        "RENDERED by core/sim and solved by core/solve FrameSolver (true model, frame time: "
        "apparent places), fused by core/attitude/fusion\n",
        sensor.name.c_str(), sensor_path.c_str(), db_path.c_str(),
        static_cast<unsigned long long>(setup.seed), setup.threads);
    const Head zenith = make_head(sensor, "zenith", 90.0, 0.0);
    if (scenario == "all" || scenario == "perpendicular")
      run_static(setup, "perpendicular", {zenith, make_head(sensor, "beam", 0.0, 90.0)}, 1);
    if (scenario == "all" || scenario == "seed")
      run_static(setup, "seed", {zenith, make_head(sensor, "bow45", 45.0, 0.0)}, 2);
    if (scenario == "all" || scenario == "moving")
      run_moving(setup, {zenith, make_head(sensor, "bow45", 45.0, 0.0)}, offset_ms, stars);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fusion_report: %s\n", e.what());
    return 2;
  }
  return 0;
}
