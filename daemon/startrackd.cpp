// startrackd: the startrack attitude service. Frames from a camera (or the built-in sky
// simulator, or a folder) -> stars -> identification -> attitude of the base in ICRS, published
// on DDS with its covariance; remote calibration on request; runs under systemd (Type=notify).
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "adapters/systemd/journal_sink.hpp"
#include "adapters/systemd/service_notifier.hpp"
#include "adapters/systemd/signal_waiter.hpp"
#include "core/common/input_error.hpp"
#include "core/common/version.hpp"
#include "daemon/config/settings.hpp"
#include "daemon/service/daemon_service.hpp"
#include "daemon/service/first_start.hpp"
#include "generated/install_paths.hpp"

namespace {

spdlog::level::level_enum spdlog_level(startrack::daemon::LogLevel level) {
  using startrack::daemon::LogLevel;
  switch (level) {
    case LogLevel::kTrace:
      return spdlog::level::trace;
    case LogLevel::kDebug:
      return spdlog::level::debug;
    case LogLevel::kInfo:
      return spdlog::level::info;
    case LogLevel::kWarn:
      return spdlog::level::warn;
    case LogLevel::kError:
      return spdlog::level::err;
  }
  return spdlog::level::info;
}

// journald's socket, or $STARTRACK_JOURNAL_SOCKET (tests: a stand-in of the journal).
std::filesystem::path journal_socket_path() {
  const char* path = std::getenv("STARTRACK_JOURNAL_SOCKET");
  return path != nullptr && *path != '\0'
             ? std::filesystem::path(path)
             : std::filesystem::path(startrack::systemd::kJournalSocketPath);
}

// Started by systemd: stderr is the journal stream, or the service manager gave the unit's
// invocation id (StandardError= elsewhere; the journal socket still takes the messages).
bool started_by_systemd() {
  return startrack::systemd::stderr_is_journal() || std::getenv("INVOCATION_ID") != nullptr;
}

// The one logger, every message once: to the journal's native protocol (PRIORITY, SENSOR_ID,
// CODE_* fields) or to stderr. Called with kAuto before the configuration is read, and again
// when it names another log_target (and to set SENSOR_ID).
void set_up_logging(startrack::daemon::LogTarget target, const std::string& sensor_id) {
  using startrack::daemon::LogTarget;
  std::shared_ptr<startrack::systemd::JournalSink> journal;
  std::string unreachable;
  if (target == LogTarget::kJournal || (target == LogTarget::kAuto && started_by_systemd())) {
    journal =
        std::make_shared<startrack::systemd::JournalSink>("startrackd", journal_socket_path());
    if (!journal->reachable()) {
      unreachable = journal_socket_path().string();
      journal.reset();
    }
  }
  std::shared_ptr<spdlog::logger> logger;
  if (journal) {
    journal->set_sensor_id(sensor_id);
    logger = std::make_shared<spdlog::logger>("startrackd", journal);
  } else {
    auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
    // The journal stamps each line itself; a terminal gets the time.
    sink->set_pattern(startrack::systemd::stderr_is_journal() ? "[%l] %v"
                                                              : "%Y-%m-%dT%H:%M:%S.%e [%l] %v");
    logger = std::make_shared<spdlog::logger>("startrackd", sink);
  }
  logger->set_level(spdlog::default_logger() ? spdlog::default_logger()->level()
                                             : spdlog::level::info);
  spdlog::set_default_logger(logger);
  spdlog::flush_on(spdlog::level::info);
  if (!unreachable.empty() && target == LogTarget::kJournal) {
    spdlog::warn("log_target journal: no journal socket at {}; logging to stderr", unreachable);
  }
}

}  // namespace

int main(int argc, char** argv) {
  // Signals are blocked before any thread exists (adapters/systemd/signal_waiter.hpp).
  startrack::systemd::SignalWaiter signals;
  CLI::App app{
      "startrackd: star-sensor attitude service. Publishes the attitude of the ship's base in\n"
      "ICRS (quaternion, covariance, boresight, yaw/pitch/roll to local level) on DDS topics\n"
      "startrack/Attitude, SensorHealth and CalibrationStatus, and refits its sensor model on a\n"
      "startrack/CalibrationRequest (`startrack calibrate --remote`); a moving ship's position\n"
      "comes on startrack/ShipPosition (position.from_dds). Watch it with\n"
      "`startrack monitor`. The DDS network is Cyclone's: set CYCLONEDDS_URI.\n"
      "Configuration reference: docs/operations.md; example: config/startrackd.yaml.\n"
      "Exit codes: 0 stopped cleanly (SIGTERM/SIGINT, or a replay ended), 2 bad configuration\n"
      "or input file (the message names the key or file), 3 run-time failure, 4 another\n"
      "startrackd holds the state directory or publishes the same sensor id on DDS, 5 a\n"
      "thread did not stop within pipeline.stop_timeout_s and was abandoned.",
      "startrackd"};
  std::string config_file = startrack::install_paths::kConfigFile;
  bool check_only = false;
  bool prepare_only = false;
  std::string log_level;
  std::string state_dir;
  app.add_option("-c,--config", config_file, "configuration file (YAML)")->capture_default_str();
  app.add_option("--state-dir", state_dir,
                 "override state_dir (and every default path inside it: catalog, database, "
                 "calibrations)");
  app.add_flag("--check-config", check_only,
               "validate the configuration (and the files it names) and exit");
  app.add_flag("--prepare", prepare_only,
               "build what a first start needs and is missing (the star catalog from "
               "stellarium-data, the pattern database for the configured sensor) and exit");
  app.add_option("--log-level", log_level, "override log_level: trace|debug|info|warn|error");
  app.set_version_flag("--version", std::string("startrackd ") + startrack::software_version());
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  set_up_logging(startrack::daemon::LogTarget::kAuto, "");
  try {
    startrack::daemon::Settings settings = startrack::daemon::load_settings(
        config_file,
        state_dir.empty() ? std::nullopt : std::optional<std::filesystem::path>(state_dir));
    if (!log_level.empty()) {
      // Only the five names of log_level are accepted.
      const std::string names[] = {"trace", "debug", "info", "warn", "error"};
      bool known = false;
      for (int i = 0; i < 5; ++i) {
        if (log_level == names[i]) {
          settings.log_level = static_cast<startrack::daemon::LogLevel>(i);
          known = true;
        }
      }
      if (!known) {
        throw startrack::InputError("--log-level '" + log_level +
                                    "' is not one of trace, debug, info, warn, error");
      }
    }
    set_up_logging(settings.log_target, settings.sensor_id);
    spdlog::set_level(spdlog_level(settings.log_level));
    if (prepare_only) {
      std::printf("%s\n", startrack::daemon::prepare_state(settings).c_str());
      return startrack::daemon::kExitOk;
    }
    if (check_only) {
      std::printf("%s\n", startrack::daemon::check_service_config(settings).c_str());
      return startrack::daemon::kExitOk;
    }
    // Signals stay blocked until the process ends: a SIGTERM that arrives while the daemon is
    // already stopping (its source finished, or a second stop request) must not kill it with
    // status 143 after run_service has chosen its exit code. std::exit skips the destructor of
    // `signals`, which would unblock them; static objects are still destroyed, stdio flushed.
    std::exit(startrack::daemon::run_service(settings, signals));
  } catch (const startrack::InputError& e) {
    // Once: the logger is the one output (stderr or the journal).
    spdlog::error("{}", e.what());
    return startrack::daemon::kExitConfig;
  } catch (const std::exception& e) {
    spdlog::error("failed: {}", e.what());
    return startrack::daemon::kExitRuntime;
  }
}
