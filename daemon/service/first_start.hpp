#pragma once
// `startrackd --prepare`: what a first start needs and no package can ship, made from the
// configuration itself. The star catalog (<state_dir>/catalog.stcat, from Debian's
// stellarium-data) and the pattern database for the configured sensor's field of view
// (<state_dir>/patterns.stpdb) are built when missing, each step logged with what it builds,
// from what and why; files present are kept untouched (delete one to rebuild it). Run by the
// package's postinst (as user startrack) and by the units' ExecStartPre=.

#include <string>

#include "daemon/config/settings.hpp"

namespace startrack::daemon {

// The pattern database built for a sensor whose field of view across the larger detector
// dimension is `fov_deg`: fields of view fov_deg * [0.8, 1.2], and the faintest magnitude
// mag_limit = 7 + 5 log10(10 deg / fov_deg) clamped to [7, 10.5] (the documented choices of
// `startrack db build --help`: V 7 for 10-20 deg sensors, V 10.5 for a 2 deg one).
struct PreparedDatabaseRange {
  double fov_min_deg = 0.0;
  double fov_max_deg = 0.0;
  double mag_limit = 0.0;
};
PreparedDatabaseRange database_range_for_fov(double fov_deg);

// The sensor's field of view (deg): solver.fov_deg when given, else the sensor model's
// nominal geometry (as the frame solver itself estimates it).
double configured_fov_deg(const Settings& settings);

// Builds what is missing (see above) and returns one line per file: built or present.
// Throws InputError naming the file or the setting when a step cannot be done (e.g.
// stellarium-data not installed, the state directory not writable).
std::string prepare_state(const Settings& settings);

}  // namespace startrack::daemon
