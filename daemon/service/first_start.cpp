#include "daemon/service/first_start.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>

#include "core/catalog/catalog_file.hpp"
#include "core/catalog/star_catalog.hpp"
#include "core/catalog/stellarium_import.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/ident/catalog_input.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/ident/pinhole.hpp"
#include "daemon/service/path_checks.hpp"
#include "generated/install_paths.hpp"

namespace startrack::daemon {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::string fixed(double value, int decimals) {
  char text[32];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return text;
}

// Stage: the star catalog, from stellarium-data (and kstars-data's stars.dat when installed).
std::string prepare_catalog(const Settings& s) {
  std::error_code ec;
  if (fs::exists(s.catalog, ec)) return "catalog " + s.catalog.string() + ": present, kept";
  check_writable_directory(s.catalog.parent_path(), "catalog", "the folder of the star catalog",
                           s.source_name);
  catalog::StellariumImportOptions options;
  options.stars_dir = install_paths::kStellariumStarsDir;
  if (fs::exists(install_paths::kKstarsStarsDat, ec)) {
    options.kstars_stars_dat = install_paths::kKstarsStarsDat;
  } else {
    spdlog::warn(
        "first start: {} (Debian package kstars-data) is not installed: the catalog's "
        "high-proper-motion stars are flagged suspect instead of corrected to epoch J2000",
        install_paths::kKstarsStarsDat);
  }
  spdlog::warn(
      "first start: the star catalog {} (key catalog, from {}) does not exist: building it "
      "from stellarium-data ({}), about 30 s",
      s.catalog.string(), s.source_name, options.stars_dir.string());
  const auto start = Clock::now();
  catalog::ImportedCatalog imported = catalog::import_stellarium(options);
  const std::size_t stars = imported.report.stars;
  catalog::write_catalog_file(s.catalog, std::move(imported.stars), imported.source_checksum_hex);
  const std::string line = "catalog " + s.catalog.string() + ": built, " + std::to_string(stars) +
                           " stars, " + fixed(seconds_since(start), 1) + " s";
  spdlog::info("first start: {}", line);
  return line;
}

// Stage: the pattern database for the configured sensor's field of view.
std::string prepare_database(const Settings& s) {
  std::error_code ec;
  if (fs::exists(s.database, ec)) return "database " + s.database.string() + ": present, kept";
  check_writable_directory(s.database.parent_path(), "database",
                           "the folder of the pattern database", s.source_name);
  const double fov_deg = configured_fov_deg(s);
  const PreparedDatabaseRange range = database_range_for_fov(fov_deg);
  spdlog::warn(
      "first start: the pattern database {} (key database, from {}) does not exist: building "
      "it for the configured sensor's {} deg field of view (FOV {}..{} deg, V <= {}) from {}",
      s.database.string(), s.source_name, fixed(fov_deg, 2), fixed(range.fov_min_deg, 2),
      fixed(range.fov_max_deg, 2), fixed(range.mag_limit, 2), s.catalog.string());
  const auto start = Clock::now();
  const catalog::StarCatalog catalog = catalog::StarCatalog::open(s.catalog);
  const auto input = ident::database_input_from_catalog(catalog, range.mag_limit);
  ident::DatabaseBuildOptions options;
  options.fov_min_rad = deg_to_rad(range.fov_min_deg);
  options.fov_max_rad = deg_to_rad(range.fov_max_deg);
  options.mag_limit = range.mag_limit;
  const auto image = ident::build_pattern_database(input, options, catalog.source_checksum());
  ident::write_database_file(s.database, image);
  const std::string line = "database " + s.database.string() + ": built for FOV " +
                           fixed(range.fov_min_deg, 2) + ".." + fixed(range.fov_max_deg, 2) +
                           " deg, V <= " + fixed(range.mag_limit, 2) + ", " +
                           fixed(seconds_since(start), 1) + " s";
  spdlog::info("first start: {}", line);
  return line;
}

}  // namespace

PreparedDatabaseRange database_range_for_fov(double fov_deg) {
  if (!(fov_deg > 0.0) || !(fov_deg < 120.0)) {
    throw InputError("the sensor's field of view " + std::to_string(fov_deg) +
                     " deg is outside (0, 120) deg: no pattern database can be built for it");
  }
  PreparedDatabaseRange range;
  range.fov_min_deg = 0.8 * fov_deg;
  range.fov_max_deg = std::min(1.2 * fov_deg, 60.0);  // the database format's largest
  range.mag_limit = std::clamp(7.0 + 5.0 * std::log10(10.0 / fov_deg), 7.0, 10.5);
  return range;
}

double configured_fov_deg(const Settings& s) {
  if (s.solver.fov_deg > 0.0) return s.solver.fov_deg;
  const calib::NominalGeometry& g = s.sensor_model.model.geometry();
  const ident::PinholeCamera camera{g.width_px, g.height_px, g.focal_length_px, g.centre_x_px(),
                                    g.centre_y_px()};
  return rad_to_deg(camera.fov_rad());
}

std::string prepare_state(const Settings& settings) {
  check_writable_directory(settings.state_dir, "state_dir", "the state directory",
                           settings.source_name);
  const std::string catalog_line = prepare_catalog(settings);
  const std::string database_line = prepare_database(settings);
  return catalog_line + "\n" + database_line;
}

}  // namespace startrack::daemon
