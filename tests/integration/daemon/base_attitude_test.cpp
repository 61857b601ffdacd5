// startrackd with an INS on startrack/BaseAttitude (issue 15), real processes on loopback DDS
// (domain 41, this helper's own):
// - LiveComparison: the sim source on the ship profile plus `startrack navsim` (the same
//   motion and epoch) with a heading bias of 0.1 deg: each Attitude's star-minus-INS yaw is
//   -0.1 deg (star minus INS: the INS reads 0.1 deg too much) within its sigma, and
//   SensorHealth's running mean says the same.
// - BadInput: NaN, an impossible quaternion, a sigma of 0, a future stamp, a duplicate, a
//   burst of 10,000 samples, a gap and a stream that stops: each refused sample named in the
//   log and counted in SensorHealth per reason, the Attitudes say why the reference is missing
//   (no samples, gap, stale), and the daemon runs on.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <thread>

#include "adapters/dds/timestamp.hpp"
#include "core/attitude/frames.hpp"
#include "tests/integration/daemon/daemon_test_support.hpp"

namespace startrack::testing {
namespace {

using namespace std::chrono_literals;

constexpr int kDomain = 41;

// Attitudes and SensorHealth of one sensor on kDomain, collected on a background thread.
class Collector {
 public:
  explicit Collector(std::string sensor_id)
      : sensor_id_(std::move(sensor_id)),
        participant_(kDomain),
        attitude_topic_(participant_),
        health_topic_(participant_),
        attitude_reader_(participant_, attitude_topic_, 64),
        health_reader_(participant_, health_topic_),
        thread_([this] { loop(); }) {}
  ~Collector() {
    stop_ = true;
    thread_.join();
  }
  std::vector<dds::Attitude> attitudes() {
    std::lock_guard lock(mutex_);
    return attitudes_;
  }
  std::optional<dds::SensorHealth> last_health() {
    std::lock_guard lock(mutex_);
    return health_;
  }
  template <typename P>
  bool wait_until(P predicate, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (predicate()) return true;
      std::this_thread::sleep_for(20ms);
    }
    return predicate();
  }
  const dds::Participant& participant() const { return participant_; }

 private:
  void loop() {
    while (!stop_) {
      attitude_reader_.wait(10ms);
      auto a = attitude_reader_.take();
      auto h = health_reader_.take();
      std::lock_guard lock(mutex_);
      for (auto& x : a) {
        if (dds::to_string(x.sensor_id) == sensor_id_) attitudes_.push_back(x);
      }
      for (auto& x : h) {
        if (dds::to_string(x.sensor_id) == sensor_id_) health_ = x;
      }
    }
  }
  std::string sensor_id_;
  dds::Participant participant_;
  dds::Topic<dds::Attitude> attitude_topic_;
  dds::Topic<dds::SensorHealth> health_topic_;
  dds::Reader<dds::Attitude> attitude_reader_;
  dds::Reader<dds::SensorHealth> health_reader_;
  std::mutex mutex_;
  std::vector<dds::Attitude> attitudes_;
  std::optional<dds::SensorHealth> health_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

DaemonConfig ins_config(const std::string& sensor_id) {
  DaemonConfig c;
  c.sensor_id = sensor_id;
  c.extra = "dds: {domain_id: " + std::to_string(kDomain) +
            "}\n"
            "base_attitude: {from_dds: true, max_span_s: 30.0}\n";
  return c;
}

bool valid_with_level(const dds::Attitude& a) {
  return a.status == startrack_ATTITUDE_VALID && a.local_level_valid;
}

TEST(DaemonBaseAttitude, LiveComparisonSeesAHeadingBias) {
  const auto dir = scratch_dir("base-live");
  const DaemonConfig config = ins_config("it-ins-live");
  const auto config_file = write_config(dir, config);
  Collector collector(config.sensor_id);
  // The INS first (the daemon's frames then find samples about them), at 50 Hz with the
  // issue's noise (0.01 deg roll/pitch, 0.05 deg heading) and a 0.1 deg heading bias.
  ChildProcess navsim(
      {NAVSIM_BIN, "navsim", "--config", config_file.string(), "--domain", std::to_string(kDomain),
       "--rate-hz", "50", "--roll-pitch-noise-deg", "0.01", "--heading-noise-deg", "0.05",
       "--heading-bias-deg", "0.1", "--lead-s", "0.2"},
      loopback_env(), dir / "navsim");
  ChildProcess daemon(daemon_argv(config_file), loopback_env(), dir / "startrackd");
  constexpr std::size_t kFrames = 30;
  const auto compared = [&] {
    std::size_t n = 0;
    for (const auto& a : collector.attitudes()) n += a.star_minus_base_valid ? 1 : 0;
    return n;
  };
  const bool enough = collector.wait_until([&] { return compared() >= kFrames; }, 90s);
  ASSERT_TRUE(enough) << compared() << " compared frames\n"
                      << daemon.stderr_text() << navsim.stdout_text() << navsim.stderr_text();
  const auto health_seen = collector.wait_until(
      [&] {
        const auto h = collector.last_health();
        return h && h->star_minus_base_count >= kFrames / 2;
      },
      10s);
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(10s).value_or(-1), 0) << daemon.stderr_text();
  navsim.signal(SIGTERM);

  // Per frame: d_yaw within 4 sigma of -0.1 deg (sigma from both covariances: the INS's
  // heading noise 0.05 deg dominates the stars' ~10" about the boresight). Over the run: the
  // mean within 3 sigma_mean of -0.1 deg, sigma_mean = rms(sigma) / sqrt(n) (the INS noise is
  // white from sample to sample, so frames 0.25 s apart are independent): about 0.03 deg for
  // 30 frames, so the bias is measured to a third of itself and 0 is far outside.
  const double bias_rad = -deg_to_rad(0.1);
  double sum = 0.0, sum_sigma2 = 0.0;
  std::size_t n = 0;
  for (const auto& a : collector.attitudes()) {
    if (!a.star_minus_base_valid) continue;
    ASSERT_TRUE(a.base_reference_valid);
    ASSERT_TRUE(valid_with_level(a) || a.status == startrack_ATTITUDE_DEGRADED);
    EXPECT_EQ(dds::to_string(a.base_reference_source), "navsim");
    const double d = a.star_minus_base_rad[0];
    const double s = a.star_minus_base_sigma_rad[0];
    // The sigma is the INS's 0.05 deg (interpolation blends two samples' variances) plus the
    // stars' in quadrature: between 0.045 and 0.08 deg.
    EXPECT_GT(s, deg_to_rad(0.045));
    EXPECT_LT(s, deg_to_rad(0.08));
    EXPECT_LT(std::abs(d - bias_rad), 4.0 * s) << "frame " << a.sequence;
    // Roll and pitch have no bias: within 4 sigma of 0 (0.01 deg INS noise).
    EXPECT_LT(std::abs(a.star_minus_base_rad[1]), 4.0 * a.star_minus_base_sigma_rad[1]);
    EXPECT_LT(std::abs(a.star_minus_base_rad[2]), 4.0 * a.star_minus_base_sigma_rad[2]);
    sum += d;
    sum_sigma2 += s * s;
    ++n;
  }
  ASSERT_GE(n, kFrames);
  const double mean = sum / static_cast<double>(n);
  const double sigma_mean =
      std::sqrt(sum_sigma2 / static_cast<double>(n)) / std::sqrt(static_cast<double>(n));
  std::printf("star-minus-INS yaw: mean %.4f deg over %zu frames, sigma of the mean %.4f deg\n",
              rad_to_deg(mean), n, rad_to_deg(sigma_mean));
  EXPECT_LT(std::abs(mean - bias_rad), 3.0 * sigma_mean)
      << "mean " << rad_to_deg(mean) << " deg, sigma_mean " << rad_to_deg(sigma_mean) << " deg";
  // SensorHealth's running mean and spread: the same bias, and the spread of the INS noise.
  ASSERT_TRUE(health_seen);
  const auto h = collector.last_health();
  ASSERT_TRUE(h);
  const double hn = h->star_minus_base_count;
  EXPECT_LT(std::abs(h->star_minus_base_mean_rad[0] - bias_rad),
            3.0 * deg_to_rad(0.06) / std::sqrt(hn));
  EXPECT_GT(h->star_minus_base_spread_rad[0], deg_to_rad(0.02));
  EXPECT_LT(h->star_minus_base_spread_rad[0], deg_to_rad(0.1));
  EXPECT_GT(h->base_samples_accepted, 100u);
}

// Sends one BaseAttitude.
class Ins {
 public:
  Ins(const dds::Participant& p, std::string base_id)
      : topic_(p), writer_(p, topic_), base_id_(std::move(base_id)) {}
  void send(std::int64_t utc_ns, Eigen::Quaterniond q = Eigen::Quaterniond::Identity(),
            double sigma_rad = deg_to_rad(0.01)) {
    dds::BaseAttitude m{};
    dds::copy_bounded(m.base_id, base_id_);
    m.time = dds::timestamp_from_utc_posix_ns(utc_ns);
    m.q_ned_from_base[0] = q.w();
    m.q_ned_from_base[1] = q.x();
    m.q_ned_from_base[2] = q.y();
    m.q_ned_from_base[3] = q.z();
    for (double& s : m.sigma_rad) s = sigma_rad;
    dds::copy_bounded(m.source, "test-ins");
    writer_.write(m);
  }

 private:
  dds::Topic<dds::BaseAttitude> topic_;
  dds::Writer<dds::BaseAttitude> writer_;
  std::string base_id_;
};

TEST(DaemonBaseAttitude, BadInputIsNamedCountedAndSaidMissing) {
  const auto dir = scratch_dir("base-bad");
  const DaemonConfig config = ins_config("it-ins-bad");
  const auto config_file = write_config(dir, config);
  Collector collector(config.sensor_id);
  Ins ins(collector.participant(), config.sensor_id);
  ChildProcess daemon(daemon_argv(config_file), loopback_env(), dir / "startrackd");
  const auto reason_has = [&](const std::string& text) {
    return collector.wait_until(
        [&] {
          for (const auto& a : collector.attitudes()) {
            if (!a.base_reference_valid &&
                dds::to_string(a.base_reference_reason).find(text) != std::string::npos)
              return true;
          }
          return false;
        },
        30s);
  };
  // No sample yet: every attitude says so, none has a comparison.
  ASSERT_TRUE(reason_has("no base attitude sample")) << daemon.stderr_text();
  const auto latest_frame_ns = [&] { return collector.attitudes().back().frame_time.utc_posix_ns; };

  // Bad samples, one of each kind, about the current frames.
  const std::int64_t f = latest_frame_ns();
  ins.send(f);  // a good one first (the duplicate below repeats it)
  Eigen::Quaterniond nan = Eigen::Quaterniond::Identity();
  nan.x() = std::numeric_limits<double>::quiet_NaN();
  ins.send(f + 10'000'000, nan);
  ins.send(f + 10'000'000, Eigen::Quaterniond(2.0, 0.0, 0.0, 0.0));  // |q| = 2
  ins.send(f + 10'000'000, Eigen::Quaterniond::Identity(), 0.0);     // sigma 0
  ins.send(f);                                                       // duplicate
  ins.send(dds::utc_posix_ns_now() + 3'600'000'000'000);             // an hour ahead of the clock

  // A burst of 10,000 good samples over the next second of frame time (10 kHz).
  const std::int64_t burst0 = f + 20'000'000;
  for (int i = 0; i < 10'000; ++i) ins.send(burst0 + static_cast<std::int64_t>(i) * 100'000);
  // Then nothing: the frames after the burst's last second find the samples stale.
  ASSERT_TRUE(reason_has("stale")) << daemon.stderr_text();

  // A gap: two samples 3 s apart about frames still to come.
  const std::int64_t g = latest_frame_ns() + 2'000'000'000;
  ins.send(g - 1'500'000'000);
  ins.send(g + 1'500'000'000);
  ASSERT_TRUE(reason_has("gap")) << daemon.stderr_text();

  ASSERT_TRUE(collector.wait_until(
      [&] {
        const auto h = collector.last_health();
        return h && h->base_missing_gap > 0 && h->base_missing_stale > 0;
      },
      10s));
  EXPECT_TRUE(daemon.running()) << daemon.stderr_text();
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(10s).value_or(-1), 0) << daemon.stderr_text();

  const auto h = collector.last_health();
  ASSERT_TRUE(h);
  EXPECT_GE(h->base_refused_non_finite, 1u);
  EXPECT_GE(h->base_refused_not_rotation, 1u);
  EXPECT_GE(h->base_refused_bad_sigma, 1u);
  EXPECT_GE(h->base_refused_out_of_order, 1u);
  EXPECT_GE(h->base_refused_future, 1u);
  EXPECT_GE(h->base_missing_no_samples, 1u);
  // The burst: DDS keeps the newest 1024 of the reader's cache per poll; what reached the
  // series was taken (bounded by max_samples), none refused as out of order.
  EXPECT_GE(h->base_samples_accepted, 1000u);
  EXPECT_LE(h->base_refused_out_of_order, 2u);
  // Named in the log, once per reason (rate-limited).
  const std::string log = daemon.stderr_text();
  for (const char* reason : {"non_finite", "not_rotation", "bad_sigma", "out_of_order", "future"}) {
    EXPECT_NE(log.find(std::string("BaseAttitude refused (") + reason + ")"), std::string::npos)
        << reason << "\n"
        << log;
  }
  EXPECT_NE(log.find("no base reference (stale)"), std::string::npos) << log;
  EXPECT_NE(log.find("no base reference (gap)"), std::string::npos) << log;
  // Never a comparison without a reference, nor a reference guessed.
  for (const auto& a : collector.attitudes()) {
    if (!a.base_reference_valid) {
      EXPECT_FALSE(a.star_minus_base_valid);
      EXPECT_FALSE(dds::to_string(a.base_reference_reason).empty());
    }
  }
}

}  // namespace
}  // namespace startrack::testing
