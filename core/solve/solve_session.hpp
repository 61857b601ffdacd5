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

#include <Eigen/Core>

#include "core/calib/sensor_model.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/image/fixed_pattern.hpp"
#include "core/image/pixel_correction.hpp"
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

// The fixed-pattern map's learning in a session (core/image/fixed_pattern.hpp): which frames
// feed it. A frame is fed when at least learn_every_frames frames arrived since the last fed
// one and the sky moved: the boresight of the latest solution is at least min_motion_px
// (through its focal length) from the one when the map was last fed. With no new solution
// since then the motion is unknown and the frame is fed (a sensor that does not solve yet is
// usually one the hot pixels defeat). A star that stays on its pixels (a staring sensor
// whose frames never solve) could therefore be learned over many frames; a solved,
// stationary sensor never feeds the map.
struct FixedPatternLearning {
  image::FixedPatternOptions map;
  bool learn = true;           // false: apply the map only (e.g. `startrack solve`'s 2nd pass)
  int learn_every_frames = 1;  // >= 1
  double min_motion_px = 3.0;  // >= 0
};

class SolveSession {
 public:
  // Keeps a reference to `db`, which must outlive the session.
  SolveSession(const ident::PatternDatabase& db, SolverOptions options, ModelInUse initial);

  // `sequence` orders frames (the newest solved one becomes the prior; frames may finish
  // out of order); `utc_posix_ns` (nullopt = unknown) lets the prior be propagated at the
  // body rate of the two latest consecutive solutions, when both are within kMaxRateAge_s.
  // Throws as FrameSolver::solve does. `tiles` (may be empty) runs the extraction's pieces
  // (image::TileRunner; the result does not depend on it).
  SessionResult solve(const image::ImageView& pixels, int bit_depth, std::uint64_t sequence,
                      std::optional<std::int64_t> utc_posix_ns, const FrameConditions& conditions,
                      const image::TileRunner& tiles = {});

  // The same from a list of star positions (FrameSolver::solve_centroids) measured on a
  // `width_px` x `height_px` frame.
  SessionResult solve_centroids(const std::vector<Centroid>& centroids, int width_px, int height_px,
                                std::uint64_t sequence, std::optional<std::int64_t> utc_posix_ns,
                                const FrameConditions& conditions);
  void set_model(ModelInUse model);
  ModelInUse model() const;
  const FrameSolver& solver() const { return solver_; }

  // Pixel correction before extraction (core/image/pixel_correction.hpp), in this order:
  // the dark and flat (nullptr = none), then the learned fixed-pattern map's flagged pixels
  // replaced (apply_mask). The map learns from the frame after the dark and flat and before
  // the mask. A frame of another size than the dark/flat throws (check_frame_matches); a
  // map of another size than the frame is replaced by an empty one of the frame's size.
  void set_dark_flat(std::shared_ptr<const image::DarkFlat> dark_flat);
  // Starts using (and, with learning.learn, learning) a fixed-pattern map; `initial`
  // (e.g. read from the daemon's state directory) continues from its scores.
  void enable_fixed_pattern(FixedPatternLearning learning,
                            std::optional<image::FixedPatternMap> initial = std::nullopt);
  // Feeds one frame to the map now (dark and flat applied first), whatever the motion rule:
  // `startrack solve`'s first pass over a batch. No-op without enable_fixed_pattern().
  void learn_fixed_pattern(const image::ImageView& pixels, int bit_depth);
  // A copy of the map (for the state directory); nullopt before the first frame or when
  // not enabled.
  std::optional<image::FixedPatternMap> fixed_pattern_map() const;
  int fixed_pattern_flagged() const;  // pixels flagged now (0 when not enabled)

  // The prior the next frame at `utc_posix_ns` would track from (nullopt: none yet).
  std::optional<TrackingPrior> prior_for(std::optional<std::int64_t> utc_posix_ns,
                                         bool* propagated = nullptr) const;

  // Body-rate propagation only over gaps shorter than this (s).
  static constexpr double kMaxRateAge_s = 5.0;

 private:
  void record(std::uint64_t sequence, std::optional<std::int64_t> utc_posix_ns,
              const FrameSolution& solution);
  // The view to extract from: `pixels`, or `corrected` (filled here) after the correction.
  image::ImageView corrected_view(const image::ImageView& pixels, int bit_depth,
                                  image::Image& corrected);
  // Learns from `base` when due (rule above); returns the mask to apply (may be null).
  std::shared_ptr<const image::PixelMask> learn_and_mask(const image::ImageView& base, bool force);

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

  mutable std::mutex correction_mutex_;
  std::shared_ptr<const image::DarkFlat> dark_flat_;

  // Locked before prior_mutex_ when both are held.
  struct Pattern {
    FixedPatternLearning learning;
    std::optional<image::FixedPatternMap> map;
    std::shared_ptr<const image::PixelMask> mask;
    int since_fed = 0;
    std::optional<std::uint64_t> fed_prior_sequence;  // the latest solution when last fed
    Eigen::Vector3d fed_boresight = Eigen::Vector3d::UnitZ();
  };
  mutable std::mutex pattern_mutex_;
  std::optional<Pattern> pattern_;
};

}  // namespace startrack::solve
