// Two camera heads of one base over GigE Vision (issue 16's must-show): two `startrack
// fakecam`s (one truth: the same static base attitude, each imaging through its own mounting,
// each its own address and serial) -> one startrackd with a `heads:` list -> DDS -> this
// test. The fused attitude (head "") on the truth within 3 sigma; one camera killed: the
// fused attitude goes on from the other head without a gap, flagged (heads_used, reason);
// the camera back: both heads fused again within 5 s.
//
// The two cameras need two GVCP endpoints (Aravis' fake camera serves port 3956 of an
// interface address): the test runs in its own network namespace (unshare(CLONE_NEWNET),
// root) whose loopback carries 127.0.0.44 and 127.0.0.45 beside 127.0.0.1. DDS (domain 44,
// the loopback configuration) and GVCP are then private to the test: no other test shares
// its ports.
#include <sched.h>
#include <signal.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <set>
#include <sstream>

#include "tests/integration/daemon/daemon_test_support.hpp"

namespace startrack::testing {
namespace {

using namespace std::chrono_literals;

constexpr double kFrameRateHz = 3.0;
// fusion.max_age_s below: above the frame period, with room for a loaded machine, on which the
// fakecams render the sky at ~1 Hz instead of 3.
constexpr double kMaxAge_s = 1.2;
constexpr int kDomain = 44;
const char* const kAddress[2] = {"127.0.0.44", "127.0.0.45"};
const char* const kSerial[2] = {"HEADS-ZENITH", "HEADS-SIDE"};
const char* const kHead[2] = {"zenith", "side"};
// The side head: boresight on the starboard beam, 90 deg from the zenith head's.
const char* const kSideMounting =
    "{boresight_elevation_deg: 0.0, boresight_azimuth_deg: 90.0, rotation_deg: 0.0}";

// A private network namespace with two more loopback addresses (see the file comment).
// Returns "" or why not.
std::string enter_private_network() {
  if (unshare(CLONE_NEWNET) != 0) {
    return std::string("unshare(CLONE_NEWNET) failed (the test needs root): ") +
           std::strerror(errno);
  }
  const std::string command = std::string("ip link set lo up && ip addr add ") + kAddress[0] +
                              "/8 dev lo && ip addr add " + kAddress[1] + "/8 dev lo";
  if (std::system(command.c_str()) != 0) return "'" + command + "' failed";
  return "";
}

// The wide 10 deg sensor with this head's mounting (the fakecam images through it).
std::filesystem::path head_sensor_file(const std::filesystem::path& dir, int head) {
  std::ifstream in(std::string(STARTRACK_SOURCE_DIR) + "/config/sensors/wide-10deg.yaml");
  std::stringstream text;
  text << in.rdbuf();
  const auto path = dir / (std::string(kHead[head]) + ".yaml");
  std::ofstream out(path);
  out << text.str() << "\n";
  if (head == 1) out << "mounting: " << kSideMounting << "\n";
  return path;
}

std::vector<std::string> fakecam_argv(const std::filesystem::path& dir, int head,
                                      const std::string& truth_name) {
  return {STARTRACK_BIN,  "fakecam",
          "--sensor",     head_sensor_file(dir, head).string(),
          "--catalog",    std::string(STARTRACK_STATE_DIR) + "/catalog.stcat",
          "--ra-deg",     "80",
          "--dec-deg",    "20",
          "--roll-deg",   "30",
          "--frame-rate", std::to_string(kFrameRateHz),
          "--address",    kAddress[head],
          "--serial",     kSerial[head],
          "--truth",      (dir / truth_name).string()};
}

bool wait_for_ready(ChildProcess& fakecam, std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end && fakecam.running()) {
    if (fakecam.stdout_text().find("fakecam: ready") != std::string::npos) return true;
    std::this_thread::sleep_for(50ms);
  }
  return false;
}

std::filesystem::path heads_config(const std::filesystem::path& dir, const std::string& sensor_id) {
  const std::string state = STARTRACK_STATE_DIR;
  std::ofstream out(dir / "startrackd.yaml");
  out << "sensor_id: " << sensor_id << "\n"
      << "log_level: debug\n"
      << "state_dir: " << dir.string() << "\n"
      << "catalog: " << state << "/catalog.stcat\n"
      << "database: " << state << "/wide-10deg.stpdb\n"
      << "dds: {domain_id: " << kDomain << "}\n"
      << "pipeline: {workers: 1, queue_capacity: 4}\n"
      << "health: {period_s: 0.5}\n"
      << "site: {lon_deg: 121.394444, lat_deg: 38.522222, height_m: 50.0}\n"
      << "fusion: {max_age_s: " << kMaxAge_s << "}\n"
      << "heads:\n";
  for (int h = 0; h < 2; ++h) {
    out << "  - id: " << kHead[h] << "\n"
        << "    sensor_model:\n      type: physical\n      width_px: 1024\n"
        << "      height_px: 1024\n      fov_deg: 10.0\n"
        << "      params: {k1: -0.05, p1: 1.0e-5, rx_arcsec: 60.0, ry_arcsec: 30.0, "
           "rz_arcsec: -90.0}\n"
        << (h == 1 ? std::string("    mounting: ") + kSideMounting + "\n" : std::string())
        << "    source:\n      type: aravis\n      aravis:\n"
        << "        address: " << kAddress[h] << "\n        pixel_format: Mono16\n"
        << "        exposure_s: 0.1\n        frame_rate_hz: " << kFrameRateHz << "\n"
        << "        packet_size: 8192\n        loss_timeout_s: 1.5\n"
        << "        reconnect_backoff_s: {initial: 0.3, max: 1.0}\n"
        << "        time: {mode: host}\n";
  }
  return dir / "startrackd.yaml";
}

Eigen::Matrix3d static_truth(const std::filesystem::path& file) {
  const auto truth = read_truth(file);
  if (truth.empty()) throw std::runtime_error("no fakecam truth in " + file.string());
  return truth.begin()->second;  // a fixed ICRS pointing: every frame has the same attitude
}

bool fused(const dds::Attitude& a) {
  return a.head[0] == '\0';
}

std::int64_t utc_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

TEST(DaemonHeadsGigE, TwoHeadsFusedOneKilledAndBack) {
  const std::string why_not = enter_private_network();
  ASSERT_TRUE(why_not.empty()) << why_not;
  const auto dir = scratch_dir("heads");
  std::map<std::string, std::string> env = loopback_env();
  std::unique_ptr<ChildProcess> cam[2];
  for (int h = 0; h < 2; ++h) {
    cam[h] = std::make_unique<ChildProcess>(fakecam_argv(dir, h, std::string(kHead[h]) + ".jsonl"),
                                            env, dir / (std::string("fakecam-") + kHead[h]));
  }
  for (int h = 0; h < 2; ++h) ASSERT_TRUE(wait_for_ready(*cam[h], 30s)) << cam[h]->stderr_text();
  Subscriber subscriber("it-heads", std::nullopt, kDomain);
  ChildProcess daemon(daemon_argv(heads_config(dir, "it-heads")), env, dir / "startrackd");

  // 1. Both heads fused: 12 fused samples of both heads.
  const auto both_used = [](const dds::Attitude& a) {
    return fused(a) && dds::to_string(a.heads_used) == "zenith,side";
  };
  ASSERT_TRUE(subscriber.wait_until(
      [&](const auto& r) {
        return std::count_if(r.attitudes.begin(), r.attitudes.end(), both_used) >= 12;
      },
      40s))
      << daemon.stderr_text();
  // One truth: both cameras image the same base attitude.
  const Eigen::Matrix3d truth = static_truth(dir / "zenith.jsonl");
  EXPECT_LT(attitude::attitude_error_rad(static_truth(dir / "side.jsonl"), truth).norm(), 1e-9);
  {
    const auto r = subscriber.snapshot();
    SigmaTally fused_tally, head_tally[2];
    double sigma_roll_fused = 0.0, sigma_roll_zenith = 0.0;
    for (const dds::Attitude& a : r.attitudes) {
      const std::string head = dds::to_string(a.head);
      EXPECT_EQ(a.heads_configured, 2u);
      if (both_used(a)) {
        ASSERT_EQ(a.status, startrack_ATTITUDE_VALID) << dds::to_string(a.reason);
        fused_tally.add(worst_three_sigma_ratio(a, truth));
        sigma_roll_fused = std::sqrt(covariance_of(a)(2, 2));
      }
      for (int h = 0; h < 2; ++h) {
        if (head != kHead[h] || a.status != startrack_ATTITUDE_VALID) continue;
        // A head's own sample: the base's attitude through its mounting.
        head_tally[h].add(worst_three_sigma_ratio(a, truth));
        if (h == 0) sigma_roll_zenith = std::sqrt(covariance_of(a)(2, 2));
      }
    }
    // A fused sample is made at each head's frame time, the other head's attitude interpolated
    // between its frames on either side: one side frame enters up to three fused samples (at
    // its own time and at the zenith frames before and after it), so one side frame beyond
    // 3 sigma (the head's own tally below allows one) shows in up to three fused samples.
    EXPECT_TRUE(fused_tally.ok(3)) << "fused: " << fused_tally.summary();
    // The fused sample's yaw/pitch/roll (with the site: the local level) against the zenith
    // head's own at the same frame time: the fused one is the better of the two, so their
    // difference stays within 3 sigma of both sigmas joined (conservative: they share stars).
    std::map<std::int64_t, dds::Attitude> zenith_by_time;
    for (const dds::Attitude& a : r.attitudes) {
      if (dds::to_string(a.head) == "zenith" && a.local_level_valid)
        zenith_by_time[a.frame_time.utc_posix_ns] = a;
    }
    int compared = 0;
    for (const dds::Attitude& a : r.attitudes) {
      if (!both_used(a)) continue;
      EXPECT_TRUE(a.local_level_valid) << dds::to_string(a.reason);
      const auto z = zenith_by_time.find(a.frame_time.utc_posix_ns);
      if (!a.local_level_valid || z == zenith_by_time.end()) continue;
      ++compared;
      const double d[3] = {std::remainder(a.yaw_rad - z->second.yaw_rad, 2.0 * M_PI),
                           a.pitch_rad - z->second.pitch_rad, a.roll_rad - z->second.roll_rad};
      const double sf[3] = {a.sigma_yaw_rad, a.sigma_pitch_rad, a.sigma_roll_level_rad};
      const double sz[3] = {z->second.sigma_yaw_rad, z->second.sigma_pitch_rad,
                            z->second.sigma_roll_level_rad};
      for (int k = 0; k < 3; ++k) {
        EXPECT_GT(sf[k], 0.0);
        EXPECT_LT(std::abs(d[k]), 3.0 * std::hypot(sf[k], sz[k])) << "angle " << k;
      }
    }
    EXPECT_GT(compared, 0) << "no fused sample at a zenith frame's time";
    for (int h = 0; h < 2; ++h)
      EXPECT_TRUE(head_tally[h].ok()) << kHead[h] << ": " << head_tally[h].summary();
    // The side head sees the zenith head's roll (base z) across its boresight: the fused roll
    // is better determined than the zenith head's own.
    EXPECT_LT(sigma_roll_fused, sigma_roll_zenith);
    std::printf(
        "both heads: %s; zenith head %s; side head %s; sigma roll fused %.2f\", zenith %.2f\"\n",
        fused_tally.summary().c_str(), head_tally[0].summary().c_str(),
        head_tally[1].summary().c_str(), rad_to_arcsec(sigma_roll_fused),
        rad_to_arcsec(sigma_roll_zenith));
  }

  // 2. The side camera killed (a pulled cable): the fused attitude goes on from the zenith
  // head; once the side head's last frame is older than fusion.max_age_s, every fused sample
  // is the zenith head's alone, flagged.
  const std::size_t before_kill = subscriber.attitude_count();
  cam[1]->signal(SIGKILL);
  cam[1]->wait(5s);
  const std::int64_t t_kill_ns = utc_now_ns();
  // Samples of frames after the kill (without an INS the fusion interpolates: samples of
  // frames before it may come after it, one frame period late).
  const auto zenith_only = [&](const dds::Attitude& a) {
    return fused(a) && dds::to_string(a.heads_used) == "zenith" &&
           a.frame_time.utc_posix_ns > t_kill_ns;
  };
  ASSERT_TRUE(subscriber.wait_until(
      [&](const auto& r) {
        return std::count_if(r.attitudes.begin() + static_cast<std::ptrdiff_t>(before_kill),
                             r.attitudes.end(), zenith_only) >= 6;
      },
      20s))
      << daemon.stderr_text();
  ASSERT_TRUE(subscriber.wait_until(
      [](const auto& r) {
        for (auto it = r.health.rbegin(); it != r.health.rend(); ++it) {
          if (it->head[0] != '\0') continue;  // the sensor's own report
          return dds::to_string(it->heads_status).find("side used") == std::string::npos &&
                 dds::to_string(it->heads_status).find("zenith used") != std::string::npos;
        }
        return false;
      },
      10s))
      << "the sensor's health does not say the side head dropped out";
  {
    const auto r = subscriber.snapshot();
    SigmaTally tally;
    std::int64_t previous_ns = 0;
    double largest_gap_s = 0.0;
    std::set<std::int64_t> zenith_frames, fused_frames;
    for (std::size_t i = before_kill; i < r.attitudes.size(); ++i) {
      const dds::Attitude& a = r.attitudes[i];
      if (dds::to_string(a.head) == "zenith" && a.status == startrack_ATTITUDE_VALID &&
          a.frame_time.utc_posix_ns > t_kill_ns)
        zenith_frames.insert(a.frame_time.utc_posix_ns);
      if (!fused(a)) continue;
      fused_frames.insert(a.frame_time.utc_posix_ns);
      // Every fused sample after the kill has an attitude: the fusion never stopped.
      ASSERT_EQ(a.status, startrack_ATTITUDE_VALID) << dds::to_string(a.reason);
      tally.add(worst_three_sigma_ratio(a, truth));
      const std::int64_t t = a.frame_time.utc_posix_ns;
      if (previous_ns != 0)
        largest_gap_s = std::max(largest_gap_s, 1e-9 * static_cast<double>(t - previous_ns));
      previous_ns = std::max(previous_ns, t);
      if (t > t_kill_ns + static_cast<std::int64_t>(kMaxAge_s * 1e9)) {
        // The side head's newest frame is older than max_age_s: it cannot have contributed.
        EXPECT_EQ(dds::to_string(a.heads_used), "zenith");
        EXPECT_NE(dds::to_string(a.reason).find("side"), std::string::npos)
            << "a flagged sample names the missing head: " << dds::to_string(a.reason);
      }
    }
    EXPECT_TRUE(tally.ok()) << "zenith head alone: " << tally.summary();
    // From the next frame on: every zenith frame after the kill gave a fused attitude at its
    // time (the fusion did not wait for the camera's loss timeout or anything else).
    for (const std::int64_t t : zenith_frames) {
      EXPECT_EQ(fused_frames.count(t), 1u) << "zenith frame at " << t << " ns: no fused sample";
    }
    EXPECT_GE(zenith_frames.size(), 6u);
    std::printf("side head killed: fused on from the zenith head, %s, largest gap %.2f s\n",
                tally.summary().c_str(), largest_gap_s);
  }

  // 3. The side camera back: both heads fused again within 5 s of its return.
  const std::size_t before_back = subscriber.attitude_count();
  cam[1] = std::make_unique<ChildProcess>(fakecam_argv(dir, 1, "side-2.jsonl"), env,
                                          dir / "fakecam-side-2");
  ASSERT_TRUE(wait_for_ready(*cam[1], 30s)) << cam[1]->stderr_text();
  const auto t_back = std::chrono::steady_clock::now();
  ASSERT_TRUE(subscriber.wait_until(
      [&](const auto& r) {
        return std::any_of(r.attitudes.begin() + static_cast<std::ptrdiff_t>(before_back),
                           r.attitudes.end(), both_used);
      },
      15s))
      << daemon.stderr_text();
  const double back_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_back).count();
  EXPECT_LT(back_s, 5.0);
  std::printf("side camera back: both heads fused again %.2f s after its return\n", back_s);
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(8s).value_or(-1), 0) << daemon.stderr_text();
}

}  // namespace
}  // namespace startrack::testing
