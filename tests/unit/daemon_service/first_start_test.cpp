// `startrackd --prepare` (daemon/service/first_start.hpp): the pattern database's range follows
// the configured sensor's field of view; files present are kept untouched, byte for byte; a
// state directory that cannot be written is refused with its key. Building the catalog and
// the database themselves is what the package test sees on an installation (tests/package).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/common/input_error.hpp"
#include "daemon/config/settings.hpp"
#include "daemon/service/first_start.hpp"

namespace startrack::daemon {
namespace {

namespace fs = std::filesystem;

Settings parse(const std::string& text) {
  return parse_settings(YAML::Load(text), "test.yaml", "/etc/startrack");
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(FirstStart, DatabaseRangeFollowsTheFieldOfView) {
  // A 10 deg sensor: scripts/run.sh's database (8..12 deg, V 7).
  const PreparedDatabaseRange wide = database_range_for_fov(10.0);
  EXPECT_DOUBLE_EQ(wide.fov_min_deg, 8.0);
  EXPECT_DOUBLE_EQ(wide.fov_max_deg, 12.0);
  EXPECT_DOUBLE_EQ(wide.mag_limit, 7.0);
  // A 2 deg sensor: fainter stars, as `startrack db build --help` advises (V 10.5).
  const PreparedDatabaseRange narrow = database_range_for_fov(2.0);
  EXPECT_DOUBLE_EQ(narrow.fov_min_deg, 1.6);
  EXPECT_DOUBLE_EQ(narrow.fov_max_deg, 2.4);
  EXPECT_NEAR(narrow.mag_limit, 7.0 + 5.0 * std::log10(5.0), 1e-12);  // 10.49
  // Wider than 10 deg: V 7 stays (bright stars enough); the format's 60 deg bounds the top.
  EXPECT_DOUBLE_EQ(database_range_for_fov(20.0).mag_limit, 7.0);
  EXPECT_DOUBLE_EQ(database_range_for_fov(55.0).fov_max_deg, 60.0);
  EXPECT_THROW(database_range_for_fov(0.0), InputError);
  EXPECT_THROW(database_range_for_fov(std::nan("")), InputError);
}

TEST(FirstStart, FieldOfViewFromTheSensorModelOrTheSolver) {
  const Settings by_model = parse(R"(
sensor_model: {type: physical, width_px: 1024, height_px: 768, fov_deg: 10.0}
source: {type: sim, sim: {}}
)");
  EXPECT_NEAR(configured_fov_deg(by_model), 10.0, 1e-9);
  const Settings by_solver = parse(R"(
sensor_model: {type: physical, width_px: 1024, height_px: 768, fov_deg: 10.0}
solver: {fov_deg: 12.5}
source: {type: sim, sim: {}}
)");
  EXPECT_DOUBLE_EQ(configured_fov_deg(by_solver), 12.5);
}

TEST(FirstStart, FilesPresentAreKeptUntouched) {
  const fs::path dir =
      fs::temp_directory_path() / ("startrack-first-start-test-" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "catalog.stcat") << "not rebuilt";
  std::ofstream(dir / "patterns.stpdb") << "not rebuilt either";
  const Settings s = parse("state_dir: " + dir.string() + R"(
sensor_model: {type: physical, width_px: 1024, height_px: 1024, fov_deg: 10.0}
source: {type: sim, sim: {}}
)");
  const std::string report = prepare_state(s);
  EXPECT_NE(report.find("catalog " + (dir / "catalog.stcat").string() + ": present, kept"),
            std::string::npos)
      << report;
  EXPECT_NE(report.find("database " + (dir / "patterns.stpdb").string() + ": present, kept"),
            std::string::npos)
      << report;
  EXPECT_EQ(read_text(dir / "catalog.stcat"), "not rebuilt");
  EXPECT_EQ(read_text(dir / "patterns.stpdb"), "not rebuilt either");
  fs::remove_all(dir);
}

TEST(FirstStart, AStateDirectoryThatCannotBeWrittenIsRefusedByItsKey) {
  const Settings s = parse(R"(
state_dir: /proc/startrack-cannot-be-here
sensor_model: {type: physical, width_px: 1024, height_px: 1024, fov_deg: 10.0}
source: {type: sim, sim: {}}
)");
  try {
    prepare_state(s);
    ADD_FAILURE() << "no error for a state directory under /proc";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("state_dir"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace startrack::daemon
