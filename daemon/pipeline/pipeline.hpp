#pragma once
// The daemon's frame pipeline:
//   acquisition thread: source.next_frame() -> daemon sequence number -> bounded queue
//                       (drop oldest when full, counted)
//   worker pool:        stale check -> the frame's conditions (once) -> solve::SolveSession
//                       (the model in use, the tracking prior, every attempt) -> result;
//                       a worker waiting for a frame helps the busy ones with their
//                       extraction's tiles (tile_helpers.hpp, PipelineOptions::tile_helpers)
//   publication:        reorder by sequence -> sink (DDS Attitude, calibration manager), run
//                       by the thread whose outcome completes the order (no thread hop:
//                       on a loaded machine each wake-up of another thread costs a
//                       scheduler slice, bench_daemon_load's handoff stage)
// Nothing here knows DDS or systemd: the daemon wires the sink and reads counters(). The
// model in use and the prior live in the session (core/solve/solve_session.hpp), not here.
//
// Threading: start() once, stop() once (from any thread); counters() and stalled() from any
// thread at any time. The sink runs on one thread at a time (serialised by a mutex: a worker,
// or the acquisition thread when its drop completes the order), in sequence order.
//
// Progress: each thread stamps a heartbeat (the acquisition thread at every return of
// source.next_frame(), frame or timeout, so a camera that is lost or reconnecting still
// beats; a worker while it holds one frame, the sink while it runs). stalled() names a thread
// that has not moved for longer than a bound: the daemon then stops pinging the watchdog.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/solve/frame_solver.hpp"
#include "core/solve/solve_session.hpp"
#include "daemon/pipeline/bounded_thread.hpp"
#include "daemon/pipeline/frame_queue.hpp"
#include "daemon/pipeline/reorder_buffer.hpp"
#include "daemon/pipeline/tile_helpers.hpp"
#include "plugins/frame_source.hpp"

namespace startrack::daemon {

struct PipelineOptions {
  int workers = 0;  // 0 = std::thread::hardware_concurrency()
  std::size_t queue_capacity = 4;
  double max_frame_age_s = 2.0;  // frames older than this when a worker takes them: dropped
  std::chrono::milliseconds acquisition_poll{200};
  // Idle workers run pieces of the busy workers' extraction (detection strips, star
  // measurements: image::TileRunner), so one frame uses every core the pool has. The stars
  // are the same either way; false: each frame's extraction on its own worker alone.
  bool tile_helpers = true;
};

// Where one frame's time went, stage by stage, seconds of the steady clock, each measured
// where it happens: receive and handoff by the pipeline, copy by the source (FrameInfo),
// conditions here, extraction, identification and solve by solve::FrameSolver (durations
// it returns), publish by the sink (the daemon's DDS writes; 0 until the sink reports it).
struct StageTimes {
  double copy_s = 0.0;            // pixels out of the camera buffer (the source's; 0: no copy)
  double receive_s = 0.0;         // host receive -> a worker takes the frame (hand-off, queue)
  double conditions_s = 0.0;      // the frame's time scales and site (solve::frame_conditions)
  double extraction_s = 0.0;      // image::extract_stars
  double identification_s = 0.0;  // tracking / lost-in-space
  double solve_s = 0.0;           // the attitude (Wahba, local level)
  double handoff_s = 0.0;  // the worker's end -> the sink gets it (earlier frames, the mutex)
  double publish_s = 0.0;  // the sink: Attitude written (filled by the daemon's sink)
};

// A frame as the publisher sees it (pixels released).
struct ProcessedFrame {
  std::uint64_t sequence = 0;  // daemon's: +1 per frame received from the source
  plugins::FrameInfo info;     // the frame's metadata as the source gave it
  // The frame's conditions, computed once by the worker and used by the solver; nullopt when
  // they could not be computed (a time outside the IERS table: the frame was refused).
  std::optional<solve::FrameConditions> conditions;
  solve::FrameSolution solution;
  std::string calibration_id;  // of the model the frame was solved through
  std::string model_name;
  // Latency from mid-exposure to the moment the publisher hands the frame to the sink: the
  // host receive time minus half the exposure, to now (steady clock), seconds.
  double latency_s = 0.0;
  StageTimes stages;  // publish_s is 0 here: the sink measures its own
};

// Monotonic counters since start, and the current queue state.
struct PipelineCounters {
  std::uint64_t received = 0;            // frames taken from the source
  std::uint64_t processed = 0;           // frames given to the sink (solved or not)
  std::uint64_t valid = 0;               // of those, status VALID
  std::uint64_t degraded = 0;            // of those, status DEGRADED
  std::uint64_t dropped_queue_full = 0;  // oldest frames dropped because workers were behind
  std::uint64_t dropped_stale = 0;       // older than max_frame_age_s when a worker took them
  std::uint64_t solver_errors = 0;       // frames the solver refused (e.g. wrong size)
  std::size_t queue_depth = 0;
  std::size_t queue_capacity = 0;
  int workers = 0;
};

// Maps a frame's UTC (POSIX ns) to what the solver needs (time scales with DUT1, the site).
using ConditionsProvider = std::function<solve::FrameConditions(std::int64_t utc_posix_ns)>;
using FrameSink = std::function<void(const ProcessedFrame&)>;
// Called (like the sink: one thread at a time, in order) for each dropped sequence number
// with its cause.
using DropSink = std::function<void(std::uint64_t sequence, const std::string& cause)>;

class Pipeline {
 public:
  // Keeps references to `source` and `session`, which must outlive the pipeline.
  Pipeline(plugins::FrameSource& source, solve::SolveSession& session, PipelineOptions options,
           ConditionsProvider conditions, FrameSink sink, DropSink drops = {});
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  void start();
  // Stops acquisition, lets the workers finish the frames already queued (the queue is
  // drained, not discarded, each frame published), joins every thread that ends by
  // `deadline` (the workers, told to end only once the thread before
  // them ended, get at least 0.2 s after that: at most deadline + 0.2 s in all). Returns the
  // names of the threads that did not ("acquisition", "worker 2"): they are detached,
  // still running, and the caller must end the process without destroying the pipeline (the
  // destructor would wait for them).
  std::vector<std::string> stop(std::chrono::steady_clock::time_point deadline =
                                    std::chrono::steady_clock::time_point::max());

  PipelineCounters counters() const;

  // The first thread that has made no progress for more than `bound_s` seconds, as a
  // sentence ("acquisition thread: source.next_frame() has not returned for 12.3 s"), or
  // nullopt when every thread moves. Before start() and after stop(): nullopt.
  std::optional<std::string> stalled(double bound_s) const;

 private:
  struct QueuedFrame {
    std::uint64_t sequence = 0;
    plugins::Frame frame;
  };
  struct Outcome {
    std::uint64_t sequence = 0;
    std::chrono::steady_clock::time_point done;  // when the worker posted it
    std::optional<ProcessedFrame> processed;     // nullopt = dropped
    std::string drop_cause;
  };

  void acquisition_loop();
  void worker_loop(int index);
  void post_outcome(Outcome outcome);
  void emit(std::uint64_t sequence, std::optional<Outcome>& outcome);

  void solve_frame(const QueuedFrame& item, ProcessedFrame& out);

  plugins::FrameSource& source_;
  solve::SolveSession& session_;
  PipelineOptions options_;
  ConditionsProvider conditions_;
  FrameSink sink_;
  DropSink drops_;

  DropOldestQueue<QueuedFrame> queue_;
  TileHelpers tile_helpers_{[this] { queue_.notify_waiters(); }};
  std::mutex order_mutex_;  // the reorder buffer and every sink call
  ReorderBuffer<Outcome> reorder_;

  std::atomic<bool> stopping_{false};
  std::atomic<std::uint64_t> received_{0}, processed_{0}, valid_{0}, degraded_{0},
      dropped_queue_full_{0}, dropped_stale_{0}, solver_errors_{0};
  int worker_count_ = 0;

  // Heartbeats, steady-clock nanoseconds: the acquisition thread's last return from the
  // source; the time each worker took its current frame (and the sink its call), 0 when idle.
  std::atomic<std::int64_t> acquisition_beat_ns_{0};
  std::unique_ptr<std::atomic<std::int64_t>[]> worker_busy_since_ns_;
  std::atomic<std::int64_t> publisher_busy_since_ns_{0};

  BoundedThread acquisition_;
  std::vector<BoundedThread> workers_;
  bool started_ = false;
  bool stopped_ = false;
};

}  // namespace startrack::daemon
