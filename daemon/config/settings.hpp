#pragma once
// startrackd's configuration: one YAML document validated into the typed settings below.
// The reference of every key, with units and defaults, is docs/operations.md; the example is
// config/startrackd.yaml.
//
// Validation: every key is checked (an unknown key is an error, so a typo never passes
// silently), except inside `source.<type>`, which belongs to the frame-source plugin and is
// handed to it untouched (plugins/frame_source.hpp); source.type is one of the plugin
// registry's names (plugins/registry.hpp). Values are read by the one configuration reader
// (adapters/config/yaml_reader.hpp): every error is a startrack::InputError naming the key
// path, the bad value, the file and line, and what is allowed, e.g.
//   pipeline.workers '100' (from /etc/startrack/startrackd.yaml line 14) is outside [0, 64]
//   (0 = one worker per core)
// Relative paths are resolved against the folder of the configuration file.

#include <filesystem>
#include <optional>
#include <string>

#include <vector>

#include <yaml-cpp/yaml.h>
#include <Eigen/Core>

#include "adapters/dds/security_files.hpp"
#include "core/astro/site.hpp"
#include "core/attitude/base_attitude_series.hpp"
#include "core/calib/sensor_model.hpp"
#include "core/solve/solver_settings.hpp"

namespace startrack::daemon {

enum class LogLevel { kTrace, kDebug, kInfo, kWarn, kError };
const char* to_string(LogLevel level);  // "trace", "debug", "info", "warn", "error"
// log_target: where the log goes. kAuto: the journal's native protocol when systemd started
// the process (JOURNAL_STREAM names stderr, or INVOCATION_ID is set) and the journal socket
// is there, else stderr (docs/operations.md, "Logs").
enum class LogTarget { kAuto, kJournal, kStderr };

struct DdsSettings {
  int domain_id = 0;  // DDS domain, 0..230
  // DDS Security (adapters/dds/security.hpp): the daemon's identity, from `dds.security` (the
  // six files) or `dds.security_file` (a file of the six, as make-security.sh writes it).
  // nullopt = unsecured (a lab; the daemon warns at start).
  std::optional<dds::SecurityFiles> security;
};

// The sensor model the attitude is computed with at start-up (the calibration manager may
// swap it later).
struct SensorModelSettings {
  calib::SensorModel model =
      calib::SensorModel::nominal(calib::SensorModelType::kPhysical, {1, 1, 1.0});
  // Set when the model came from `sensor_model.calibration_file` (absolute path).
  std::optional<std::filesystem::path> calibration_file;
  // The calibration's id ("cal-..."), or "" for a model given by type and parameters.
  std::string calibration_id;
};

struct TimeSettings {
  double dut1_s = 0.0;  // UT1 - UTC, s, |dut1_s| < 0.9; used when iers_file is not given
  // IERS finals2000A table (absolute path; the file exists): UT1 - UTC and polar motion
  // interpolated at each frame time instead of dut1_s.
  std::optional<std::filesystem::path> iers_file;
};

// A moving ship's position from DDS (topic startrack/ShipPosition, idl/startrack.idl).
// Each position is aged by its own time stamp against this host's UTC clock
// (daemon/service/site_in_use.hpp).
struct PositionSettings {
  bool from_dds = false;      // take the site from ShipPosition samples for this sensor
  double max_age_s = 5.0;     // a position whose time stamp is older than this is not used;
                              // then the static `site` (if any) serves, else the attitude has no
                              // local level and its reason says why
  double max_future_s = 1.0;  // a time stamp later than the clock by more than this: refused
};

// The base's attitude from the navigation system (topic startrack/BaseAttitude), interpolated
// to each frame's mid-exposure (core/attitude/base_attitude_series.hpp,
// daemon/service/base_attitude_in_use.hpp): the attitude's base reference and the live
// star-minus-INS comparison (docs/attitude.md).
struct BaseAttitudeSettings {
  bool from_dds = false;      // subscribe to startrack/BaseAttitude
  std::string base_id;        // the BaseAttitude key taken; "" = sensor_id
  std::string source;         // only samples of this source (BaseAttitude.source); "" = any
  double max_age_s = 1.0;     // the newest sample further before a frame: stale
  double max_gap_s = 0.25;    // bracketing samples further apart: no reference
  double max_hold_s = 0.05;   // a frame this far after the newest sample is held, no further
  double max_future_s = 1.0;  // a sample stamped further ahead of the clock: refused
  double max_span_s = 10.0;   // samples kept: this long before the newest ...
  int max_samples = 4096;     // ... and at most this many
  double wait_s = 0.1;        // a worker waits this long for a sample after the frame
  // A leading calibration's collected frames get the samples smoothed over +-this about
  // their mid-exposure (attitude::BaseAttitudeSeries::smoothed_at); 0 = interpolated.
  double calibration_half_window_s = attitude::kCalibrationHalfWindowS;
};

struct PipelineSettings {
  int workers = 0;  // worker threads as configured, 0..64; 0 = one per core
  // The worker count to start: `workers`, or std::thread::hardware_concurrency() (at least 1)
  // when it is 0.
  int worker_count() const;
  int queue_capacity = 4;        // frames waiting for a worker, 1..1024; a full queue drops
  double max_frame_age_s = 2.0;  // a frame older than this when a worker takes it is dropped
  bool tracking = true;          // track from the previous solution before lost-in-space
  // A pipeline thread that makes no progress for longer than this (the acquisition thread
  // not back from the source, a worker or the publisher on one frame) stops the watchdog
  // pings and is named in the log, STATUS and SensorHealth, s, [0.5, 600].
  double stall_timeout_s = 10.0;
  // On SIGTERM, every thread is waited for until this long after the signal; one still
  // running is abandoned and the process exits with kExitStopTimeout, s, [0.1, 60].
  double stop_timeout_s = 2.0;
  // Idle workers help the busy ones with their frame's extraction tiles (same stars;
  // daemon/pipeline/tile_helpers.hpp); false: each frame's extraction on one worker.
  bool tile_helpers = true;
};

// The frame solver's settings: core/solve/solver_settings.hpp (one table of keys, ranges and
// defaults shared with `startrack solve`).
using SolverSettings = solve::SolverSettings;

struct CalibrationSettings {
  std::filesystem::path dir;  // where calibrations are written; default <state_dir>/calibrations
  int max_frames = 500;       // upper bound on frames a request may collect
  double max_duration_s = 3600.0;  // upper bound on a request's collection time, s
  // Fewer collected frames than this: the request fails. >= holdout_every, so that at least
  // one frame is held out for validation (daemon/calibration validate_limits).
  int min_frames = 4;
  int holdout_every = 4;  // every k-th collected frame is held out for validation, >= 2
  double accept_max_rms_out_of_sample_arcsec = 5.0;  // acceptance: out-of-sample RMS, arcsec
  // Acceptance: the new model's out-of-sample RMS must be below this times the model in
  // use's RMS on the same held-out frames.
  double accept_max_rms_ratio = 1.0;
  // Acceptance: largest change of the installation (mounting) rotation, arcsec.
  double accept_max_installation_change_arcsec = 3600.0;
  // Flood limit: per requester, and on the accepted requests of all (rejected requests of one
  // requester never lock out another).
  int max_requests_per_minute = 10;
  // Leading mode: a request may give its own site, weather or DUT1 only when this is true.
  bool allow_request_overrides = false;
  double max_collection_s = 900.0;  // wall-clock bound of any collection, s
};

// Pixel correction before extraction (core/image/pixel_correction.hpp, fixed_pattern.hpp;
// docs/operations.md "pixel_correction"): a dark and a flat when the user has them, and the
// fixed-pattern map learned from the frames, kept in the state directory.
struct FixedPatternSettings {
  bool learn = false;             // learn (and apply) the map
  std::filesystem::path file;     // default <state_dir>/fixed_pattern.stfpm
  int learn_every_frames = 10;    // feed one frame in this many, [1, 100000]
  double min_motion_px = 3.0;     // ... once the sky moved this far since the last fed, [0, 1000]
  int time_constant_frames = 16;  // fed frames, [2, 100000]
  double threshold_sigma = 4.0;   // (0, 100]
  double min_excess_adu = 2.0;    // [0, 1e6]
  double save_period_s = 60.0;    // written to `file` this often (and at stop), [1, 86400]
};

struct PixelCorrectionSettings {
  std::optional<std::filesystem::path> dark_frame;  // existing file
  std::optional<std::filesystem::path> flat_frame;
  FixedPatternSettings fixed_pattern;
};

struct HealthSettings {
  double period_s = 1.0;  // SensorHealth publication period, s, [0.1, 60]
};

struct SystemdSettings {
  // Ping the systemd watchdog (when the unit sets WatchdogSec=; see adapters/systemd).
  bool watchdog = true;
};

// ROS 2 on the wire (docs/ros2.md): sensor_msgs/Imu and diagnostic_msgs/DiagnosticArray
// beside the native topics, on the same participant and domain.
struct Ros2Settings {
  bool enabled = false;
  std::string ns = "/startrack";            // ROS namespace of the Imu topic (<ns>/imu)
  std::string frame_id = "startrack_base";  // header.frame_id: the base (FLU) frame in tf2
};

struct SourceSettings {
  std::string type;      // a name of the plugin registry (plugins/registry.hpp)
  std::string key_path;  // "source.<type>", for the plugin's messages
  // The plugin's own section source.<type>, untouched (an empty map when given as `~`).
  YAML::Node section;
};

// One camera head of the sensor (docs/operations.md, "Several heads"): its own frame source,
// sensor model and installation on the base (v_base = base_from_head v_head,
// core/attitude/mounting.hpp). Without a `heads:` list the configuration is one implicit
// head: id "" and the top-level source and sensor_model.
struct HeadSettings {
  std::string id;        // [A-Za-z0-9_-]{1,16} in a `heads:` list; "" for the implicit head
  std::string key_path;  // "heads[1]" (messages); "" for the implicit head
  SourceSettings source;
  SensorModelSettings sensor_model;
  Eigen::Matrix3d base_from_head = Eigen::Matrix3d::Identity();  // `mounting` (identity: nominal)
  // Its dark, flat and fixed-pattern map (a camera's own); the map's default file is
  // <state_dir>/fixed_pattern_<id>.stfpm in a `heads:` list, fixed_pattern.stfpm for the
  // implicit head.
  PixelCorrectionSettings pixel_correction;
};

// How the heads' attitudes are joined (core/attitude/fusion.hpp, FusionOptions); used with
// two heads or more.
struct FusionSettings {
  // A head's newest frame older than this at the fusion time drops out as stale, s, (0, 10].
  double max_age_s = 0.5;
  int min_stars = 3;  // a head with fewer matched stars drops out, [2, 1000]
  // 1-sigma per axis of the INS's body rate (base_attitude) when it aligns the heads' frames
  // in time, rad/s; `base_rate_sigma_arcsec_s`, (0, 3600] "/s, default 1 "/s.
  double base_rate_sigma_rad_s = 1.0 / 206264.80624709636;
};

struct Settings {
  std::string source_name;              // where the settings came from (the file), for messages
  std::filesystem::path config_dir;     // folder relative paths were resolved against
  std::string sensor_id = "startrack";  // [A-Za-z0-9_-]{1,32}: the DDS key of every topic
  LogLevel log_level = LogLevel::kInfo;
  LogTarget log_target = LogTarget::kAuto;  // log_target: auto | journal | stderr
  std::filesystem::path state_dir;          // default /var/lib/startrack
  std::filesystem::path catalog;   // star catalog .stcat; default <state_dir>/catalog.stcat
  std::filesystem::path database;  // pattern database .stpdb; <state_dir>/patterns.stpdb
  DdsSettings dds;
  SensorModelSettings sensor_model;  // required key
  // `mounting` (config::read_mounting): the head's nominal mounting on the base, which the
  // solver turns the model's head directions into the base frame by and the leading
  // calibration fits the installation error on top of; identity = boresight at the zenith.
  Eigen::Matrix3d base_from_head = Eigen::Matrix3d::Identity();
  std::optional<astro::Site> site;  // a static site (yaw/pitch/roll to local level)
  PositionSettings position;        // or a moving ship's position from DDS
  // The ship's attitude from DDS (an INS), if any.
  BaseAttitudeSettings base_attitude;
  TimeSettings time;
  astro::Weather weather;  // defaults of core/astro/site.hpp (pressure 0 = no refraction)
  PipelineSettings pipeline;
  SolverSettings solver;
  CalibrationSettings calibration;
  HealthSettings health;
  SystemdSettings systemd;
  Ros2Settings ros2;
  PixelCorrectionSettings pixel_correction;  // the implicit head's (heads[0]'s with a list)
  SourceSettings source;  // required key (without `heads:`); heads[0]'s with a `heads:` list
  // Every head, at least one: the implicit one (id "", `source`, `sensor_model`, `mounting`,
  // `pixel_correction`) or the `heads:` list in its order. With a list, `source`,
  // `sensor_model`, `base_from_head` and `pixel_correction` above are heads[0]'s (each head
  // has its own calibration manager, daemon/calibration/calibration_router.hpp).
  std::vector<HeadSettings> heads;
  FusionSettings fusion;
};

// Reads, parses and validates the configuration file. Throws InputError naming the file
// (unreadable, not YAML with line and column, or any invalid setting as above).
// `state_dir_override` (e.g. from `startrackd --state-dir`; a relative path resolves against
// the working directory) replaces the configured state_dir, and so every default inside it.
Settings load_settings(const std::filesystem::path& file,
                       const std::optional<std::filesystem::path>& state_dir_override = {});

// Validates a parsed document. `source_name` names it in messages (usually the file) and
// `config_dir` is the folder relative paths resolve against. Reads the calibration file when
// sensor_model.calibration_file is given.
Settings parse_settings(const YAML::Node& root, const std::string& source_name,
                        const std::filesystem::path& config_dir,
                        const std::optional<std::filesystem::path>& state_dir_override = {});

}  // namespace startrack::daemon
