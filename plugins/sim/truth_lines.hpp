#pragma once
// The simulator's truth per frame as JSON lines: one object per delivered frame, written and
// flushed before the frame is handed out, so a reader of the file always finds the truth of
// every frame it has received. Format (docs/frame-sources.md):
//   {"source_sequence": 12, "utc": "2026-12-13T14:00:06.000000000Z",
//    "utc_posix_ns": 1797170406000000000, "q_base_from_icrs": [w, x, y, z],
//    "ra_deg": .., "dec_deg": .., "roll_deg": .., "stars_rendered": 41, "exposure_s": 0.1,
//    "gain_factor": 1.0, "place": "apparent" | "observed",
//    with a site: "yaw_deg", "pitch_deg", "roll_base_deg"}
// q_base_from_icrs is scalar first, w >= 0, rotating ICRS vectors into the base frame
// (core/attitude/frames.hpp). utc is mid-exposure. Doubles keep 17 significant digits.

#include <cstdint>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "core/sim/sky_sequence.hpp"

namespace startrack::plugins {

nlohmann::json truth_line(const sim::SequenceFrame& frame, std::uint64_t source_sequence);

class TruthLineWriter {
 public:
  // Creates (or truncates) `path`. Throws InputError naming it when it cannot be opened.
  explicit TruthLineWriter(const std::filesystem::path& path);

  // Appends one line and flushes it. Throws InputError naming the file when the write fails.
  void write(const sim::SequenceFrame& frame, std::uint64_t source_sequence);

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::ofstream out_;
};

}  // namespace startrack::plugins
