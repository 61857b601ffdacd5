#pragma once
// startrackd's pixel correction (settings pixel_correction, docs/operations.md): the dark and
// flat read and checked at start (adapters/fits/calibration_frame_io.hpp; a bad file stops
// the start with an error naming it), and the learned fixed-pattern map kept in the state
// directory (fixed_pattern_file.hpp): read at start (a map that cannot be used is logged
// with its file and reason and a new one is learned: the daemon runs on), written every
// save_period_s and at stop. The correction itself runs in the solve session's workers
// (core/solve/solve_session.hpp).
//
// Threading: constructed, tick() and save() on the main thread only.

#include <chrono>
#include <filesystem>

#include "core/solve/solve_session.hpp"
#include "daemon/config/settings.hpp"

namespace startrack::daemon {

class PixelCorrectionKeeper {
 public:
  // Configures `session` (which must outlive the keeper). Throws InputError for a dark or
  // flat file that cannot be used.
  PixelCorrectionKeeper(const PixelCorrectionSettings& settings, solve::SolveSession& session);

  // Writes the map when save_period_s has passed since the last write.
  void tick(std::chrono::steady_clock::time_point now);
  // Writes the map now (at stop); a failure is logged, never thrown.
  void save();

 private:
  const PixelCorrectionSettings& settings_;
  solve::SolveSession& session_;
  std::chrono::steady_clock::time_point next_save_;
};

}  // namespace startrack::daemon
