#pragma once
// The simulated INS of `startrack simulate --motion ship` and `startrack navsim`: one set of
// options (degrees and milliseconds at the command line, core/sim/ins_stream's radians and
// seconds inside) and one conversion of a simulated sample to an INS file record, so the two
// commands describe and write the same INS.

#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>

#include "adapters/ins_file/ins_file.hpp"
#include "core/sim/ins_stream.hpp"

namespace startrack::cli {

struct InsOptions {
  double rate_hz = 50.0;
  double roll_pitch_noise_deg = 0.01;  // 1-sigma white noise of roll and pitch
  double heading_noise_deg = 0.05;     // 1-sigma white noise of heading
  double heading_bias_deg = 0.0, pitch_bias_deg = 0.0, roll_bias_deg = 0.0;
  double latency_ms = 0.0;  // a sample stamped t describes the ship at t - latency
};

// Adds --PREFIXrate-hz, --PREFIXroll-pitch-noise-deg, --PREFIXheading-noise-deg,
// --PREFIX{heading,pitch,roll}-bias-deg and --PREFIXlatency-ms to `c`, each help text led by
// `help_prefix` (e.g. "ship: "). `aliases` also accepts the names without the unit suffix
// (simulate's older --ins-rate, --ins-heading-noise, ..., --ins-latency).
void add_ins_options(CLI::App& c, InsOptions& o, const std::string& prefix,
                     const std::string& help_prefix, bool aliases);

// core/sim's InsSpec of the options, with `seed`. core/sim checks the ranges.
sim::InsSpec ins_spec_of(const InsOptions& o, std::uint64_t seed);

// The INS file record of a simulated sample: its stamp, measured attitude, stated sigma and
// truth, with `source` as the record's source name.
ins_file::InsRecord ins_record_of(const sim::InsSample& s, const std::string& source);

}  // namespace startrack::cli
