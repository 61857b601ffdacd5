// `startrack db build | info`: the pattern database for lost-in-space identification
// (core/ident/pattern_database.hpp, docs/identification.md).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "core/catalog/star_catalog.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/ident/catalog_input.hpp"
#include "core/ident/pattern_database.hpp"
#include "tools/startrack/commands.hpp"
#include "tools/startrack/progress.hpp"
#include "tools/startrack/state_paths.hpp"

namespace startrack::cli {

namespace {

struct DbBuildArgs {
  std::string catalog;
  std::string out;
  double fov_min_deg = 10.0;
  double fov_max_deg = 20.0;
  double mag_limit = 7.0;
  int pattern_stars = 8;
  double lattice_spacing = 0.3;
  double ratio_tolerance = 0.01;
};

void run_build(const DbBuildArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string catalog_path = a.catalog.empty() ? default_catalog_path() : a.catalog;
  const std::string out = a.out.empty() ? default_database_path() : a.out;
  if (!(a.fov_min_deg > 0.0) || !(a.fov_max_deg >= a.fov_min_deg) || !(a.fov_max_deg <= 60.0)) {
    throw_bad_value("field of view range",
                    std::to_string(a.fov_min_deg) + ".." + std::to_string(a.fov_max_deg) + " deg",
                    "--fov-min/--fov-max", "must satisfy 0 < min <= max <= 60 deg");
  }
  const catalog::StarCatalog catalog = catalog::StarCatalog::open(catalog_path);
  const auto input = ident::database_input_from_catalog(catalog, a.mag_limit);
  ident::DatabaseBuildOptions options;
  options.fov_min_rad = deg_to_rad(a.fov_min_deg);
  options.fov_max_rad = deg_to_rad(a.fov_max_deg);
  options.mag_limit = a.mag_limit;
  options.pattern_stars_per_field = a.pattern_stars;
  options.lattice_spacing_fov = a.lattice_spacing;
  options.ratio_tolerance = a.ratio_tolerance;
  ProgressBar bar("db build", 1);
  std::size_t total_seen = 1;
  options.progress = [&](std::size_t done, std::size_t total) {
    if (total != total_seen) {
      bar = ProgressBar("db build", total);
      total_seen = total;
    }
    bar.update(done);
  };
  const auto image = ident::build_pattern_database(input, options, catalog.source_checksum());
  bar.finish();
  ident::write_database_file(out, image);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto db = ident::PatternDatabase::from_image(image, out);
  const auto& h = db.header();
  std::printf(
      "wrote %s: %u stars (V <= %.2f), %u patterns at %u scales (FOV %.2f..%.2f deg), %zu "
      "bytes, %.1f s\n",
      out.c_str(), h.star_count, h.mag_limit, h.pattern_count, h.scale_count, a.fov_min_deg,
      a.fov_max_deg, db.file_bytes(), seconds);
}

void run_info(const std::string& path_option, bool json) {
  const std::string path = path_option.empty() ? default_database_path() : path_option;
  const auto db = ident::PatternDatabase::open(path, ident::PatternDatabase::Check::kFull);
  const auto& h = db.header();
  nlohmann::json j{{"file", path},
                   {"version", h.version},
                   {"bytes", db.file_bytes()},
                   {"fov_min_deg", rad_to_deg(h.fov_min_rad)},
                   {"fov_max_deg", rad_to_deg(h.fov_max_rad)},
                   {"mag_limit", h.mag_limit},
                   {"stars", h.star_count},
                   {"patterns", h.pattern_count},
                   {"scales", h.scale_count},
                   {"pattern_stars_per_field", h.pattern_stars_per_field},
                   {"ratio_tolerance", h.ratio_tolerance},
                   {"ratio_bins", h.ratio_bins},
                   {"cell_size_deg", rad_to_deg(h.cell_size_rad)},
                   {"catalog_checksum", std::string(h.catalog_checksum)}};
  if (json) {
    std::printf("%s\n", j.dump().c_str());
    return;
  }
  for (const auto& [key, value] : j.items())
    std::printf("%-24s %s\n", key.c_str(), value.dump().c_str());
}

}  // namespace

void add_db_command(CLI::App& app) {
  CLI::App* db = app.add_subcommand("db", "Pattern database for lost-in-space identification");
  db->require_subcommand(1);

  auto args = std::make_shared<DbBuildArgs>();
  CLI::App* build = db->add_subcommand(
      "build",
      "Build the pattern database from the star catalog for a field-of-view range and magnitude "
      "limit (atomic write). Typical: --fov-min 10 --fov-max 20 --mag-limit 7 for 10-20 deg "
      "sensors; --fov-min 1.5 --fov-max 2.5 --mag-limit 10.5 for a 2 deg sensor.");
  build->add_option("--catalog", args->catalog,
                    "catalog file (default " + default_catalog_path() + ")");
  build->add_option("--out", args->out, "output file (default " + default_database_path() + ")");
  build
      ->add_option("--fov-min", args->fov_min_deg,
                   "smallest field of view, deg (larger detector dimension)")
      ->capture_default_str();
  build->add_option("--fov-max", args->fov_max_deg, "largest field of view, deg")
      ->capture_default_str();
  build->add_option("--mag-limit", args->mag_limit, "faintest V magnitude stored")
      ->capture_default_str();
  build
      ->add_option("--pattern-stars", args->pattern_stars,
                   "brightest stars per lattice field (4..16)")
      ->capture_default_str();
  build
      ->add_option("--lattice-spacing", args->lattice_spacing,
                   "lattice field spacing, in fields of view")
      ->capture_default_str();
  build->add_option("--ratio-tolerance", args->ratio_tolerance, "edge-ratio design tolerance")
      ->capture_default_str();
  build->callback([args] { run_build(*args); });

  auto info_path = std::make_shared<std::string>();
  auto info_json = std::make_shared<bool>(false);
  CLI::App* info =
      db->add_subcommand("info", "Validate a pattern database and print its parameters");
  info->add_option("--db", *info_path, "database file (default " + default_database_path() + ")");
  info->add_flag("--json", *info_json, "one JSON object");
  info->callback([info_path, info_json] { run_info(*info_path, *info_json); });
}

}  // namespace startrack::cli
