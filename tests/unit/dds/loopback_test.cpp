// Writer -> reader in one process on loopback, for each type: every field arrives unchanged.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <thread>
#include <vector>

#include "adapters/dds/json.hpp"
#include "adapters/dds/topic.hpp"
#include "tests/unit/dds/samples.hpp"
#include "tests/unit/dds/test_domain.hpp"

namespace startrack::dds {
namespace {

using namespace std::chrono_literals;

// Writes `sent` and takes until as many samples of `sensor_id` arrived (or 5 s passed).
template <typename T>
std::vector<T> round_trip(const std::vector<T>& sent, const std::string& sensor_id) {
  Participant p(test::own_domain_id());
  Topic<T> topic(p);
  Reader<T> reader(p, topic);
  Writer<T> writer(p, topic);
  EXPECT_TRUE(writer.wait_for_readers(1, 5000ms));
  EXPECT_TRUE(reader.wait_for_writers(1, 5000ms));
  for (const T& s : sent) writer.write(s);
  std::vector<T> got;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (got.size() < sent.size() && std::chrono::steady_clock::now() < deadline) {
    if (!reader.wait(100ms)) continue;
    for (const T& s : reader.take()) {
      if (to_string(s.sensor_id) == sensor_id) got.push_back(s);
    }
  }
  return got;
}

TEST(DdsLoopback, AttitudeEveryField) {
  const std::string id = test::own_sensor_id("att");
  std::vector<Attitude> sent;
  for (std::uint64_t k = 0; k < 5; ++k) sent.push_back(test::make_attitude(id, 100 + k));
  const std::vector<Attitude> got = round_trip(sent, id);
  ASSERT_EQ(got.size(), sent.size());
  for (std::size_t k = 0; k < got.size(); ++k) {
    const Attitude& a = got[k];
    const Attitude& e = sent[k];
    EXPECT_EQ(a.sequence, e.sequence);
    EXPECT_EQ(a.frame_time.utc_posix_ns, e.frame_time.utc_posix_ns);
    EXPECT_EQ(a.frame_time.tai_ns, e.frame_time.tai_ns);
    EXPECT_EQ(a.time_source, e.time_source);
    EXPECT_EQ(a.status, e.status);
    EXPECT_EQ(a.mode, e.mode);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(a.q_base_from_icrs[i], e.q_base_from_icrs[i]);
    for (int i = 0; i < 9; ++i) EXPECT_EQ(a.covariance_rad2[i], e.covariance_rad2[i]);
    EXPECT_EQ(a.local_level_valid, e.local_level_valid);
    EXPECT_EQ(a.stars_extracted, e.stars_extracted);
    EXPECT_EQ(a.stars_matched, e.stars_matched);
    EXPECT_EQ(a.latency_ns, e.latency_ns);
    EXPECT_EQ(to_string(a.calibration_id), to_string(e.calibration_id));
    EXPECT_EQ(to_string(a.sensor_model), to_string(e.sensor_model));
    EXPECT_EQ(to_string(a.reason), to_string(e.reason));
    // Every remaining double (and the above again) through the JSON of the CLI.
    EXPECT_EQ(attitude_to_json(a), attitude_to_json(e));
  }
}

TEST(DdsLoopback, CalibrationRequestEveryField) {
  const std::string id = test::own_sensor_id("req");
  const std::vector<CalibrationRequest> sent{test::make_request(id, "r1"),
                                             test::make_request(id, "r2")};
  const auto got = round_trip(sent, id);
  ASSERT_EQ(got.size(), 2U);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(request_to_json(got[k]), request_to_json(sent[k]));
    EXPECT_EQ(got[k].dut1_s, sent[k].dut1_s);
    EXPECT_EQ(got[k].site_lon_rad, sent[k].site_lon_rad);
  }
}

TEST(DdsLoopback, CalibrationStatusEveryField) {
  const std::string id = test::own_sensor_id("st");
  const std::vector<CalibrationStatus> sent{
      test::make_status(id, "r1", startrack_CALIBRATION_DRY_RUN_DONE)};
  const auto got = round_trip(sent, id);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(status_to_json(got[0]), status_to_json(sent[0]));
  EXPECT_EQ(got[0].progress, sent[0].progress);
  EXPECT_EQ(got[0].rms_before_rad, sent[0].rms_before_rad);
}

TEST(DdsLoopback, SensorHealthEveryField) {
  const std::string id = test::own_sensor_id("h");
  const std::vector<SensorHealth> sent{test::make_health(id)};
  const auto got = round_trip(sent, id);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(health_to_json(got[0]), health_to_json(sent[0]));
}

TEST(DdsLoopback, TakeHonoursItsMaximumAndKeepsTheRest) {
  Participant p(test::own_domain_id());
  Topic<CalibrationRequest> topic(p);
  Reader<CalibrationRequest> reader(p, topic);
  Writer<CalibrationRequest> writer(p, topic);
  ASSERT_TRUE(writer.wait_for_readers(1, 5000ms));
  const std::string id = test::own_sensor_id("max");
  for (int k = 0; k < 5; ++k) writer.write(test::make_request(id, "r" + std::to_string(k)));
  std::vector<CalibrationRequest> got;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  // Wait until all five are in the cache, then take 2 + the rest.
  while (std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);
    std::array<void*, 8> buf{};
    std::array<dds_sample_info_t, 8> info{};
    const dds_return_t n = dds_read(reader.handle(), buf.data(), info.data(), 8, 8);
    ASSERT_GE(n, 0);
    if (n > 0) dds_return_loan(reader.handle(), buf.data(), n);
    if (n == 5) break;
  }
  EXPECT_EQ(reader.take(2).size(), 2U);
  const auto rest = reader.take();
  ASSERT_EQ(rest.size(), 3U);
  EXPECT_EQ(to_string(rest[0].request_id), "r2");
  EXPECT_EQ(to_string(rest[2].request_id), "r4");
  EXPECT_FALSE(reader.wait(10ms));  // nothing left
}

TEST(DdsLoopback, WaitTimesOutWhenNothingIsSent) {
  Participant p(test::own_domain_id());
  Topic<Attitude> topic(p);
  Reader<Attitude> reader(p, topic);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(reader.wait(50ms));
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 45ms);
  EXPECT_TRUE(reader.take().empty());
}

}  // namespace
}  // namespace startrack::dds
