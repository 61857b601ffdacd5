// The shipped example config/startrackd.yaml: its `source.sim` section is accepted by the sim
// plugin's own parser (keys, the sensor file relative to config/, the ship motion at the
// seed's site), so the example stays runnable as the plugin evolves. The star catalog is
// replaced by the synthetic sky here (the default catalog lives in /var/lib/startrack, which
// a build machine does not have); every other key is checked as shipped.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "daemon/config/settings.hpp"
#include "plugins/sim/sim_settings.hpp"

namespace startrack::daemon {
namespace {

TEST(ExampleConfig, SimSectionIsAcceptedByTheSimPlugin) {
  const std::filesystem::path example =
      std::filesystem::path(STARTRACK_SOURCE_DIR) / "config" / "startrackd.yaml";
  const Settings s = load_settings(example);
  ASSERT_EQ(s.source.type, "sim");
  YAML::Node section = YAML::Clone(s.source.section);
  ASSERT_FALSE(section["synthetic_sky"].IsDefined());
  ASSERT_FALSE(section["catalog"].IsDefined());
  section["synthetic_sky"] = true;
  const plugins::SourceContext context{s.source.key_path, s.config_dir.string(),
                                       s.state_dir.string(), s.source_name};
  const plugins::SimSettings sim = plugins::parse_sim_settings(section, context);
  EXPECT_EQ(sim.sensor_file,
            std::filesystem::path(STARTRACK_SOURCE_DIR) / "config" / "sensors" / "wide-10deg.yaml");
  // The daemon's nominal model has the simulated sensor's geometry.
  EXPECT_EQ(sim.sensor.nominal_geometry().width_px, s.sensor_model.model.geometry().width_px);
  EXPECT_EQ(sim.sensor.nominal_geometry().height_px, s.sensor_model.model.geometry().height_px);
  EXPECT_NEAR(sim.sensor.nominal_geometry().focal_length_px,
              s.sensor_model.model.geometry().focal_length_px,
              1e-9 * s.sensor_model.model.geometry().focal_length_px);
  // ... and the simulated sensor's true model, so the example's attitude is valid at once.
  ASSERT_EQ(sim.sensor.true_model_type, s.sensor_model.model.type());
  ASSERT_EQ(sim.sensor.true_model_params.size(), s.sensor_model.model.params().size());
  for (std::size_t i = 0; i < sim.sensor.true_model_params.size(); ++i) {
    EXPECT_NEAR(sim.sensor.true_model_params[i], s.sensor_model.model.params()[i],
                1e-12 * (1.0 + std::fabs(sim.sensor.true_model_params[i])))
        << "parameter " << calib::param_names(s.sensor_model.model.type())[i];
  }
  // The simulated ship is at the daemon's site.
  ASSERT_TRUE(sim.sequence.site.has_value());
  ASSERT_TRUE(s.site.has_value());
  EXPECT_EQ(sim.sequence.site->longitude_rad, s.site->longitude_rad);
  EXPECT_EQ(sim.sequence.site->latitude_rad, s.site->latitude_rad);
  EXPECT_EQ(sim.sequence.site->height_m, s.site->height_m);
}

// A plugin's error names the daemon's configuration file and the line within that file: the
// section the daemon hands over keeps its place in the document.
TEST(ExampleConfig, PluginErrorsNameTheConfigFileAndLine) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("startrack-example-test-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path config = dir / "startrackd.yaml";
  std::ofstream(config) << "sensor_model: {type: physical, width_px: 64, height_px: 64, "
                           "focal_px: 300}\n"
                           "source:\n"
                           "  type: sim\n"
                           "  sim:\n"
                           "    synthetic_sky: true\n"
                           "    sensor_file: " STARTRACK_SOURCE_DIR
                           "/config/sensors/wide-10deg.yaml\n"
                           "    frame_rate_hz: 0\n";
  const Settings s = load_settings(config);
  const plugins::SourceContext context{s.source.key_path, s.config_dir.string(),
                                       s.state_dir.string(), s.source_name};
  std::string message;
  try {
    (void)plugins::parse_sim_settings(s.source.section, context);
  } catch (const InputError& e) {
    message = e.what();
  }
  std::filesystem::remove_all(dir);
  EXPECT_NE(message.find("source.sim.frame_rate_hz '0' (from " + config.string() + " line 7)"),
            std::string::npos)
      << message;
}

}  // namespace
}  // namespace startrack::daemon
