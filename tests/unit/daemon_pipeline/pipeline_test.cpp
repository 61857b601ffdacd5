// daemon/pipeline: frames through the worker pool come out in order, every sequence number
// either published or dropped with a cause, counters consistent, the model swapped while
// frames flow, stop() drains. The frame source here is an in-test one serving pre-rendered
// frames (the real `sim` plugin is exercised end to end by tests/integration/daemon).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "core/attitude/wahba.hpp"
#include "daemon/pipeline/bounded_thread.hpp"
#include "daemon/pipeline/frame_queue.hpp"
#include "daemon/pipeline/pipeline.hpp"
#include "daemon/pipeline/reorder_buffer.hpp"
#include "daemon/pipeline/tile_helpers.hpp"
#include "tests/unit/solve/solve_test_support.hpp"

namespace startrack::daemon {
namespace {

using solve::testing::RenderedFrame;

class PrerenderedSource final : public plugins::FrameSource {
 public:
  PrerenderedSource(std::vector<RenderedFrame> frames, std::size_t total,
                    std::chrono::milliseconds period)
      : frames_(std::move(frames)), total_(total), period_(period) {}
  std::string name() const override { return "prerendered"; }
  std::optional<plugins::Frame> next_frame(std::chrono::milliseconds timeout) override {
    if (stopped_ || produced_ >= total_) {
      std::this_thread::sleep_for(std::min(timeout, std::chrono::milliseconds(5)));
      return std::nullopt;
    }
    std::this_thread::sleep_for(period_);
    const RenderedFrame& r = frames_[produced_ % frames_.size()];
    plugins::Frame f;
    f.source_sequence = produced_;
    f.pixels = r.pixels;
    f.bit_depth = 16;
    f.utc_mid_exposure_ns = static_cast<std::int64_t>(produced_);  // index: truth lookup
    f.time_source = plugins::FrameTimeSource::kSimulated;
    f.received = std::chrono::steady_clock::now();
    f.exposure_s = 0.1;
    f.origin = "rendered";
    ++produced_;
    return f;
  }
  void stop() override { stopped_ = true; }
  plugins::SourceHealth health() const override { return {}; }
  std::size_t produced() const { return produced_; }

 private:
  std::vector<RenderedFrame> frames_;
  std::size_t total_;
  std::chrono::milliseconds period_;
  std::atomic<std::size_t> produced_{0};
  std::atomic<bool> stopped_{false};
};

std::vector<RenderedFrame> some_frames() {
  std::vector<RenderedFrame> frames;
  for (int i = 0; i < 4; ++i) {
    frames.push_back(solve::testing::render(30.0 + 50.0 * i, -20.0 + 15.0 * i, 10.0 * i,
                                            static_cast<std::uint64_t>(100 + i)));
  }
  return frames;
}

solve::ModelInUse true_model() {
  return {std::make_shared<const calib::SensorModel>(solve::testing::wide_sensor().true_model()),
          "truth"};
}

TEST(DropOldestQueue, DropsTheOldestAndDrainsAfterClose) {
  DropOldestQueue<int> q(2);
  EXPECT_FALSE(q.push(1));
  EXPECT_FALSE(q.push(2));
  const auto dropped = q.push(3);
  ASSERT_TRUE(dropped);
  EXPECT_EQ(*dropped, 1);
  q.close();
  EXPECT_EQ(q.push(4).value_or(-1), 4);  // refused after close, handed back
  EXPECT_EQ(q.pop().value_or(-1), 2);
  EXPECT_EQ(q.pop().value_or(-1), 3);
  EXPECT_FALSE(q.pop());
}

TEST(ReorderBuffer, EmitsInOrderIncludingDrops) {
  ReorderBuffer<int> r;
  std::vector<std::pair<std::uint64_t, int>> out;
  const auto emit = [&](std::uint64_t s, std::optional<int>& v) {
    out.emplace_back(s, v.value_or(-1));
  };
  r.offer(2, 20, emit);
  r.offer(1, std::nullopt, emit);
  EXPECT_TRUE(out.empty());
  r.offer(0, 0, emit);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0], std::make_pair(std::uint64_t{0}, 0));
  EXPECT_EQ(out[1], std::make_pair(std::uint64_t{1}, -1));
  EXPECT_EQ(out[2], std::make_pair(std::uint64_t{2}, 20));
  r.offer(1, 5, emit);  // late duplicate: ignored
  EXPECT_EQ(out.size(), 3u);
}

TEST(Pipeline, EveryFrameInOrderAndOnTruth) {
  const std::vector<RenderedFrame> frames = some_frames();
  PrerenderedSource source(frames, 12, std::chrono::milliseconds(20));
  std::mutex m;
  std::vector<ProcessedFrame> published;
  PipelineOptions options;
  options.workers = 2;
  options.queue_capacity = 64;  // no drops in this test
  options.max_frame_age_s = 60.0;
  solve::SolveSession session(solve::testing::database(), {}, true_model());
  std::atomic<int> conditions_computed{0};
  Pipeline pipeline(
      source, session, options,
      [&](std::int64_t) {
        ++conditions_computed;
        solve::FrameConditions c;
        c.time = astro::time_scales_from_utc(*frames[0].truth.utc, 0.0, "test");
        return c;
      },
      [&](const ProcessedFrame& p) {
        std::lock_guard lock(m);
        published.push_back(p);
      });
  pipeline.start();
  for (int i = 0; i < 400 && source.produced() < 12; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  pipeline.stop();  // drains
  ASSERT_EQ(published.size(), 12u);
  for (std::size_t i = 0; i < published.size(); ++i) {
    const ProcessedFrame& p = published[i];
    EXPECT_EQ(p.sequence, i);
    ASSERT_EQ(p.solution.status, solve::SolveStatus::kValid) << p.solution.reason;
    const RenderedFrame& truth = frames[static_cast<std::size_t>(p.info.utc_mid_exposure_ns) % 4];
    // The conditions the solver used travel with the frame (computed once, on the worker).
    ASSERT_TRUE(p.conditions && p.conditions->time);
    EXPECT_EQ(p.conditions->time->utc.jd1, frames[0].truth.utc->jd1);
    EXPECT_EQ(p.info.origin, "rendered");
    EXPECT_TRUE(p.solution.true_attitude);
    const Eigen::Vector3d e =
        attitude::attitude_error_rad(p.solution.base_from_icrs, truth.truth.base_from_icrs);
    EXPECT_LT(e.dot(p.solution.covariance_rad2.inverse() * e), 16.3) << "frame " << i;
    EXPECT_EQ(p.calibration_id, "truth");
    EXPECT_GT(p.latency_s, 0.0);
    // Stage times: each measured where it happens, disjoint intervals of the frame's path,
    // so each is >= 0, those of a solved frame's work are > 0, and together they stay within
    // the latency beyond the half exposure (1 us for the clock reads' rounding).
    const StageTimes& t = p.stages;
    EXPECT_EQ(t.copy_s, 0.0);     // this source copies nothing after `received`
    EXPECT_EQ(t.publish_s, 0.0);  // the sink measures its own
    EXPECT_GE(t.receive_s, 0.0);
    EXPECT_GE(t.conditions_s, 0.0);
    EXPECT_GT(t.extraction_s, 0.0);
    EXPECT_GT(t.identification_s, 0.0);
    EXPECT_GT(t.solve_s, 0.0);
    EXPECT_GE(t.handoff_s, 0.0);
    EXPECT_DOUBLE_EQ(t.extraction_s, 1e-3 * p.solution.t_extract_ms);
    const double sum = t.copy_s + t.receive_s + t.conditions_s + t.extraction_s +
                       t.identification_s + t.solve_s + t.handoff_s;
    EXPECT_LE(sum, p.latency_s - 0.5 * p.info.exposure_s + 1e-6) << "frame " << i;
  }
  const PipelineCounters c = pipeline.counters();
  EXPECT_EQ(c.received, 12u);
  EXPECT_EQ(c.processed, 12u);
  EXPECT_EQ(c.valid, 12u);
  EXPECT_EQ(c.dropped_queue_full + c.dropped_stale, 0u);
  EXPECT_EQ(c.workers, 2);
  EXPECT_EQ(conditions_computed.load(), 12);
}

TEST(Pipeline, OverloadDropsAreCountedAndEverySequenceIsAccountedFor) {
  const std::vector<RenderedFrame> frames = some_frames();
  // Frames every 1 ms against a worker that takes more than 10 ms a frame (a solve of this
  // frame takes ~1-2 ms, so the sink below holds the one worker 10 ms, as a slow consumer
  // would: the sink runs on the worker whose frame completes the order): the queue of 1 must
  // overflow whatever the machine's speed.
  PrerenderedSource source(frames, 40, std::chrono::milliseconds(1));
  std::mutex m;
  std::map<std::uint64_t, std::string> outcome;  // sequence -> "published" or drop cause
  std::vector<std::uint64_t> order;
  PipelineOptions options;
  options.workers = 1;
  options.queue_capacity = 1;
  options.max_frame_age_s = 60.0;
  solve::SolveSession session(solve::testing::database(), {}, true_model());
  Pipeline pipeline(
      source, session, options, {},
      [&](const ProcessedFrame& p) {
        {
          std::lock_guard lock(m);
          outcome[p.sequence] = "published";
          order.push_back(p.sequence);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      },
      [&](std::uint64_t s, const std::string& cause) {
        std::lock_guard lock(m);
        outcome[s] = cause;
        order.push_back(s);
      });
  pipeline.start();
  for (int i = 0; i < 400 && source.produced() < 40; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  pipeline.stop();
  const PipelineCounters c = pipeline.counters();
  EXPECT_EQ(c.received, 40u);
  EXPECT_GT(c.dropped_queue_full, 0u);
  EXPECT_EQ(c.processed + c.dropped_queue_full + c.dropped_stale, c.received);
  ASSERT_EQ(outcome.size(), 40u);  // every sequence number 0..39, none lost uncounted
  for (std::size_t i = 0; i < order.size(); ++i) EXPECT_EQ(order[i], i);
  std::size_t drops = 0;
  for (const auto& [s, what] : outcome) drops += what == "queue_full" ? 1u : 0u;
  EXPECT_EQ(drops, c.dropped_queue_full);
}

// TileHelpers: every piece runs exactly once; a helper thread that calls help() runs pieces
// of the posted job at the same time as its owner (each of the two pieces waits until both
// have started: run alone they would wait out the 20 s bound and fail); a piece's exception
// reaches run()'s caller.
TEST(TileHelpers, HelpersRunPiecesConcurrentlyAndEachOnce) {
  std::mutex m;
  std::condition_variable cv;
  bool stop = false;
  TileHelpers helpers([&] {
    { std::lock_guard lock(m); }
    cv.notify_all();
  });
  std::thread helper([&] {
    std::unique_lock lock(m);
    while (true) {
      cv.wait(lock, [&] { return stop || helpers.pending(); });
      if (stop) return;
      lock.unlock();
      helpers.help();
      lock.lock();
    }
  });
  {
    std::mutex pm;
    std::condition_variable both;
    int started = 0;
    std::vector<std::thread::id> ran_on(2);
    helpers.run(2, [&](int i) {
      std::unique_lock lock(pm);
      ++started;
      ran_on[static_cast<std::size_t>(i)] = std::this_thread::get_id();
      both.notify_all();
      EXPECT_TRUE(both.wait_for(lock, std::chrono::seconds(20), [&] { return started == 2; }));
    });
    EXPECT_EQ(started, 2);
    EXPECT_NE(ran_on[0], ran_on[1]);
  }
  std::vector<std::atomic<int>> runs(500);
  for (int round = 0; round < 20; ++round) {
    helpers.run(500, [&](int i) { ++runs[static_cast<std::size_t>(i)]; });
  }
  for (const std::atomic<int>& r : runs) EXPECT_EQ(r.load(), 20);
  EXPECT_THROW(helpers.run(64,
                           [](int i) {
                             if (i == 37) throw std::runtime_error("piece 37");
                           }),
               std::runtime_error);
  {
    std::lock_guard lock(m);
    stop = true;
  }
  cv.notify_all();
  helper.join();
  EXPECT_FALSE(helpers.pending());
}

// The pipeline with its idle workers helping (the default) publishes the same solutions as
// with each frame's extraction on its own worker: frames 80 ms apart, so each is solved
// before the next arrives (the tracking prior is then the same in both runs) while the
// other worker is idle and helps.
TEST(Pipeline, TileHelpersLeaveTheSolutionsUnchanged) {
  const std::vector<RenderedFrame> frames = some_frames();
  std::vector<std::vector<ProcessedFrame>> runs;
  for (const bool helped : {true, false}) {
    PrerenderedSource source(frames, 6, std::chrono::milliseconds(80));
    std::mutex m;
    std::vector<ProcessedFrame> published;
    PipelineOptions options;
    options.workers = 2;
    options.queue_capacity = 64;
    options.max_frame_age_s = 60.0;
    options.tile_helpers = helped;
    solve::SolveSession session(solve::testing::database(), {}, true_model());
    Pipeline pipeline(source, session, options, {}, [&](const ProcessedFrame& p) {
      std::lock_guard lock(m);
      published.push_back(p);
    });
    pipeline.start();
    for (int i = 0; i < 1000 && source.produced() < 6; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    pipeline.stop();
    ASSERT_EQ(published.size(), 6u);
    runs.push_back(std::move(published));
  }
  for (std::size_t i = 0; i < 6; ++i) {
    const solve::FrameSolution& a = runs[0][i].solution;
    const solve::FrameSolution& b = runs[1][i].solution;
    EXPECT_EQ(a.status, b.status) << "frame " << i;
    EXPECT_EQ(a.stars_extracted, b.stars_extracted) << "frame " << i;
    EXPECT_EQ(a.base_from_icrs, b.base_from_icrs) << "frame " << i;
  }
}

TEST(Pipeline, ModelSwapTakesEffectForLaterFrames) {
  const std::vector<RenderedFrame> frames = some_frames();
  PrerenderedSource source(frames, 10, std::chrono::milliseconds(30));
  std::mutex m;
  std::vector<std::string> ids;
  PipelineOptions options;
  options.workers = 2;
  options.queue_capacity = 64;
  options.max_frame_age_s = 60.0;
  const auto nominal = std::make_shared<const calib::SensorModel>(calib::SensorModel::nominal(
      calib::SensorModelType::kPhysical, solve::testing::wide_sensor().nominal_geometry()));
  solve::SolveSession session(solve::testing::database(), {}, {nominal, "nominal"});
  Pipeline pipeline(source, session, options, {}, [&](const ProcessedFrame& p) {
    std::lock_guard lock(m);
    ids.push_back(p.calibration_id);
  });
  pipeline.start();
  while (source.produced() < 4) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  session.set_model(true_model());
  for (int i = 0; i < 400 && source.produced() < 10; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  pipeline.stop();
  ASSERT_EQ(ids.size(), 10u);
  EXPECT_EQ(ids.front(), "nominal");
  EXPECT_EQ(ids.back(), "truth");
}

// A source whose next_frame() blocks, ignoring stop(), until the test releases it (a camera
// driver or a blocking open(2) stuck in the acquisition thread).
class BlockedSource final : public plugins::FrameSource {
 public:
  std::string name() const override { return "blocked"; }
  std::optional<plugins::Frame> next_frame(std::chrono::milliseconds timeout) override {
    std::unique_lock lock(mutex_);
    if (calls_++ == 0) {
      released_.wait(lock, [&] { return release_; });
    } else {
      released_.wait_for(lock, timeout, [&] { return false; });
    }
    return std::nullopt;
  }
  void stop() override {}  // the stuck call does not listen
  plugins::SourceHealth health() const override { return {}; }
  void release() {
    std::lock_guard lock(mutex_);
    release_ = true;
    released_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable released_;
  bool release_ = false;
  int calls_ = 0;
};

TEST(Pipeline, AStuckSourceIsNamedAndStopIsBounded) {
  BlockedSource source;
  solve::SolveSession session(solve::testing::database(), {}, true_model());
  PipelineOptions options;
  options.workers = 1;
  Pipeline pipeline(source, session, options, {}, {});
  pipeline.start();
  EXPECT_FALSE(pipeline.stalled(0.3).has_value());  // just started: within the bound
  const auto t0 = std::chrono::steady_clock::now();
  while (!pipeline.stalled(0.3) &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const std::optional<std::string> stall = pipeline.stalled(0.3);
  ASSERT_TRUE(stall.has_value());
  EXPECT_NE(stall->find("acquisition thread"), std::string::npos) << *stall;
  const double waited_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(waited_s, 0.25);  // not before the bound (10 ms polling)

  const auto t_stop = std::chrono::steady_clock::now();
  const std::vector<std::string> abandoned = pipeline.stop(t_stop + std::chrono::milliseconds(300));
  const double stop_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_stop).count();
  EXPECT_EQ(abandoned, std::vector<std::string>{"acquisition"});
  EXPECT_LT(stop_s, 1.0);  // 0.3 s bound; the workers end at once
  source.release();        // the destructor then waits for the abandoned thread's end
}

TEST(BoundedThread, JoinsWhatEndsAndAbandonsWhatDoesNot) {
  BoundedThread quick("quick", [] {});
  EXPECT_TRUE(quick.join_until(std::chrono::steady_clock::now() + std::chrono::seconds(5)));
  std::atomic<bool> go{false};
  BoundedThread slow("slow", [&] {
    while (!go) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  });
  EXPECT_FALSE(slow.join_until(std::chrono::steady_clock::now() + std::chrono::milliseconds(50)));
  go = true;
  slow.wait_forever();  // the detached thread's end is still seen
}

}  // namespace
}  // namespace startrack::daemon
