// Tests of adapters/ins_file: the JSON lines and CSV forms read the same sample, the writer's
// file reads back, heading/pitch/roll follow frames::BaseAngles, and errors name file and line.
#include "adapters/ins_file/ins_file.hpp"

#include <gtest/gtest.h>

#include <string>

#include "core/attitude/frames.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "tests/unit/daemon_config/temp_dir.hpp"

namespace startrack::ins_file {
namespace {

constexpr std::int64_t kT = 1'766'380'800'020'000'000;  // 2025-12-22T05:20:00.02Z

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return attitude::rotation_vector_of(a.conjugate() * b).norm();
}

TEST(InsFile, JsonLinesAndCsvReadTheSameSample) {
  test::TempDir dir;
  const frames::BaseAngles a{deg_to_rad(123.4), deg_to_rad(-2.5), deg_to_rad(8.75)};
  const Eigen::Quaterniond q(frames::ned_from_base_of(a));
  const auto json_file = dir.write(
      "ins.jsonl",
      "{\"utc\": \"2025-12-22T05:20:00.02Z\", \"heading_deg\": 123.4, \"pitch_deg\": -2.5, "
      "\"roll_deg\": 8.75, \"sigma_deg\": [0.01, 0.01, 0.05], \"source\": \"ins1\"}\n\n"
      "{\"utc_ns\": 1766380800040000000, \"q_ned_from_base\": [" +
          std::to_string(q.w()) + ", " + std::to_string(q.x()) + ", " + std::to_string(q.y()) +
          ", " + std::to_string(q.z()) + "], \"sigma_deg\": [0.01, 0.01, 0.05]}\n");
  const auto samples = read_ins_file(json_file);
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(samples[0].utc_ns, kT);
  EXPECT_EQ(samples[1].utc_ns, kT + 20'000'000);
  EXPECT_LT(angle_between(samples[0].q_ned_from_base, q), 1e-12);
  EXPECT_LT(angle_between(samples[1].q_ned_from_base.normalized(), q), 1e-5);  // 6 decimals
  EXPECT_NEAR(samples[0].sigma_rad.z(), deg_to_rad(0.05), 1e-15);
  EXPECT_EQ(samples[0].source, "ins1");
  EXPECT_EQ(samples[1].source, "ins.jsonl");  // default: the file name

  const auto csv_file = dir.write("ins.csv",
                                  "# an INS log\n"
                                  "utc,heading_deg,pitch_deg,roll_deg,sigma_x_deg,sigma_y_deg,"
                                  "sigma_z_deg,source\n"
                                  "2025-12-22T05:20:00.02Z,123.4,-2.5,8.75,0.01,0.01,0.05,ins1\n");
  const auto csv = read_ins_file(csv_file);
  ASSERT_EQ(csv.size(), 1u);
  EXPECT_EQ(csv[0].utc_ns, kT);
  EXPECT_LT(angle_between(csv[0].q_ned_from_base, q), 1e-12);
  EXPECT_NEAR(csv[0].sigma_rad.x(), deg_to_rad(0.01), 1e-15);
  EXPECT_EQ(csv[0].source, "ins1");
  const auto csv_q = dir.write("q.csv",
                               "utc_ns,qw,qx,qy,qz,sigma_x_deg,sigma_y_deg,sigma_z_deg\n"
                               "1766380800020000000,1,0,0,0,0.01,0.01,0.05\n");
  const auto cq = read_ins_file(csv_q);
  ASSERT_EQ(cq.size(), 1u);
  EXPECT_EQ(cq[0].utc_ns, kT);
  EXPECT_LT(angle_between(cq[0].q_ned_from_base, Eigen::Quaterniond::Identity()), 1e-15);
}

TEST(InsFile, WrittenFileReadsBack) {
  test::TempDir dir;
  std::vector<InsRecord> records;
  for (int i = 0; i < 3; ++i) {
    InsRecord r;
    r.sample.utc_ns = kT + i * 20'000'000;
    r.sample.q_ned_from_base = Eigen::Quaterniond(
        frames::ned_from_base_of({deg_to_rad(10.0 * i), deg_to_rad(1.0), deg_to_rad(-3.0)}));
    r.sample.sigma_rad = Eigen::Vector3d(1e-4, 2e-4, 9e-4);
    r.sample.source = "sim-ins";
    r.truth = frames::BaseAngles{deg_to_rad(10.0 * i), deg_to_rad(1.0), deg_to_rad(-3.0)};
    records.push_back(r);
  }
  const auto path = dir.path() / "ins.jsonl";
  write_ins_file(path, records);
  const auto back = read_ins_file(path);
  ASSERT_EQ(back.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back[i].utc_ns, records[i].sample.utc_ns);
    EXPECT_LT(angle_between(back[i].q_ned_from_base, records[i].sample.q_ned_from_base), 1e-15);
    EXPECT_NEAR((back[i].sigma_rad - records[i].sample.sigma_rad).norm(), 0.0, 1e-18);
    EXPECT_EQ(back[i].source, "sim-ins");
  }
}

TEST(InsFile, ErrorsNameFileAndLine) {
  test::TempDir dir;
  auto message_of = [&](const std::string& name, const std::string& text) {
    try {
      read_ins_file(dir.write(name, text));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string missing_sigma =
      message_of("a.jsonl",
                 "{\"utc_ns\": 1, \"q_ned_from_base\": [1,0,0,0], \"sigma_deg\": [1,1,1]}\n"
                 "{\"utc_ns\": 2, \"q_ned_from_base\": [1,0,0,0]}\n");
  EXPECT_NE(missing_sigma.find("a.jsonl:2: needs \"sigma_deg\""), std::string::npos)
      << missing_sigma;
  const std::string bad_number =
      message_of("b.csv",
                 "utc_ns,qw,qx,qy,qz,sigma_x_deg,sigma_y_deg,sigma_z_deg\n"
                 "1,1,0,0,0,0.01,0.01,0.05\n"
                 "2,1,0,zero,0,0.01,0.01,0.05\n");
  EXPECT_NE(bad_number.find("b.csv:3: column qy value 'zero' is not a number"), std::string::npos)
      << bad_number;
  const std::string no_attitude = message_of("c.csv", "utc,sigma_x_deg,sigma_y_deg,sigma_z_deg\n");
  EXPECT_NE(no_attitude.find("c.csv:1: the CSV header names no attitude"), std::string::npos)
      << no_attitude;
  const std::string bad_time = message_of(
      "d.jsonl",
      "{\"utc\": \"yesterday\", \"q_ned_from_base\": [1,0,0,0], \"sigma_deg\": [1,1,1]}\n");
  EXPECT_NE(bad_time.find("d.jsonl:1"), std::string::npos) << bad_time;
  const std::string not_json = message_of("e.jsonl", "{\"utc_ns\": 1,\n");
  EXPECT_NE(not_json.find("e.jsonl:1: not JSON"), std::string::npos) << not_json;
}

}  // namespace
}  // namespace startrack::ins_file
