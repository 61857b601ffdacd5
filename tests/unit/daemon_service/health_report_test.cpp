// daemon/service: SensorHealth's per-stage percentiles over a bounded window of frames (the
// last 10 s, at most max_frames), each stage from its own StageTimes field, the publish
// stage from the sink's measurement.
#include <gtest/gtest.h>

#include <chrono>

#include "daemon/service/health_report.hpp"

namespace startrack::daemon {
namespace {

using std::chrono::seconds;

StageTimes stages_of(double k) {
  StageTimes t;
  t.copy_s = 1e-6 * k;
  t.receive_s = 2e-6 * k;
  t.conditions_s = 3e-6 * k;
  t.extraction_s = 4e-6 * k;
  t.identification_s = 5e-6 * k;
  t.solve_s = 6e-6 * k;
  t.handoff_s = 7e-6 * k;
  t.publish_s = 8e-6 * k;
  return t;
}

TEST(StageWindow, PercentilesPerStageByNearestRank) {
  StageWindow w(seconds(10), 1024);
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 1; k <= 100; ++k) w.add(t0, stages_of(k));
  const StagePercentiles p = w.percentiles(t0);
  EXPECT_EQ(p.frames, 100u);
  // Nearest rank over 1..100: p50 = 50, p99 = 99; each stage its own field.
  EXPECT_DOUBLE_EQ(p.copy.p50_s, 50e-6);
  EXPECT_DOUBLE_EQ(p.copy.p99_s, 99e-6);
  EXPECT_DOUBLE_EQ(p.receive.p99_s, 2 * 99e-6);
  EXPECT_DOUBLE_EQ(p.conditions.p50_s, 3 * 50e-6);
  EXPECT_DOUBLE_EQ(p.extraction.p99_s, 4 * 99e-6);
  EXPECT_DOUBLE_EQ(p.identification.p50_s, 5 * 50e-6);
  EXPECT_DOUBLE_EQ(p.solve.p99_s, 6 * 99e-6);
  EXPECT_DOUBLE_EQ(p.handoff.p50_s, 7 * 50e-6);
  EXPECT_DOUBLE_EQ(p.publish.p99_s, 8 * 99e-6);
}

TEST(StageWindow, BoundedByCountAndByAge) {
  StageWindow w(seconds(10), 8);
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 1; k <= 20; ++k) w.add(t0, stages_of(k));
  StagePercentiles p = w.percentiles(t0);
  EXPECT_EQ(p.frames, 8u);                // the newest 8: 13..20
  EXPECT_DOUBLE_EQ(p.copy.p50_s, 16e-6);  // nearest rank 4 of 8
  EXPECT_DOUBLE_EQ(p.copy.max_s, 20e-6);
  w.add(t0 + seconds(6), stages_of(1000));
  p = w.percentiles(t0 + seconds(11));  // the first 8 are older than 10 s
  EXPECT_EQ(p.frames, 1u);
  EXPECT_DOUBLE_EQ(p.copy.p99_s, 1000e-6);
  EXPECT_EQ(w.percentiles(t0 + seconds(30)).frames, 0u);
  EXPECT_EQ(w.percentiles(t0 + seconds(30)).publish.p99_s, 0.0);
}

TEST(HealthReport, StageFieldsOfSensorHealth) {
  HealthReport report("S48");
  ProcessedFrame f;
  f.latency_s = 0.01;
  f.stages = stages_of(10);
  f.stages.publish_s = 0.0;  // as the pipeline hands it over: the sink adds its own
  report.record(f, 2.5e-4);
  report.record(f, 2.5e-4);
  const dds::SensorHealth h = report.report("replay", {}, {});
  EXPECT_EQ(h.stage_window_frames, 2u);
  EXPECT_DOUBLE_EQ(h.stage_copy_p50_s, 10e-6);
  EXPECT_DOUBLE_EQ(h.stage_receive_p99_s, 20e-6);
  EXPECT_DOUBLE_EQ(h.stage_conditions_p50_s, 30e-6);
  EXPECT_DOUBLE_EQ(h.stage_extraction_p99_s, 40e-6);
  EXPECT_DOUBLE_EQ(h.stage_identification_p50_s, 50e-6);
  EXPECT_DOUBLE_EQ(h.stage_solve_p99_s, 60e-6);
  EXPECT_DOUBLE_EQ(h.stage_handoff_p50_s, 70e-6);
  EXPECT_DOUBLE_EQ(h.stage_publish_p50_s, 2.5e-4);
  EXPECT_DOUBLE_EQ(h.stage_publish_p99_s, 2.5e-4);
  // The window is not the reporting interval: the next report still holds both frames.
  EXPECT_EQ(report.report("replay", {}, {}).stage_window_frames, 2u);
  EXPECT_DOUBLE_EQ(h.latency_p50_s, 0.01);
}

}  // namespace
}  // namespace startrack::daemon
