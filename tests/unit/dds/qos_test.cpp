// The QoS of each topic as seen by a late joiner, and the incompatibility a foreign
// subscriber meets when it asks for more than the topic offers.
#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <thread>

#include "adapters/dds/topic.hpp"
#include "tests/unit/dds/samples.hpp"
#include "tests/unit/dds/test_domain.hpp"

namespace startrack::dds {
namespace {

using namespace std::chrono_literals;

// Everything of sensors starting with `prefix` a reader created now receives within `wait`.
template <typename T>
std::vector<T> late_joiner_gets(const std::string& prefix, std::chrono::milliseconds wait) {
  Participant p(test::own_domain_id());  // a second participant, as a separate subscriber
  Topic<T> topic(p);
  Reader<T> reader(p, topic);
  std::vector<T> got;
  const auto deadline = std::chrono::steady_clock::now() + wait;
  while (std::chrono::steady_clock::now() < deadline) {
    if (!reader.wait(20ms)) continue;
    for (const T& s : reader.take()) {
      if (to_string(s.sensor_id).rfind(prefix, 0) == 0) got.push_back(s);
    }
  }
  return got;
}

TEST(DdsQos, LateCalibrationStatusReaderGetsTheLastStatePerSensor) {
  const std::string prefix = test::own_sensor_id("late");
  Participant p(test::own_domain_id());
  Topic<CalibrationStatus> topic(p);
  Writer<CalibrationStatus> writer(p, topic);
  writer.write(test::make_status(prefix + "-A", "r1", startrack_CALIBRATION_COLLECTING));
  writer.write(test::make_status(prefix + "-A", "r1", startrack_CALIBRATION_FITTING));
  writer.write(test::make_status(prefix + "-A", "r1", startrack_CALIBRATION_APPLIED));
  writer.write(test::make_status(prefix + "-B", "r7", startrack_CALIBRATION_COLLECTING));
  writer.write(test::make_status(prefix + "-B", "r8", startrack_CALIBRATION_FAILED));
  const auto got = late_joiner_gets<CalibrationStatus>(prefix, 500ms);
  std::map<std::string, std::vector<CalibrationStatus>> by_sensor;
  for (const auto& s : got) by_sensor[to_string(s.sensor_id)].push_back(s);
  ASSERT_EQ(by_sensor.size(), 2U);
  ASSERT_EQ(by_sensor[prefix + "-A"].size(), 1U);  // keep last 1 per key
  EXPECT_EQ(by_sensor[prefix + "-A"][0].state, startrack_CALIBRATION_APPLIED);
  ASSERT_EQ(by_sensor[prefix + "-B"].size(), 1U);
  EXPECT_EQ(by_sensor[prefix + "-B"][0].state, startrack_CALIBRATION_FAILED);
  EXPECT_EQ(to_string(by_sensor[prefix + "-B"][0].request_id), "r8");
}

TEST(DdsQos, LateSensorHealthReaderGetsTheLastHealth) {
  const std::string prefix = test::own_sensor_id("lateh");
  Participant p(test::own_domain_id());
  Topic<SensorHealth> topic(p);
  Writer<SensorHealth> writer(p, topic);
  SensorHealth h = test::make_health(prefix);
  h.frames_received = 1;
  writer.write(h);
  h.frames_received = 2;
  writer.write(h);
  const auto got = late_joiner_gets<SensorHealth>(prefix, 500ms);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].frames_received, 2U);
}

TEST(DdsQos, LateAttitudeAndRequestReadersGetNothingOld) {
  const std::string prefix = test::own_sensor_id("latev");
  Participant p(test::own_domain_id());
  Topic<Attitude> att_topic(p);
  Writer<Attitude> att(p, att_topic);
  Topic<CalibrationRequest> req_topic(p);
  Writer<CalibrationRequest> req(p, req_topic);
  att.write(test::make_attitude(prefix, 1));
  req.write(test::make_request(prefix, "old"));
  // Volatile: neither an old attitude nor an old request reaches a later subscriber (a
  // daemon that starts after a request was sent must not act on it).
  EXPECT_TRUE(late_joiner_gets<Attitude>(prefix, 300ms).empty());
  EXPECT_TRUE(late_joiner_gets<CalibrationRequest>(prefix, 300ms).empty());
}

TEST(DdsQos, AReliableAttitudeReaderIsRefused) {
  Participant p(test::own_domain_id());
  Topic<Attitude> topic(p);
  Writer<Attitude> writer(p, topic);
  Qos reliable = topic_qos(TopicId::kAttitude);
  dds_qset_reliability(reliable.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  Entity reader(check(dds_create_reader(p.handle(), topic.handle(), reliable.get(), nullptr),
                      "dds_create_reader"));
  const auto deadline = std::chrono::steady_clock::now() + 2s;
  while (requested_incompatible_qos_count(reader.handle()) == 0 &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_GE(requested_incompatible_qos_count(reader.handle()), 1U);
  EXPECT_EQ(matched_writers(reader.handle()), 0U);
  EXPECT_GE(writer.incompatible_qos_count(), 1U);
  // ... while a best-effort one matches at once.
  Reader<Attitude> ok(p, topic);
  EXPECT_TRUE(ok.wait_for_writers(1, 2000ms));
}

}  // namespace
}  // namespace startrack::dds
