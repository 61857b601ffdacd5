#pragma once
// The INS file: time-stamped attitudes of the base relative to local level (NED), one sample a
// line, as `startrack simulate` writes it beside the frames and `startrack calibrate
// --base-attitude FILE` reads it (docs/attitude.md, "INS file"). Two forms, told apart by the
// first non-blank character of the first non-empty line ('{' = JSON lines, else CSV):
//
// JSON lines, one object a line:
//   {"utc_ns": 1766380800000000000            POSIX ns, or "utc": "2026-12-22T05:00:00.02Z"
//    "q_ned_from_base": [w, x, y, z],         scalar first, v_ned = q v_base q^-1
//      or "heading_deg", "pitch_deg", "roll_deg"   frames::BaseAngles (z-y-x, ned_from_base =
//                                               Rz(heading) Ry(pitch) Rx(roll))
//    "sigma_deg": [x, y, z],                  1-sigma about base x, y, z (~ roll, pitch,
//                                               heading near level: BaseAttitudeSample)
//    "source": "ins1"}                        optional (default: the file name)
//   Other keys are ignored (the simulator adds "truth": {heading_deg, pitch_deg, roll_deg}).
// CSV: a header line naming the columns (any order, others ignored), then one sample a line:
//   utc | utc_ns, then qw,qx,qy,qz | heading_deg,pitch_deg,roll_deg, then
//   sigma_x_deg,sigma_y_deg,sigma_z_deg, optional source. '#' starts a comment line.
// Errors name the file and the line. The reader does not judge the samples (the series does:
// core/attitude/base_attitude_series.hpp), except that every number must parse.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/attitude/base_attitude_series.hpp"
#include "core/attitude/frames.hpp"

namespace startrack::ins_file {

struct InsRecord {
  attitude::BaseAttitudeSample sample;
  std::optional<frames::BaseAngles> truth;  // written by the simulator, never read back
};

// Reads every sample of `path` in file order. Throws InputError "FILE:LINE: ..." for a
// malformed line, a missing column or key, a number that does not parse.
std::vector<attitude::BaseAttitudeSample> read_ins_file(const std::filesystem::path& path);

// Parses one JSON line (`where` = "FILE:LINE" for messages; `default_source` when the line has
// no "source").
attitude::BaseAttitudeSample ins_sample_of_json_line(const std::string& line,
                                                     const std::string& where,
                                                     const std::string& default_source);

// Writes `records` as JSON lines (utc_ns, utc, q_ned_from_base, sigma_deg, source, truth when
// set), through a temporary file and a rename. Throws InputError naming the file.
void write_ins_file(const std::filesystem::path& path, const std::vector<InsRecord>& records);

}  // namespace startrack::ins_file
