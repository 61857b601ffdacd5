// A Fast DDS 2.9 subscriber (types from fastddsgen on the same IDL) receives the Attitude
// samples startrack's Cyclone DDS wrappers publish, every field with exactly the value sent.
// Both are real processes on 127.0.0.1, in a DDS domain of this test's own.
#include <gtest/gtest.h>

#include <set>

#include "tests/integration/fastdds/attitude_pattern.hpp"
#include "tests/integration/fastdds/child_process.hpp"

namespace startrack::dds {
namespace {

using namespace std::chrono_literals;

TEST(FastDdsInterop, FastDdsReadsCycloneAttitudeExactly) {
  const std::string domain = std::to_string(200 + getpid() % 30);  // 200..229
  const std::string sensor = "interop-" + std::to_string(getpid());
  constexpr int kWanted = 30;
  startrack::test::ChildProcess subscriber(
      {FASTDDS_SUBSCRIBER, "--count", std::to_string(kWanted), "--timeout", "40",
       "--expect-sensor-id", sensor, "--domain", domain},
      true);
  startrack::test::ChildProcess publisher(
      {CYCLONE_PUBLISHER, "--sensor-id", sensor, "--count", "400", "--rate-hz", "40", "--domain",
       domain, "--wait-readers", "30"},
      false);
  std::vector<nlohmann::json> got;
  while (got.size() < kWanted) {
    const auto line = subscriber.read_line(45s);
    if (!line) break;
    got.push_back(nlohmann::json::parse(*line));
  }
  EXPECT_EQ(subscriber.wait_exit(5s), std::optional<int>(0));
  ASSERT_EQ(got.size(), static_cast<std::size_t>(kWanted));

  std::uint64_t previous = 0;
  std::set<int> statuses, modes, sources;
  std::set<bool> level;
  for (const nlohmann::json& j : got) {
    const auto seq = j.at("sequence").get<std::uint64_t>();
    EXPECT_GT(seq, previous) << "samples out of order";
    previous = seq;
    const nlohmann::json expected = test::attitude_raw_json(test::attitude_pattern(sensor, seq));
    EXPECT_EQ(j, expected) << "sequence " << seq << "\n got      " << j.dump() << "\n expected "
                           << expected.dump();
    statuses.insert(j.at("status").get<int>());
    modes.insert(j.at("mode").get<int>());
    sources.insert(j.at("time_source").get<int>());
    level.insert(j.at("local_level_valid").get<bool>());
  }
  // Every enumerator and both booleans went through (not only zeros).
  EXPECT_EQ(statuses.size(), 4U);
  EXPECT_EQ(modes.size(), 2U);
  EXPECT_EQ(sources.size(), 4U);
  EXPECT_EQ(level.size(), 2U);
}

}  // namespace
}  // namespace startrack::dds
