// startrackd's settings: a full document parses to the typed values; every class of error
// names the key path, the value and the line; relative paths resolve against the config's
// folder; the shipped example config/startrackd.yaml is valid and holds the defaults.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/calib/calibration_file.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "daemon/config/settings.hpp"
#include "plugins/registry.hpp"
#include "tests/unit/daemon_config/temp_dir.hpp"

namespace startrack::daemon {
namespace {

namespace fs = std::filesystem;

Settings parse(const std::string& text, const fs::path& dir = "/etc/startrack") {
  return parse_settings(YAML::Load(text), "test.yaml", dir);
}

// The smallest valid document: a sensor model and a source.
const char* kMinimal = R"(
sensor_model: {type: physical, width_px: 1024, height_px: 768, focal_px: 5000}
source: {type: sim, sim: {}}
)";

// Parses `text` and expects an InputError whose message holds every one of `parts`.
void expect_error(const std::string& text, const std::vector<std::string>& parts) {
  try {
    parse(text);
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const InputError& e) {
    const std::string message = e.what();
    for (const auto& part : parts) {
      EXPECT_NE(message.find(part), std::string::npos)
          << "message \"" << message << "\" lacks \"" << part << "\"";
    }
  }
}

using test::TempDir;

TEST(Settings, MinimalDocumentGivesTheDefaults) {
  const Settings s = parse(kMinimal);
  EXPECT_EQ(s.sensor_id, "startrack");
  EXPECT_EQ(s.log_level, LogLevel::kInfo);
  EXPECT_EQ(s.state_dir, fs::path("/var/lib/startrack"));
  EXPECT_EQ(s.catalog, fs::path("/var/lib/startrack/catalog.stcat"));
  EXPECT_EQ(s.database, fs::path("/var/lib/startrack/patterns.stpdb"));
  EXPECT_EQ(s.calibration.dir, fs::path("/var/lib/startrack/calibrations"));
  EXPECT_EQ(s.dds.domain_id, 0);
  EXPECT_FALSE(s.site.has_value());
  EXPECT_EQ(s.time.dut1_s, 0.0);
  EXPECT_FALSE(s.time.iers_file.has_value());
  EXPECT_EQ(s.weather.pressure_hpa, 0.0);
  EXPECT_EQ(s.pipeline.workers, 0);
  EXPECT_GE(s.pipeline.worker_count(), 1);
  EXPECT_EQ(s.pipeline.queue_capacity, 4);
  EXPECT_EQ(s.pipeline.max_frame_age_s, 2.0);
  EXPECT_TRUE(s.pipeline.tracking);
  // `startrack solve`'s defaults (tools/startrack/cmd_solve.cpp).
  EXPECT_EQ(s.solver.fov_deg, 0.0);
  EXPECT_EQ(s.solver.fov_tolerance, 0.1);
  EXPECT_EQ(s.solver.match_radius_px, 3.0);
  EXPECT_EQ(s.solver.false_match_bound, 1e-9);
  EXPECT_EQ(s.solver.max_stars, 60);
  EXPECT_EQ(s.solver.min_snr, 5.0);
  EXPECT_EQ(s.solver.centroid_sigma_px, 0.0);
  EXPECT_EQ(s.solver.degraded_residual_ratio, 3.0);
  EXPECT_EQ(s.calibration.max_frames, 500);
  EXPECT_EQ(s.calibration.min_frames, 4);
  EXPECT_EQ(s.calibration.holdout_every, 4);
  EXPECT_EQ(s.calibration.max_requests_per_minute, 10);
  EXPECT_EQ(s.health.period_s, 1.0);
  EXPECT_TRUE(s.systemd.watchdog);
  EXPECT_EQ(s.source.type, "sim");
  EXPECT_EQ(s.source.key_path, "source.sim");
  EXPECT_TRUE(s.source.section.IsMap());
  EXPECT_EQ(s.sensor_model.model.type(), calib::SensorModelType::kPhysical);
  EXPECT_TRUE(s.sensor_model.calibration_id.empty());
}

TEST(Settings, FullDocumentParsesToTypedValues) {
  const Settings s = parse(R"(
sensor_id: mast-aft_2
log_level: debug
state_dir: /srv/st
catalog: /data/stars.stcat
dds: {domain_id: 17}
sensor_model:
  type: physical
  width_px: 1024
  height_px: 1024
  fov_deg: 10.0
  params: {k1: -0.05, p1: 1.0e-5, rz_arcsec: -90.0, rx_rad: 0.0002}
site: {lon_deg: 121.394444, lat_deg: 38.522222, height_m: 50}
time: {dut1_s: -0.25}
weather: {pressure_hpa: 1013.25, temperature_c: 15, relative_humidity: 0.6, wavelength_um: 0.7}
pipeline: {workers: 3, queue_capacity: 8, max_frame_age_s: 0.5, tracking: false}
solver:
  fov_deg: 10.5
  fov_tolerance: 0.2
  match_radius_px: 2.5
  false_match_bound: 1.0e-8
  max_stars: 40
  min_snr: 7
  max_fwhm_ratio: 3
  pattern_stars: 10
  max_verifications: 100
  centroid_sigma_px: 0.2
  degraded_residual_ratio: 4
calibration:
  max_frames: 200
  max_duration_s: 600
  min_frames: 5
  holdout_every: 3
  accept_max_rms_out_of_sample_arcsec: 2.5
  accept_max_rms_ratio: 0.9
  accept_max_installation_change_arcsec: 600
  max_requests_per_minute: 2
health: {period_s: 0.5}
systemd: {watchdog: false}
source:
  type: replay
  sim: {anything: [1, 2]}
  replay: {folder: frames, rate_hz: 2, nested: {kept: true}}
)");
  EXPECT_EQ(s.sensor_id, "mast-aft_2");
  EXPECT_EQ(s.log_level, LogLevel::kDebug);
  EXPECT_EQ(s.state_dir, fs::path("/srv/st"));
  EXPECT_EQ(s.catalog, fs::path("/data/stars.stcat"));
  EXPECT_EQ(s.database, fs::path("/srv/st/patterns.stpdb"));  // follows state_dir
  EXPECT_EQ(s.calibration.dir, fs::path("/srv/st/calibrations"));
  EXPECT_EQ(s.dds.domain_id, 17);

  const calib::SensorModel& m = s.sensor_model.model;
  ASSERT_EQ(m.type(), calib::SensorModelType::kPhysical);
  EXPECT_EQ(m.geometry().width_px, 1024);
  EXPECT_EQ(m.geometry().height_px, 1024);
  const double f_px = 512.0 / std::tan(deg_to_rad(5.0));  // fov across the width
  EXPECT_NEAR(m.geometry().focal_length_px, f_px, 1e-9 * f_px);
  const std::vector<double> p(m.params().begin(), m.params().end());
  EXPECT_NEAR(p[0], f_px, 1e-9 * f_px);             // fx_px nominal
  EXPECT_EQ(p[2], 511.5);                           // cx_px: the detector centre
  EXPECT_EQ(p[4], -0.05);                           // k1
  EXPECT_EQ(p[7], 1.0e-5);                          // p1
  EXPECT_EQ(p[9], 0.0002);                          // rx_rad as given
  EXPECT_NEAR(p[11], arcsec_to_rad(-90.0), 1e-18);  // rz from arcsec

  ASSERT_TRUE(s.site.has_value());
  EXPECT_NEAR(s.site->longitude_rad, deg_to_rad(121.394444), 1e-15);
  EXPECT_NEAR(s.site->latitude_rad, deg_to_rad(38.522222), 1e-15);
  EXPECT_EQ(s.site->height_m, 50.0);
  EXPECT_EQ(s.time.dut1_s, -0.25);
  EXPECT_EQ(s.weather.pressure_hpa, 1013.25);
  EXPECT_EQ(s.weather.temperature_c, 15.0);
  EXPECT_EQ(s.weather.relative_humidity, 0.6);
  EXPECT_EQ(s.weather.wavelength_um, 0.7);
  EXPECT_EQ(s.pipeline.workers, 3);
  EXPECT_EQ(s.pipeline.worker_count(), 3);
  EXPECT_EQ(s.pipeline.queue_capacity, 8);
  EXPECT_EQ(s.pipeline.max_frame_age_s, 0.5);
  EXPECT_FALSE(s.pipeline.tracking);
  EXPECT_EQ(s.solver.fov_deg, 10.5);
  EXPECT_EQ(s.solver.fov_tolerance, 0.2);
  EXPECT_EQ(s.solver.match_radius_px, 2.5);
  EXPECT_EQ(s.solver.false_match_bound, 1.0e-8);
  EXPECT_EQ(s.solver.max_stars, 40);
  EXPECT_EQ(s.solver.min_snr, 7.0);
  EXPECT_EQ(s.solver.max_fwhm_ratio, 3.0);
  EXPECT_EQ(s.solver.pattern_stars, 10);
  EXPECT_EQ(s.solver.max_verifications, 100);
  EXPECT_EQ(s.solver.centroid_sigma_px, 0.2);
  EXPECT_EQ(s.solver.degraded_residual_ratio, 4.0);
  EXPECT_EQ(s.calibration.max_frames, 200);
  EXPECT_EQ(s.calibration.max_duration_s, 600.0);
  EXPECT_EQ(s.calibration.min_frames, 5);
  EXPECT_EQ(s.calibration.holdout_every, 3);
  EXPECT_EQ(s.calibration.accept_max_rms_out_of_sample_arcsec, 2.5);
  EXPECT_EQ(s.calibration.accept_max_rms_ratio, 0.9);
  EXPECT_EQ(s.calibration.accept_max_installation_change_arcsec, 600.0);
  EXPECT_EQ(s.calibration.max_requests_per_minute, 2);
  EXPECT_EQ(s.health.period_s, 0.5);
  EXPECT_FALSE(s.systemd.watchdog);
  // The chosen source's section is passed through untouched, unknown keys and all.
  EXPECT_EQ(s.source.type, "replay");
  EXPECT_EQ(s.source.key_path, "source.replay");
  EXPECT_EQ(s.source.section["folder"].as<std::string>(), "frames");
  EXPECT_EQ(s.source.section["rate_hz"].as<double>(), 2.0);
  EXPECT_TRUE(s.source.section["nested"]["kept"].as<bool>());
}

solve::SolverOptions to_options_of(const Settings& s) {
  return solve::to_options(s.solver, s.pipeline.tracking);
}

TEST(Settings, SolverKeysOutsideTheSharedTableRangeNameKeyFileAndLine) {
  // The one range of core/solve/solver_settings.hpp (the CLI's flags share it).
  expect_error(std::string(kMinimal) + "solver: {match_radius_px: 150}\n",
               {"match radius 150", "solver.match_radius_px", "line", "(0, 100] px"});
  expect_error(std::string(kMinimal) + "solver: {degraded_residual_ratio: 1}\n",
               {"solver.degraded_residual_ratio", "(1, 1000]"});
  expect_error(std::string(kMinimal) + "solver: {pattern_stars: 10.5}\n",
               {"solver.pattern_stars", "must be an integer", "[4, 40]"});
  expect_error(std::string(kMinimal) + "solver: {match_radius: 2}\n",
               {"solver.match_radius", "not known", "match_radius_px"});
}

TEST(Settings, SolverOptionsCarryEverySolverKey) {
  const Settings s = parse(std::string(kMinimal) + R"(
pipeline: {tracking: false}
solver: {fov_deg: 12, fov_tolerance: 0.3, match_radius_px: 2, false_match_bound: 1.0e-6,
         max_stars: 33, min_snr: 8, max_fwhm_ratio: 4, pattern_stars: 9, max_verifications: 50,
         centroid_sigma_px: 0.4, gain_e_per_adu: 0.5, degraded_residual_ratio: 6}
)");
  const solve::SolverOptions o = solve::to_options(s.solver, s.pipeline.tracking);
  EXPECT_NEAR(o.identify.fov_estimate_rad, deg_to_rad(12.0), 1e-15);
  EXPECT_EQ(o.identify.fov_tolerance, 0.3);
  EXPECT_EQ(o.identify.match_radius_px, 2.0);
  EXPECT_EQ(o.track.match_radius_px, 2.0);
  EXPECT_EQ(o.identify.false_match_bound, 1.0e-6);
  EXPECT_EQ(o.track.false_match_bound, 1.0e-6);
  EXPECT_EQ(o.points.max_stars, 33);
  EXPECT_EQ(o.points.min_snr, 8.0);
  EXPECT_EQ(o.points.max_fwhm_ratio, 4.0);
  EXPECT_EQ(o.identify.pattern_image_stars, 9);
  EXPECT_EQ(o.identify.max_verifications, 50);
  EXPECT_EQ(o.centroid_sigma_px, 0.4);
  EXPECT_EQ(o.extract.gain_e_per_adu, 0.5);
  EXPECT_EQ(o.degraded_residual_ratio, 6.0);
  EXPECT_FALSE(o.tracking);
  // The defaults of the settings give the solver's own defaults where they agree.
  const solve::SolverOptions d = to_options_of(parse(kMinimal));
  const solve::SolverOptions solver_default;
  EXPECT_EQ(d.identify.fov_estimate_rad, 0.0);
  EXPECT_EQ(d.points.max_stars, solver_default.points.max_stars);
  EXPECT_EQ(d.points.min_snr, solver_default.points.min_snr);
  EXPECT_EQ(d.degraded_residual_ratio, solver_default.degraded_residual_ratio);
  EXPECT_TRUE(d.tracking);
}

TEST(Settings, PrincipalPointOfTheNormalisedModelsMapsToTheBoresight) {
  for (const char* type : {"affine6", "poly14", "physical"}) {
    SCOPED_TRACE(type);
    const std::string params = std::string(type) == "affine6"  ? "{m: 1.001, t1_rad: 0.001}"
                               : std::string(type) == "poly14" ? "{a0: 0.001, a6: -0.02, b3: 0.01}"
                                                               : "{k1: -0.1}";
    const Settings s = parse(std::string("sensor_model: {type: ") + type +
                             ", width_px: 640, height_px: 480, focal_px: 2000, cx_px: 330.25, "
                             "cy_px: 231.5, params: " +
                             params + "}\nsource: {type: sim, sim: {}}\n");
    const auto centre = s.sensor_model.model.pixel_to_tangent({330.25, 231.5});
    ASSERT_TRUE(centre.has_value());
    // The boresight pixel maps to the tangent-plane origin (to rounding: 1e-12 rad).
    EXPECT_NEAR(centre->mu, 0.0, 1e-12);
    EXPECT_NEAR(centre->nu, 0.0, 1e-12);
  }
}

TEST(Settings, CalibrationFileGivesItsModelAndId) {
  TempDir dir;
  calib::CalibrationRecord record;
  record.created_utc = "2026-12-13T12:00:00Z";
  record.mode = "leading";
  record.model = calib::SensorModel::nominal(calib::SensorModelType::kPoly14, {800, 600, 3000.0});
  record.param_free.assign(14, false);
  record.covariance = Eigen::MatrixXd::Zero(14, 14);
  calib::finalize_record(record);
  fs::create_directories(dir.path() / "cal");
  calib::write_calibration_file(record, dir.path() / "cal" / "current.json");

  const Settings s =
      parse("sensor_model: {calibration_file: cal/current.json}\nsource: {type: sim, sim: {}}\n",
            dir.path());
  EXPECT_EQ(s.sensor_model.model.type(), calib::SensorModelType::kPoly14);
  EXPECT_EQ(s.sensor_model.model.geometry().width_px, 800);
  EXPECT_EQ(s.sensor_model.calibration_id, record.id);
  ASSERT_TRUE(s.sensor_model.calibration_file.has_value());
  EXPECT_EQ(*s.sensor_model.calibration_file, dir.path() / "cal" / "current.json");
}

TEST(Settings, RelativePathsResolveAgainstTheConfigFolder) {
  TempDir dir;
  dir.write("iers/finals2000A.all", "not read by the settings\n");
  const fs::path config = dir.write("etc/startrackd.yaml", R"(
state_dir: ../state
database: db/patterns.stpdb
time: {iers_file: ../iers/finals2000A.all}
calibration: {dir: cals}
sensor_model: {type: affine6, width_px: 100, height_px: 100, focal_px: 500}
source: {type: sim, sim: {sensor_file: sensors/x.yaml}}
)");
  const Settings s = load_settings(config);
  const fs::path etc = fs::absolute(dir.path() / "etc");
  EXPECT_EQ(s.config_dir, etc);
  EXPECT_EQ(s.state_dir, dir.path() / "state");
  EXPECT_EQ(s.catalog, dir.path() / "state" / "catalog.stcat");
  EXPECT_EQ(s.database, etc / "db" / "patterns.stpdb");
  EXPECT_EQ(s.calibration.dir, etc / "cals");
  ASSERT_TRUE(s.time.iers_file.has_value());
  EXPECT_EQ(*s.time.iers_file, dir.path() / "iers" / "finals2000A.all");
  EXPECT_EQ(s.source_name, config.string());
  // The plugin's own paths stay as written: the plugin resolves them with config_dir.
  EXPECT_EQ(s.source.section["sensor_file"].as<std::string>(), "sensors/x.yaml");
}

TEST(Settings, StateDirOverrideMovesEveryDefaultInsideIt) {
  TempDir dir;
  const fs::path config =
      dir.write("startrackd.yaml", std::string("state_dir: /nowhere\n") + kMinimal +
                                       "database: /data/patterns.stpdb\n");
  const Settings s = load_settings(config, dir.path() / "state");
  EXPECT_EQ(s.state_dir, dir.path() / "state");
  EXPECT_EQ(s.catalog, dir.path() / "state" / "catalog.stcat");
  EXPECT_EQ(s.calibration.dir, dir.path() / "state" / "calibrations");
  EXPECT_EQ(s.database, fs::path("/data/patterns.stpdb"));  // given explicitly: kept
  EXPECT_EQ(load_settings(config).state_dir, fs::path("/nowhere"));
}

TEST(Settings, UnknownKeyIsNamedWithItsPathAndLine) {
  expect_error(std::string(kMinimal) + "pipeline: {wrokers: 2}\n",
               {"pipeline.wrokers", "not known", "workers", "test.yaml line 4"});
  expect_error(std::string(kMinimal) + "sensorid: x\n", {"'sensorid'", "sensor_id", "line 4"});
  expect_error(std::string(kMinimal) + "pipeline: {workers: 2, workers: 3}\n",
               {"pipeline.workers", "twice"});
  // The chosen source's section is the plugin's, but `source` itself is checked.
  expect_error(R"(
sensor_model: {type: physical, width_px: 10, height_px: 10, focal_px: 50}
source: {type: sim, sim: {}, simm: {}}
)",
               {"source.simm", "not known"});
}

// The head's mounting (`mounting`, config::read_mounting): the nominal by default, the
// angles as given, and a matrix that is not a rotation named with its key and line.
TEST(Settings, MountingIsTheConfiguredRotation) {
  EXPECT_TRUE(parse(kMinimal).base_from_head.isIdentity(0.0));
  const Settings s = parse(std::string(kMinimal) +
                           "mounting: {boresight_elevation_deg: 60, boresight_azimuth_deg: 135, "
                           "rotation_deg: 37}\n");
  // The boresight (head -z) in the base: 60 deg above the deck, 135 deg from the bow.
  const Eigen::Vector3d b = s.base_from_head * Eigen::Vector3d(0, 0, -1);
  EXPECT_NEAR(rad_to_deg(std::asin(-b.z())), 60.0, 1e-9);
  EXPECT_NEAR(rad_to_deg(std::atan2(b.y(), b.x())), 135.0, 1e-9);
  expect_error(
      std::string(kMinimal) + "mounting: {base_from_head: [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}\n",
      {"mounting.base_from_head", "reflection", "line 4"});
}

TEST(Settings, WrongTypeNamesKeyAndValue) {
  expect_error(std::string(kMinimal) + "pipeline: {workers: many}\n",
               {"pipeline.workers", "'many'", "integer"});
  expect_error(std::string(kMinimal) + "pipeline: {workers: 2.5}\n",
               {"pipeline.workers", "'2.5'", "integer"});
  expect_error(std::string(kMinimal) + "pipeline: {tracking: perhaps}\n",
               {"pipeline.tracking", "'perhaps'", "true or false"});
  expect_error(std::string(kMinimal) + "solver: {min_snr: [5]}\n",
               {"solver.min_snr", "(a list)", "number"});
  expect_error(std::string(kMinimal) + "pipeline: 4\n", {"pipeline", "'4'", "map"});
  expect_error(std::string(kMinimal) + "weather: {pressure_hpa: .nan}\n",
               {"weather.pressure_hpa", "finite"});
}

TEST(Settings, OutOfRangeNamesKeyValueAndAllowedRange) {
  expect_error(std::string(kMinimal) + "pipeline: {workers: 100}\n",
               {"pipeline.workers", "'100'", "[0, 64]", "line 4"});
  expect_error(std::string(kMinimal) + "pipeline: {queue_capacity: 0}\n",
               {"pipeline.queue_capacity", "'0'", "[1, 1024]"});
  expect_error(std::string(kMinimal) + "dds: {domain_id: 231}\n",
               {"dds.domain_id", "'231'", "[0, 230]"});
  expect_error(std::string(kMinimal) + "time: {dut1_s: 0.95}\n", {"time.dut1_s", "'0.95'"});
  expect_error(std::string(kMinimal) + "site: {lon_deg: 121, lat_deg: 95}\n",
               {"site.lat_deg", "95", "[-90, 90]"});
  expect_error(std::string(kMinimal) + "weather: {relative_humidity: 1.5}\n",
               {"weather.relative_humidity", "1.5", "[0, 1]"});
  expect_error(std::string(kMinimal) + "calibration: {min_frames: 600}\n",
               {"calibration.min_frames", "600", "max_frames (500)"});
  expect_error(std::string(kMinimal) + "calibration: {min_frames: 3}\n",
               {"calibration.min_frames", "'3'", "holdout_every (4)", "held out"});
  expect_error(std::string(kMinimal) + "calibration: {holdout_every: 5}\n",
               {"calibration.holdout_every", "'5'", "min_frames (4)"});
  expect_error(std::string(kMinimal) + "health: {period_s: 0}\n", {"health.period_s", "'0'"});
  expect_error(R"(
sensor_model: {type: physical, width_px: 1024, height_px: 1024, fov_deg: 150}
source: {type: sim, sim: {}}
)",
               {"sensor_model.fov_deg", "'150'", "(0, 120)"});
}

TEST(Settings, UnknownModelParameterNamesTheAllowedOnes) {
  expect_error(R"(
sensor_model:
  type: physical
  width_px: 1024
  height_px: 1024
  focal_px: 5000
  params: {k1: 0.1, k4: 0.2}
source: {type: sim, sim: {}}
)",
               {"'k4'", "physical", "sensor_model.params", "k1, k2, k3", "rz_arcsec", "line 7"});
  expect_error(R"(
sensor_model: {type: affine6, width_px: 10, height_px: 10, focal_px: 50, params: {k1: 0}}
source: {type: sim, sim: {}}
)",
               {"'k1'", "affine6", "m, n, t1_rad"});
  expect_error(R"(
sensor_model: {type: pinhole, width_px: 10, height_px: 10, focal_px: 50}
source: {type: sim, sim: {}}
)",
               {"sensor_model.type", "'pinhole'", "physical, poly14, affine6"});
  expect_error(R"(
sensor_model: {type: physical, width_px: 10, height_px: 10, focal_px: 50, cx_px: 4,
               params: {cx_px: 5}}
source: {type: sim, sim: {}}
)",
               {"sensor_model.cx_px", "conflicts", "params.cx_px"});
  expect_error(R"(
sensor_model: {calibration_file: x.json, type: physical}
source: {type: sim, sim: {}}
)",
               {"sensor_model.type", "calibration_file"});
}

TEST(Settings, MissingSourceTypeOrSectionIsAnError) {
  const std::string model =
      "sensor_model: {type: physical, width_px: 10, height_px: 10, focal_px: 50}\n";
  expect_error(model + "source: {sim: {}}\n", {"source.type", "missing", "sim, replay or aravis"});
  expect_error(model + "source: {type: camera}\n",
               {"source.type", "'camera'", "sim, replay, aravis"});
  expect_error(model + "source: {type: replay, sim: {}}\n", {"source.replay", "missing"});
  expect_error(model, {"source", "missing"});
  expect_error("source: {type: sim, sim: {}}\n", {"sensor_model", "missing"});
  // `~` for the section means "all defaults": an empty map for the plugin.
  const Settings s = parse(model + "source: {type: sim, sim: ~}\n");
  EXPECT_TRUE(s.source.section.IsMap());
  EXPECT_EQ(s.source.section.size(), 0U);
}

// source.type is one of the plugin registry's names, whatever they are; the settings name no
// plugin of their own.
TEST(Settings, SourceTypeComesFromThePluginRegistry) {
  const std::string model =
      "sensor_model: {type: physical, width_px: 10, height_px: 10, focal_px: 50}\n";
  const std::vector<std::string>& types = plugins::source_types();
  ASSERT_FALSE(types.empty());
  std::string listed;
  for (const auto& type : types) {
    listed += (listed.empty() ? "" : ", ") + type;
    const Settings s = parse(model + "source: {type: " + type + ", " + type + ": {}}\n");
    EXPECT_EQ(s.source.type, type);
    EXPECT_EQ(s.source.key_path, "source." + type);
  }
  expect_error(model + "source: {type: camera}\n",
               {"source.type", "'camera'", "line 2", "is not one of " + listed});
  // A section for a name that is not registered is an unknown key, listing the registry.
  expect_error(model + "source: {type: sim, sim: {}, gige: {}}\n",
               {"'source.gige'", "unknown", "known: type, " + listed});
}

// Each section refuses a key it does not know, naming the file, the line and the known keys.
TEST(Settings, UnknownKeysAreRefusedInEverySection) {
  struct Case {
    std::string text;
    std::string key;
    std::string known;
  };
  const std::vector<Case> cases = {
      {"dds: {domain: 1}\n", "dds.domain", "domain_id"},
      {"site: {lon_deg: 1, lat_deg: 2, alt_m: 3}\n", "site.alt_m", "height_m"},
      {"position: {from_dds: true, age_s: 3}\n", "position.age_s", "max_age_s"},
      {"time: {dut1: 0.1}\n", "time.dut1", "dut1_s"},
      {"weather: {pressure: 1000}\n", "weather.pressure", "pressure_hpa"},
      {"solver: {match_radius: 2}\n", "solver.match_radius", "match_radius_px"},
      {"calibration: {frames: 3}\n", "calibration.frames", "max_frames"},
      {"health: {period: 1}\n", "health.period", "period_s"},
      {"systemd: {watch_dog: true}\n", "systemd.watch_dog", "watchdog"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.key);
    expect_error(std::string(kMinimal) + c.text,
                 {"'" + c.key + "' (from test.yaml line 4)", "unknown", c.known});
  }
  expect_error(R"(
sensor_model: {type: physical, width_px: 10, height_px: 10, focal_px: 50, focal_mm: 5}
source: {type: sim, sim: {}}
)",
               {"'sensor_model.focal_mm'", "line 2", "unknown", "focal_px"});
}

// A whole number far outside an integer key's range says the range, not only "integer".
TEST(Settings, IntegerOutOfRangeStatesTheRange) {
  expect_error(std::string(kMinimal) + "pipeline: {workers: 1e23}\n",
               {"pipeline.workers", "'1e23'", "line 4", "is outside [0, 64]"});
  expect_error(std::string(kMinimal) + "solver: {max_stars: 99999999999999999999}\n",
               {"solver.max_stars", "'99999999999999999999'", "is outside [4, 1000]"});
  expect_error(std::string(kMinimal) + "pipeline: {workers: 2.5}\n",
               {"pipeline.workers", "'2.5'", "must be an integer in [0, 64]"});
  // 1e1 is the integer 10: one number rule.
  EXPECT_EQ(parse(std::string(kMinimal) + "pipeline: {workers: 1e1}\n").pipeline.workers, 10);
}

// The one alias rule: an angle parameter in radians by its name or in arcsec as _arcsec.
TEST(Settings, AngleParameterInRadiansOrArcsecondsNotBoth) {
  const Settings s = parse(R"(
sensor_model: {type: affine6, width_px: 10, height_px: 10, focal_px: 50,
               params: {t1_arcsec: 36, t2_rad: 0.001}}
source: {type: sim, sim: {}}
)");
  EXPECT_NEAR(s.sensor_model.model.params()[2], arcsec_to_rad(36.0), 1e-18);
  EXPECT_EQ(s.sensor_model.model.params()[3], 0.001);
  expect_error(R"(
sensor_model: {type: physical, width_px: 10, height_px: 10, focal_px: 50,
               params: {rz_rad: 0.001, rz_arcsec: 200}}
source: {type: sim, sim: {}}
)",
               {"sensor_model.params.rz_arcsec", "'200'", "line 3", "twice", "rz_rad"});
}

TEST(Settings, BadSensorIdIsAnError) {
  expect_error(std::string(kMinimal) + "sensor_id: 'mast aft'\n",
               {"sensor_id", "'mast aft'", "A-Z"});
  expect_error(std::string(kMinimal) + "sensor_id: " + std::string(33, 'a') + "\n",
               {"sensor_id", "32 characters"});
  expect_error(std::string(kMinimal) + "sensor_id: ''\n", {"sensor_id", "''"});
  expect_error(std::string(kMinimal) + "log_level: verbose\n",
               {"log_level", "'verbose'", "trace, debug, info, warn, error"});
}

TEST(Settings, YamlSyntaxErrorNamesFileLineAndColumn) {
  TempDir dir;
  const fs::path config = dir.write("bad.yaml",
                                    "sensor_id: a\n"
                                    "pipeline:\n"
                                    "  workers: [1, 2\n"
                                    "log_level: info\n");
  try {
    load_settings(config);
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(config.string()), std::string::npos) << message;
    EXPECT_NE(message.find("not valid YAML"), std::string::npos) << message;
    EXPECT_NE(message.find(" line "), std::string::npos) << message;
    EXPECT_NE(message.find(" column "), std::string::npos) << message;
  }
  // A tab in the indentation on line 3: the parser stops there.
  const fs::path tabbed = dir.write("tab.yaml", "a: 1\nb:\n\tc: 2\n");
  try {
    load_settings(tabbed);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_settings(dir.path() / "missing.yaml"), InputError);
  // A second document would be ignored silently by a plain YAML load.
  const fs::path two = dir.write("two.yaml", std::string(kMinimal) + "---\nsensor_id: b\n");
  try {
    load_settings(two);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("2 YAML documents"), std::string::npos) << e.what();
  }
  const fs::path empty = dir.write("empty.yaml", "# nothing\n");
  EXPECT_THROW(load_settings(empty), InputError);
}

TEST(Settings, MissingCalibrationOrIersFileIsNamed) {
  expect_error(
      R"(
sensor_model: {calibration_file: cal/none.json}
source: {type: sim, sim: {}}
)",
      {"sensor_model.calibration_file", "'cal/none.json'", "/etc/startrack/cal/none.json"});
  expect_error(std::string(kMinimal) + "time: {iers_file: finals.all}\n",
               {"time.iers_file", "'finals.all'", "not a readable file"});
}

// The shipped example is valid, and holds every key at its default (except what it sets on
// purpose: the sensor, the site and the state folder of a local run).
TEST(Settings, ShippedExampleIsValidAndHoldsTheDefaults) {
  const fs::path example = fs::path(STARTRACK_SOURCE_DIR) / "config" / "startrackd.yaml";
  const Settings s = load_settings(example);
  const Settings d = parse(kMinimal);
  EXPECT_EQ(s.sensor_id, d.sensor_id);
  EXPECT_EQ(s.log_level, d.log_level);
  EXPECT_EQ(s.dds.domain_id, d.dds.domain_id);
  EXPECT_EQ(s.time.dut1_s, d.time.dut1_s);
  EXPECT_EQ(s.weather.pressure_hpa, d.weather.pressure_hpa);
  EXPECT_EQ(s.weather.temperature_c, d.weather.temperature_c);
  EXPECT_EQ(s.weather.relative_humidity, d.weather.relative_humidity);
  EXPECT_EQ(s.weather.wavelength_um, d.weather.wavelength_um);
  EXPECT_EQ(s.pipeline.workers, d.pipeline.workers);
  EXPECT_EQ(s.pipeline.queue_capacity, d.pipeline.queue_capacity);
  EXPECT_EQ(s.pipeline.max_frame_age_s, d.pipeline.max_frame_age_s);
  EXPECT_EQ(s.pipeline.tracking, d.pipeline.tracking);
  EXPECT_EQ(s.solver.fov_deg, d.solver.fov_deg);
  EXPECT_EQ(s.solver.fov_tolerance, d.solver.fov_tolerance);
  EXPECT_EQ(s.solver.match_radius_px, d.solver.match_radius_px);
  EXPECT_EQ(s.solver.false_match_bound, d.solver.false_match_bound);
  EXPECT_EQ(s.solver.max_stars, d.solver.max_stars);
  EXPECT_EQ(s.solver.min_snr, d.solver.min_snr);
  EXPECT_EQ(s.solver.max_fwhm_ratio, d.solver.max_fwhm_ratio);
  EXPECT_EQ(s.solver.pattern_stars, d.solver.pattern_stars);
  EXPECT_EQ(s.solver.max_verifications, d.solver.max_verifications);
  EXPECT_EQ(s.solver.centroid_sigma_px, d.solver.centroid_sigma_px);
  EXPECT_EQ(s.solver.degraded_residual_ratio, d.solver.degraded_residual_ratio);
  EXPECT_EQ(s.calibration.max_frames, d.calibration.max_frames);
  EXPECT_EQ(s.calibration.max_duration_s, d.calibration.max_duration_s);
  EXPECT_EQ(s.calibration.min_frames, d.calibration.min_frames);
  EXPECT_EQ(s.calibration.holdout_every, d.calibration.holdout_every);
  EXPECT_EQ(s.calibration.accept_max_rms_out_of_sample_arcsec,
            d.calibration.accept_max_rms_out_of_sample_arcsec);
  EXPECT_EQ(s.calibration.accept_max_rms_ratio, d.calibration.accept_max_rms_ratio);
  EXPECT_EQ(s.calibration.accept_max_installation_change_arcsec,
            d.calibration.accept_max_installation_change_arcsec);
  EXPECT_EQ(s.calibration.max_requests_per_minute, d.calibration.max_requests_per_minute);
  EXPECT_EQ(s.calibration.dir, s.state_dir / "calibrations");
  EXPECT_EQ(s.catalog, s.state_dir / "catalog.stcat");
  EXPECT_EQ(s.database, s.state_dir / "patterns.stpdb");
  EXPECT_EQ(s.health.period_s, d.health.period_s);
  EXPECT_EQ(s.systemd.watchdog, d.systemd.watchdog);
  EXPECT_FALSE(s.pixel_correction.dark_frame.has_value());
  EXPECT_EQ(s.pixel_correction.fixed_pattern.learn, d.pixel_correction.fixed_pattern.learn);
  EXPECT_EQ(s.pixel_correction.fixed_pattern.file, s.state_dir / "fixed_pattern.stfpm");
  EXPECT_EQ(s.pixel_correction.fixed_pattern.learn_every_frames,
            d.pixel_correction.fixed_pattern.learn_every_frames);
  EXPECT_EQ(s.pixel_correction.fixed_pattern.min_motion_px,
            d.pixel_correction.fixed_pattern.min_motion_px);
  EXPECT_EQ(s.pixel_correction.fixed_pattern.time_constant_frames,
            d.pixel_correction.fixed_pattern.time_constant_frames);
  EXPECT_EQ(s.pixel_correction.fixed_pattern.threshold_sigma,
            d.pixel_correction.fixed_pattern.threshold_sigma);
  EXPECT_EQ(s.pixel_correction.fixed_pattern.min_excess_adu,
            d.pixel_correction.fixed_pattern.min_excess_adu);
  EXPECT_EQ(s.pixel_correction.fixed_pattern.save_period_s,
            d.pixel_correction.fixed_pattern.save_period_s);
  EXPECT_EQ(s.source.type, "sim");
  // The example's sensor matches the simulated one (config/sensors/wide-10deg.yaml).
  EXPECT_EQ(s.sensor_model.model.geometry().width_px, 1024);
  EXPECT_EQ(s.sensor_model.model.geometry().height_px, 1024);
  ASSERT_TRUE(s.site.has_value());
  EXPECT_NEAR(rad_to_deg(s.site->longitude_rad), 121.394444, 1e-9);
  EXPECT_NEAR(rad_to_deg(s.site->latitude_rad), 38.522222, 1e-9);
  EXPECT_EQ(s.site->height_m, 50.0);
}

TEST(Settings, PositionAgeBoundsOfTheShipPositionTimeStamp) {
  const Settings d = parse(kMinimal);
  EXPECT_FALSE(d.position.from_dds);
  EXPECT_EQ(d.position.max_age_s, 5.0);
  EXPECT_EQ(d.position.max_future_s, 1.0);
  const Settings s = parse(std::string(kMinimal) +
                           "position: {from_dds: true, max_age_s: 3, max_future_s: 0.25}\n");
  EXPECT_TRUE(s.position.from_dds);
  EXPECT_EQ(s.position.max_age_s, 3.0);
  EXPECT_EQ(s.position.max_future_s, 0.25);
  expect_error(std::string(kMinimal) + "position: {max_future_s: -1}\n",
               {"position.max_future_s", "'-1'", "line 4", "[0, 3600]"});
}

TEST(Settings, BaseAttitudeFromTheIns) {
  const Settings d = parse(kMinimal);
  EXPECT_FALSE(d.base_attitude.from_dds);
  EXPECT_EQ(d.base_attitude.base_id, "");  // = sensor_id
  EXPECT_EQ(d.base_attitude.max_gap_s, 0.25);
  const Settings s = parse(std::string(kMinimal) +
                           "base_attitude: {from_dds: true, base_id: ship-1, source: ins1, "
                           "max_age_s: 2, max_gap_s: 0.1, max_hold_s: 0.02, max_samples: 100}\n");
  EXPECT_TRUE(s.base_attitude.from_dds);
  EXPECT_EQ(s.base_attitude.base_id, "ship-1");
  EXPECT_EQ(s.base_attitude.source, "ins1");
  EXPECT_EQ(s.base_attitude.max_age_s, 2.0);
  EXPECT_EQ(s.base_attitude.max_gap_s, 0.1);
  EXPECT_EQ(s.base_attitude.max_hold_s, 0.02);
  EXPECT_EQ(s.base_attitude.max_samples, 100);
  expect_error(std::string(kMinimal) + "base_attitude: {max_gap_s: 0}\n",
               {"base_attitude.max_gap_s", "'0'", "line 4"});
  expect_error(std::string(kMinimal) + "base_attitude: {base_id: 'no spaces'}\n",
               {"base_attitude.base_id", "line 4"});
  expect_error(std::string(kMinimal) + "base_attitude: {gap_s: 1}\n", {"base_attitude.gap_s"});
}

}  // namespace
}  // namespace startrack::daemon

namespace startrack::daemon {
namespace {

// ros2: off by default; namespace and frame id by ROS 2's and tf2's rules, errors naming
// the key, the value and the rule broken.
TEST(Settings, PixelCorrectionNamesTheKeyAndTheBadValue) {
  const Settings d = parse(kMinimal);
  EXPECT_FALSE(d.pixel_correction.fixed_pattern.learn);
  EXPECT_EQ(d.pixel_correction.fixed_pattern.file, d.state_dir / "fixed_pattern.stfpm");
  const Settings s = parse(std::string(kMinimal) +
                           "pixel_correction: {fixed_pattern: {learn: true, file: map.stfpm, "
                           "learn_every_frames: 5, min_motion_px: 2}}\n");
  EXPECT_TRUE(s.pixel_correction.fixed_pattern.learn);
  EXPECT_EQ(s.pixel_correction.fixed_pattern.file, fs::path("/etc/startrack/map.stfpm"));
  EXPECT_EQ(s.pixel_correction.fixed_pattern.learn_every_frames, 5);
  EXPECT_EQ(s.pixel_correction.fixed_pattern.min_motion_px, 2.0);
  expect_error(std::string(kMinimal) + "pixel_correction: {dark_frame: /nonexistent/dark.fits}\n",
               {"pixel_correction.dark_frame", "/nonexistent/dark.fits"});
  expect_error(
      std::string(kMinimal) + "pixel_correction: {fixed_pattern: {time_constant_frames: 1}}\n",
      {"pixel_correction.fixed_pattern.time_constant_frames", "'1'"});
  expect_error(std::string(kMinimal) + "pixel_correction: {fixed_pattern: {lern: true}}\n",
               {"pixel_correction.fixed_pattern.lern", "not known"});
}

TEST(Settings, Ros2SectionIsOffByDefaultAndChecksRosNames) {
  const Settings defaults = parse(kMinimal);
  EXPECT_FALSE(defaults.ros2.enabled);
  EXPECT_EQ(defaults.ros2.ns, "/startrack");
  EXPECT_EQ(defaults.ros2.frame_id, "startrack_base");
  const Settings s = parse(std::string(kMinimal) +
                           "ros2: {enabled: true, namespace: /ship/st_1, frame_id: mast/st_1}\n");
  EXPECT_TRUE(s.ros2.enabled);
  EXPECT_EQ(s.ros2.ns, "/ship/st_1");
  EXPECT_EQ(s.ros2.frame_id, "mast/st_1");
  EXPECT_TRUE(parse(std::string(kMinimal) + "ros2: {namespace: /}\n").ros2.ns == "/");
  expect_error(std::string(kMinimal) + "ros2: {namespace: startrack}\n",
               {"ros2.namespace", "'startrack'", "start with '/'", "line 4"});
  expect_error(std::string(kMinimal) + "ros2: {namespace: /star-track}\n",
               {"ros2.namespace", "'-'", "A-Z"});
  expect_error(std::string(kMinimal) + "ros2: {namespace: /ship/1st}\n",
               {"ros2.namespace", "starts with a digit"});
  expect_error(std::string(kMinimal) + "ros2: {namespace: /ship/}\n",
               {"ros2.namespace", "ends with '/'"});
  expect_error(std::string(kMinimal) + "ros2: {namespace: /ship//st}\n",
               {"ros2.namespace", "repeated '/'"});
  expect_error(std::string(kMinimal) + "ros2: {frame_id: /base}\n",
               {"ros2.frame_id", "'/base'", "tf2"});
  expect_error(std::string(kMinimal) + "ros2: {frame_id: \"\"}\n", {"ros2.frame_id", "empty"});
  expect_error(std::string(kMinimal) + "ros2: {topic: /x}\n", {"ros2.topic", "not known"});
}

// ---- several heads (issue 16) -------------------------------------------------------------

// Two heads: one aravis camera by address at the base's zenith, one by serial on the beam.
const char* kTwoHeads = R"(
heads:
  - id: zenith
    sensor_model: {type: physical, width_px: 1024, height_px: 1024, fov_deg: 2.0}
    source: {type: aravis, aravis: {address: 10.0.0.5}}
  - id: side
    sensor_model: {type: physical, width_px: 2048, height_px: 2048, fov_deg: 2.0}
    source: {type: aravis, aravis: {serial: CAM-2}}
    mounting: {boresight_elevation_deg: 45.0, boresight_azimuth_deg: 90.0, rotation_deg: 0.0}
fusion: {max_age_s: 0.25}
)";

TEST(SettingsHeads, SingleHeadConfigurationIsOneImplicitHead) {
  const Settings s = parse(kMinimal);
  ASSERT_EQ(s.heads.size(), 1u);
  EXPECT_EQ(s.heads[0].id, "");
  EXPECT_EQ(s.heads[0].source.type, "sim");
  EXPECT_EQ(s.heads[0].sensor_model.model.geometry().height_px, 768);
  EXPECT_TRUE(s.heads[0].base_from_head.isIdentity(0.0));
  EXPECT_DOUBLE_EQ(s.fusion.max_age_s, 0.5);
}

TEST(SettingsHeads, HeadsListGivesEachHeadItsSourceModelAndMounting) {
  const Settings s = parse(kTwoHeads);
  ASSERT_EQ(s.heads.size(), 2u);
  EXPECT_EQ(s.heads[0].id, "zenith");
  EXPECT_EQ(s.heads[1].id, "side");
  EXPECT_EQ(s.heads[1].key_path, "heads[1]");
  EXPECT_EQ(s.heads[1].source.type, "aravis");
  EXPECT_EQ(s.heads[1].source.section["serial"].as<std::string>(), "CAM-2");
  EXPECT_EQ(s.heads[1].sensor_model.model.geometry().width_px, 2048);
  EXPECT_TRUE(s.heads[0].base_from_head.isIdentity(0.0));
  // Boresight (head -z) at 45 deg elevation towards starboard (+y): base (0, c, -c).
  const Eigen::Vector3d boresight = s.heads[1].base_from_head * Eigen::Vector3d(0, 0, -1);
  EXPECT_NEAR(boresight.x(), 0.0, 1e-12);
  EXPECT_NEAR(boresight.y(), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(boresight.z(), -std::sqrt(0.5), 1e-12);
  // The first head's source and model are the sensor's (the fields above heads: mirror it).
  EXPECT_EQ(s.source.section["address"].as<std::string>(), "10.0.0.5");
  EXPECT_EQ(s.sensor_model.model.geometry().width_px, 1024);
  EXPECT_DOUBLE_EQ(s.fusion.max_age_s, 0.25);
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::logic_error("no '" + from + "' in the test document");
  return text.replace(at, from.size(), to);
}

// Each head's camera its own pixel correction: the fixed-pattern map's file named by the head;
// the implicit head keeps the single-head name.
TEST(SettingsHeads, EachHeadHasItsOwnFixedPatternFile) {
  const Settings one =
      parse(std::string(kMinimal) + "pixel_correction: {fixed_pattern: {learn: true}}\n");
  ASSERT_EQ(one.heads.size(), 1u);
  EXPECT_TRUE(one.heads[0].pixel_correction.fixed_pattern.learn);
  EXPECT_EQ(one.heads[0].pixel_correction.fixed_pattern.file.filename(), "fixed_pattern.stfpm");
  const Settings two = parse(replaced(
      kTwoHeads, "id: side\n", "id: side\n    pixel_correction: {fixed_pattern: {learn: true}}\n"));
  EXPECT_FALSE(two.heads[0].pixel_correction.fixed_pattern.learn);
  EXPECT_TRUE(two.heads[1].pixel_correction.fixed_pattern.learn);
  EXPECT_EQ(two.heads[0].pixel_correction.fixed_pattern.file.filename(),
            "fixed_pattern_zenith.stfpm");
  EXPECT_EQ(two.heads[1].pixel_correction.fixed_pattern.file.filename(),
            "fixed_pattern_side.stfpm");
  EXPECT_EQ(two.heads[1].pixel_correction.fixed_pattern.file.parent_path(), two.state_dir);
  // The first head's mounting and pixel correction are the sensor's (mirrored above heads:).
  EXPECT_EQ(two.pixel_correction.fixed_pattern.file,
            two.heads[0].pixel_correction.fixed_pattern.file);
  EXPECT_TRUE(two.base_from_head.isApprox(two.heads[0].base_from_head, 0.0));
}

TEST(SettingsHeads, BadHeadsAreNamed) {
  // Identical ids.
  expect_error(replaced(kTwoHeads, "id: side", "id: zenith"),
               {"heads[1].id", "zenith", "also the id of heads[0]"});
  // Two heads on one camera (by address, by serial).
  expect_error(replaced(kTwoHeads, "serial: CAM-2", "address: 10.0.0.5"),
               {"heads[1].source", "address 10.0.0.5", "heads[0]", "zenith", "its own camera"});
  expect_error(
      replaced(replaced(kTwoHeads, "address: 10.0.0.5", "serial: CAM-2"), "id: side", "id: port"),
      {"heads[1].source", "serial CAM-2", "its own camera"});
  // A mounting that is not a rotation (a reflection).
  expect_error(replaced(kTwoHeads,
                        "mounting: {boresight_elevation_deg: 45.0, boresight_azimuth_deg: 90.0, "
                        "rotation_deg: 0.0}",
                        "mounting: {base_from_head: [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}"),
               {"heads[1].mounting", "rotation"});
  // A head without an id, a bad id, and top-level source beside the list.
  expect_error(replaced(kTwoHeads, "id: side", "name: side"), {"heads[1]", "name"});
  expect_error(replaced(kTwoHeads, "id: side", "id: \"side head\""), {"heads[1].id", "side head"});
  expect_error(std::string(kTwoHeads) + "source: {type: sim, sim: {}}\n",
               {"source", "cannot be combined with heads"});
  expect_error(std::string(kTwoHeads) + "mounting: {boresight_elevation_deg: 90.0}\n",
               {"mounting", "cannot be combined with heads"});
  expect_error(std::string(kTwoHeads) + "pixel_correction: {fixed_pattern: {learn: true}}\n",
               {"pixel_correction", "cannot be combined with heads"});
  // Two learning heads, one map file.
  expect_error(replaced(replaced(kTwoHeads, "id: zenith\n",
                                 "id: zenith\n    pixel_correction: {fixed_pattern: {learn: true, "
                                 "file: /tmp/one.stfpm}}\n"),
                        "id: side\n",
                        "id: side\n    pixel_correction: {fixed_pattern: {learn: true, file: "
                        "/tmp/one.stfpm}}\n"),
               {"heads[1].pixel_correction", "/tmp/one.stfpm", "heads[0]"});
  expect_error("heads: []\n", {"heads", "list of one or more"});
  expect_error(replaced(kTwoHeads, "max_age_s: 0.25", "max_age_s: 0"), {"fusion.max_age_s", "'0'"});
}

}  // namespace
}  // namespace startrack::daemon
