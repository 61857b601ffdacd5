#pragma once
// The application layer of solving, shared by `startrack solve` and startrackd: the
// FrameSolver with every attempt, the ONE slot holding the sensor model in use, and the
// tracking prior (the previous identification only, propagated at the body rate of the last
// two). The CLI keeps files, options and printing around it; the daemon keeps threads,
// queues, DDS and systemd. Frame conditions come in computed once per frame
// (core/solve/frame_conditions.hpp) and go out with the result.
//
// Threading: solve(), set_model(), model() may be called from any number of threads at
// once. Core starts no thread; the model slot and the prior are each one small value behind
// its own std::mutex, held only to copy a shared_ptr or a 3x3 matrix, never while solving.
// The lock lives here rather than in the daemon because the prior is read before and
// written after a solve that must run unlocked (the daemon's workers solve concurrently):
// a pure object would need a three-step prepare/solve/record protocol that each caller
// could get wrong; the CLI pays one uncontended lock per image.

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/calib/sensor_model.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/solve/frame_solver.hpp"

namespace startrack::solve {

// The sensor model in use, immutable, shared by pointer: a refit swaps in a new one and each
// frame uses whichever was current when its solve started.
struct ModelInUse {
  std::shared_ptr<const calib::SensorModel> model;  // nullptr = uncalibrated (frame_solver.hpp)
  std::string calibration_id;  // "configured-...", the calibration's id, or "" (uncalibrated)
};

// One frame's result, with what it went through.
struct SessionResult {
  FrameSolution solution;
  ModelInUse model;         // the model the frame was solved through
  bool propagated = false;  // the prior was propagated at the body rate to this frame's time
};

class SolveSession {
 public:
  // Keeps a reference to `db`, which must outlive the session.
  SolveSession(const ident::PatternDatabase& db, SolverOptions options, ModelInUse initial);

  // `sequence` orders frames (the newest solved one becomes the prior; frames may finish
  // out of order); `utc_posix_ns` (nullopt = unknown) lets the prior be propagated at the
  // body rate of the two latest consecutive solutions, when both are within kMaxRateAge_s.
  // Throws as FrameSolver::solve does.
  SessionResult solve(const image::ImageView& pixels, int bit_depth, std::uint64_t sequence,
                      std::optional<std::int64_t> utc_posix_ns, const FrameConditions& conditions);

  // The same from a list of star positions (FrameSolver::solve_centroids) measured on a
  // `width_px` x `height_px` frame.
  SessionResult solve_centroids(const std::vector<Centroid>& centroids, int width_px, int height_px,
                                std::uint64_t sequence, std::optional<std::int64_t> utc_posix_ns,
                                const FrameConditions& conditions);
  void set_model(ModelInUse model);
  ModelInUse model() const;
  const FrameSolver& solver() const { return solver_; }

  // The prior the next frame at `utc_posix_ns` would track from (nullopt: none yet).
  std::optional<TrackingPrior> prior_for(std::optional<std::int64_t> utc_posix_ns,
                                         bool* propagated = nullptr) const;

  // Body-rate propagation only over gaps shorter than this (s).
  static constexpr double kMaxRateAge_s = 5.0;

 private:
  void record(std::uint64_t sequence, std::optional<std::int64_t> utc_posix_ns,
              const FrameSolution& solution);

  FrameSolver solver_;

  mutable std::mutex model_mutex_;
  ModelInUse model_;

  struct Prior {
    TrackingPrior prior;
    std::uint64_t sequence = 0;
    std::optional<std::int64_t> utc_posix_ns;
  };
  mutable std::mutex prior_mutex_;
  std::optional<Prior> latest_;
  std::optional<Prior> before_;  // the one before latest_, when consecutive (for the rate)
};

}  // namespace startrack::solve
