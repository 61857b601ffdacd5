#pragma once
// startrackd wired together: settings -> pattern database, sensor model (the current
// calibration if the calibration folder has one), DDS participant and topics, frame source
// plugin, pipeline, calibration manager, health reports, systemd notifications. Runs until
// SIGTERM/SIGINT (or the end of a replay source), then drains and exits.

#include "adapters/systemd/signal_waiter.hpp"
#include "daemon/config/settings.hpp"

namespace startrack::daemon {

// Exit codes of startrackd.
inline constexpr int kExitOk = 0;
inline constexpr int kExitConfig = 2;   // bad configuration or input files (message says which)
inline constexpr int kExitRuntime = 3;  // DDS or another resource failed at run time
// Another startrackd holds the state directory's lock, or publishes the same sensor id on DDS.
inline constexpr int kExitInUse = 4;
// A thread did not end within pipeline.stop_timeout_s of SIGTERM (stuck in the camera driver
// or a blocking call): it was abandoned and the process ended without its destructors.
inline constexpr int kExitStopTimeout = 5;

// Runs the service. `signals` must have been created before any thread. Returns the exit code.
int run_service(const Settings& settings, systemd::SignalWaiter& signals);

// --check-config: everything run_service() validates before it starts threads (settings,
// database, calibration, the frame source's section), without DDS or acquisition. Throws
// InputError naming the problem; returns a one-line summary when all is well.
std::string check_service_config(const Settings& settings);

}  // namespace startrack::daemon
