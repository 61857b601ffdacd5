// startrack catalog build | info | query: the star catalog from the command line.

#include <nlohmann/json.hpp>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "core/astro/earth_orientation.hpp"
#include "core/astro/places.hpp"
#include "core/astro/site.hpp"
#include "core/astro/time_scales.hpp"
#include "core/catalog/catalog_file.hpp"
#include "core/catalog/cone_places.hpp"
#include "core/catalog/star_catalog.hpp"
#include "core/catalog/stellarium_import.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "generated/install_paths.hpp"
#include "tools/startrack/commands.hpp"
#include "tools/startrack/progress.hpp"
#include "tools/startrack/state_paths.hpp"

namespace startrack::cli {
namespace {

std::string flag_names(std::uint32_t flags) {
  std::string s;
  auto add = [&](std::uint32_t bit, const char* name) {
    if ((flags & bit) == 0) return;
    if (!s.empty()) s += ',';
    s += name;
  };
  add(catalog::kHasHip, "hip");
  add(catalog::kEpochCorrected, "epoch_corrected");
  add(catalog::kEpochSuspect, "epoch_suspect");
  add(catalog::kMergedComponent, "merged");
  add(catalog::kFromTychoLevel, "tycho");
  return s.empty() ? "-" : s;
}

// ---------------------------------------------------------------- build
struct BuildOptions {
  std::string stars_dir = install_paths::kStellariumStarsDir;
  std::string kstars = install_paths::kKstarsStarsDat;
  std::string out;
};

void run_build(const BuildOptions& o) {
  const std::string out = o.out.empty() ? default_catalog_path() : o.out;
  const auto start = std::chrono::steady_clock::now();
  catalog::StellariumImportOptions options;
  options.stars_dir = o.stars_dir;
  options.kstars_stars_dat = o.kstars;
  ProgressBar bar("catalog build", 7);
  options.progress = [&bar](std::size_t done, std::size_t) { bar.update(done); };
  catalog::ImportedCatalog imported = catalog::import_stellarium(options);
  const catalog::ImportReport report = imported.report;
  catalog::write_catalog_file(out, std::move(imported.stars), imported.source_checksum_hex);
  bar.update(7);
  bar.finish();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("wrote %s: %zu stars (%zu records read, %zu components merged), %zu bytes, %.1f s\n",
              out.c_str(), report.stars, report.records_read, report.merged_components,
              static_cast<std::size_t>(std::filesystem::file_size(out)), seconds);
  std::printf(
      "HIP stars %zu (proper motion from hip_pm.dat: %zu); epoch: %zu matched in "
      "stars.dat, %zu corrected (largest %.2f\"), %zu suspect\n",
      report.hip_stars, report.pm_from_hip_pm, report.kstars_matched, report.epoch_corrected,
      report.largest_epoch_correction_arcsec, report.epoch_suspect);
  std::printf("source checksum (SHA-256) %s\n", imported.source_checksum_hex.c_str());
}

// ---------------------------------------------------------------- info
void run_info(const std::string& path_option) {
  const std::string path = path_option.empty() ? default_catalog_path() : path_option;
  const catalog::StarCatalog cat = catalog::StarCatalog::open(path);
  constexpr int kFirstBin = -2, kLastBin = 11;  // bins [m, m+1) from -2 to 11
  std::array<std::size_t, kLastBin - kFirstBin> bins{};
  std::size_t hip = 0, merged = 0, corrected = 0, suspect = 0, tycho = 0, pm_hip = 0;
  double largest_correction_mas = 0.0;
  for (const catalog::CatalogStar& s : cat.stars()) {
    const int bin =
        std::clamp(static_cast<int>(std::floor(s.vmag)), kFirstBin, kLastBin - 1) - kFirstBin;
    ++bins[static_cast<std::size_t>(bin)];
    hip += (s.flags & catalog::kHasHip) ? 1 : 0;
    merged += (s.flags & catalog::kMergedComponent) ? 1 : 0;
    corrected += (s.flags & catalog::kEpochCorrected) ? 1 : 0;
    suspect += (s.flags & catalog::kEpochSuspect) ? 1 : 0;
    tycho += (s.flags & catalog::kFromTychoLevel) ? 1 : 0;
    pm_hip += (s.flags & catalog::kPmFromHipPm) ? 1 : 0;
    largest_correction_mas =
        std::max(largest_correction_mas, static_cast<double>(s.epoch_correction_mas));
  }
  std::printf("catalog %s\n", path.c_str());
  std::printf("stars %zu, file %zu bytes, source checksum %s\n", cat.size(),
              static_cast<std::size_t>(std::filesystem::file_size(path)),
              cat.source_checksum().c_str());
  std::printf("%-14s %8s %10s\n", "V", "stars", "cumulative");
  std::size_t cumulative = 0;
  for (std::size_t b = 0; b < bins.size(); ++b) {
    cumulative += bins[b];
    if (bins[b] == 0) continue;
    const int lo = static_cast<int>(b) + kFirstBin;
    std::printf("[%3d, %3d)     %8zu %10zu\n", lo, lo + 1, bins[b], cumulative);
  }
  std::printf(
      "flags: HIP %zu, Tycho-2 level %zu, pm from hip_pm.dat %zu, merged components "
      "%zu\n",
      hip, tycho, pm_hip, merged);
  std::printf("epoch: corrected %zu (largest %.3f\"), suspect %zu\n", corrected,
              largest_correction_mas / 1000.0, suspect);
  std::printf("largest proper motion %.3f\"/yr\n",
              cat.max_proper_motion_rad_per_yr() * kArcsecPerRad);
}

// ---------------------------------------------------------------- query
struct QueryOptions {
  std::string catalog_path;
  std::optional<double> ra_deg, dec_deg;
  bool zenith = false;
  double radius_deg = 1.0;
  double mag_limit = 6.0;
  std::string time;
  std::optional<double> lon_deg, lat_deg;
  double height_m = 0.0;
  double pressure_hpa = 0.0;
  double temperature_c = 10.0;
  double humidity = 0.5;
  double wavelength_um = 0.55;
  std::optional<double> dut1_s;
  std::string iers;
  std::string frame;
  bool json = false;
};

struct Row {
  std::uint32_t index = 0;
  bool has_place = false;
  double place_a_deg = 0.0, place_b_deg = 0.0;  // app RA/Dec, or az/zd
  double distance_deg = 0.0;
  Eigen::Vector3d enu = Eigen::Vector3d::Zero();
  double obs_ra_deg = 0.0, obs_dec_deg = 0.0, obs_ha_deg = 0.0;
};

std::string number(double value) {
  std::ostringstream s;
  s << std::setprecision(10) << value;
  return s.str();
}

void check_range(const char* what, double value, double lo, double hi, const char* unit,
                 const char* option) {
  if (!std::isfinite(value) || value < lo || value > hi) {
    throw_bad_value(what, number(value) + " " + unit, option,
                    "is outside [" + number(lo) + ", " + number(hi) + "] " + unit);
  }
}

void run_query(const QueryOptions& o) {
  if (o.zenith == (o.ra_deg.has_value() || o.dec_deg.has_value())) {
    throw InputError("give either --ra and --dec, or --zenith");
  }
  if (!o.zenith && !(o.ra_deg && o.dec_deg)) throw InputError("--ra and --dec go together");
  check_range("radius", o.radius_deg, 0.0, 90.0, "deg", "--radius");
  if (!std::isfinite(o.mag_limit))
    throw_bad_value("magnitude limit", o.mag_limit, "--mag-limit", "is not a number");
  if (o.ra_deg) check_range("right ascension", *o.ra_deg, -360.0, 360.0, "deg", "--ra");
  if (o.dec_deg) check_range("declination", *o.dec_deg, -90.0, 90.0, "deg", "--dec");

  std::string frame = o.frame;
  if (frame.empty()) frame = o.zenith ? "observed" : (o.time.empty() ? "icrs" : "cirs");
  if (frame != "icrs" && frame != "cirs" && frame != "tete" && frame != "observed") {
    throw_bad_value("frame", "'" + frame + "'", "--frame",
                    "is not one of icrs, cirs, tete, observed");
  }
  const bool needs_site = o.zenith || frame == "observed";
  const bool needs_time = o.zenith || frame != "icrs";
  if (needs_time && o.time.empty()) {
    throw InputError("frame " + frame + (o.zenith ? " and --zenith need" : " needs") +
                     " a time: give --time (ISO 8601 UTC)");
  }
  if (needs_site && !(o.lon_deg && o.lat_deg)) {
    throw InputError("--zenith and --frame observed need the site: give --lon and --lat");
  }
  if (o.lat_deg) check_range("latitude", *o.lat_deg, -90.0, 90.0, "deg", "--lat");
  if (o.lon_deg) check_range("longitude", *o.lon_deg, -180.0, 360.0, "deg", "--lon");
  check_range("height", o.height_m, -500.0, 20000.0, "m", "--height");
  check_range("pressure", o.pressure_hpa, 0.0, 1200.0, "hPa", "--pressure");
  check_range("temperature", o.temperature_c, -90.0, 60.0, "C", "--temperature");
  check_range("relative humidity", o.humidity, 0.0, 1.0, "(fraction)", "--humidity");
  check_range("wavelength", o.wavelength_um, 0.3, 30.0, "um", "--wavelength");
  if (o.dut1_s && !o.iers.empty()) throw InputError("give --dut1 or --iers, not both");

  const double radius = deg_to_rad(o.radius_deg);

  std::optional<astro::TimeScales> t;
  astro::EarthOrientation eop;
  if (!o.time.empty()) {
    const astro::TwoPartJd utc = astro::parse_utc_iso8601(o.time, "--time");
    std::string dut1_source = "--dut1";
    if (!o.iers.empty()) {
      eop = astro::IersTable::load_finals2000a(o.iers).at(utc);
      dut1_source = "--iers " + o.iers;
    } else {
      eop.dut1_s = o.dut1_s.value_or(0.0);
    }
    t = astro::time_scales_from_utc(utc, eop.dut1_s, dut1_source);
  }
  std::optional<astro::Site> site;
  if (o.lon_deg && o.lat_deg)
    site = astro::make_site_deg(*o.lon_deg, *o.lat_deg, o.height_m, "--lon/--lat/--height");
  const astro::Weather weather{o.pressure_hpa, o.temperature_c, o.humidity, o.wavelength_um};

  // Opened after every option is checked, so bad input is reported first.
  const catalog::StarCatalog cat =
      catalog::StarCatalog::open(o.catalog_path.empty() ? default_catalog_path() : o.catalog_path);
  std::vector<Row> rows;
  Eigen::Vector3d centre_icrs = Eigen::Vector3d::UnitZ();
  std::unique_ptr<astro::ObservedPlaces> observed;
  if (site && t) observed = std::make_unique<astro::ObservedPlaces>(*t, *site, weather, eop);

  if (frame == "observed") {
    Eigen::Vector3d centre_enu(0.0, 0.0, 1.0);
    if (!o.zenith) {
      // --ra/--dec name an ICRS J2000 direction; the cone is centred on its observed place.
      astro::CatalogAstrometry a;
      a.ra_rad = deg_to_rad(*o.ra_deg);
      a.dec_rad = deg_to_rad(*o.dec_deg);
      centre_enu = astro::east_north_up(observed->observe(a));
    }
    centre_icrs = catalog::icrs_from_observed(*observed, centre_enu);
    std::vector<catalog::ObservedStar> stars;
    catalog::cone_observed(cat, *observed, centre_enu, radius, o.mag_limit, stars);
    for (const auto& s : stars) {
      Row r;
      r.index = s.index;
      r.has_place = true;
      r.place_a_deg = rad_to_deg(s.place.azimuth_rad);
      r.place_b_deg = rad_to_deg(s.place.zenith_distance_rad);
      r.distance_deg = rad_to_deg(std::acos(std::clamp(s.enu.dot(centre_enu), -1.0, 1.0)));
      r.enu = s.enu;
      r.obs_ra_deg = rad_to_deg(s.place.ra_rad);
      r.obs_dec_deg = rad_to_deg(s.place.dec_rad);
      r.obs_ha_deg = rad_to_deg(s.place.hour_angle_rad);
      rows.push_back(r);
    }
  } else if (frame == "icrs") {
    if (o.zenith) {
      centre_icrs = catalog::icrs_from_observed(*observed, Eigen::Vector3d(0.0, 0.0, 1.0));
    } else {
      centre_icrs = astro::unit_vector({deg_to_rad(*o.ra_deg), deg_to_rad(*o.dec_deg)});
    }
    std::vector<std::uint32_t> indices;
    cat.cone(centre_icrs, radius, o.mag_limit, indices);
    for (const std::uint32_t i : indices) {
      Row r;
      r.index = i;
      r.distance_deg =
          rad_to_deg(std::acos(std::clamp(cat.unit_vector(i).dot(centre_icrs), -1.0, 1.0)));
      rows.push_back(r);
    }
  } else {
    const auto convention = frame == "cirs" ? astro::ApparentConvention::kCioBased
                                            : astro::ApparentConvention::kEquinoxBased;
    const astro::ApparentPlaces places(*t);
    Eigen::Vector3d centre;
    if (o.zenith) {
      centre = astro::unit_vector(observed->zenith(convention));
    } else {
      centre = astro::unit_vector({deg_to_rad(*o.ra_deg), deg_to_rad(*o.dec_deg)});
    }
    centre_icrs = catalog::icrs_from_apparent(places, convention, centre);
    std::vector<catalog::ApparentStar> stars;
    catalog::cone_apparent(cat, places, convention, centre, radius, o.mag_limit, stars);
    for (const auto& s : stars) {
      Row r;
      r.index = s.index;
      r.has_place = true;
      r.place_a_deg = rad_to_deg(s.place.ra_rad);
      r.place_b_deg = rad_to_deg(s.place.dec_rad);
      r.distance_deg = rad_to_deg(std::acos(std::clamp(s.unit.dot(centre), -1.0, 1.0)));
      rows.push_back(r);
    }
  }

  const astro::RaDec c = astro::ra_dec_of(centre_icrs);
  if (o.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const Row& r : rows) {
      const catalog::CatalogStar& s = cat[r.index];
      nlohmann::json j;
      j["id"] = s.id;
      j["has_hip"] = (s.flags & catalog::kHasHip) != 0;
      j["vmag"] = std::round(static_cast<double>(s.vmag) * 1000.0) / 1000.0;
      j["b_v"] = std::round(static_cast<double>(s.b_v) * 1000.0) / 1000.0;
      j["ra_deg"] = rad_to_deg(s.ra_rad);
      j["dec_deg"] = rad_to_deg(s.dec_rad);
      j["pm_ra_cosdec_mas_yr"] = s.pm_ra_cosdec_rad_per_yr / kRadPerMas;
      j["pm_dec_mas_yr"] = s.pm_dec_rad_per_yr / kRadPerMas;
      j["parallax_mas"] = s.parallax_mas;
      j["flags"] = flag_names(s.flags);
      j["distance_deg"] = r.distance_deg;
      if (r.has_place) {
        j["frame"] = frame;
        if (frame == "observed") {
          j["az_deg"] = r.place_a_deg;
          j["zd_deg"] = r.place_b_deg;
          j["enu"] = {r.enu.x(), r.enu.y(), r.enu.z()};
          j["obs_ra_deg"] = r.obs_ra_deg;
          j["obs_dec_deg"] = r.obs_dec_deg;
          j["obs_ha_deg"] = r.obs_ha_deg;
        } else {
          j["app_ra_deg"] = r.place_a_deg;
          j["app_dec_deg"] = r.place_b_deg;
        }
      }
      out.push_back(j);
    }
    std::printf("%s\n", out.dump(1).c_str());
    return;
  }
  std::printf(
      "# %zu stars with V <= %.2f within %.3f deg; frame %s; centre ICRS RA %.6f Dec "
      "%+.6f deg%s\n",
      rows.size(), o.mag_limit, o.radius_deg, frame.c_str(), rad_to_deg(c.ra_rad),
      rad_to_deg(c.dec_rad), t ? (" at " + astro::format_utc_iso8601(t->utc)).c_str() : "");
  const bool obs = frame == "observed";
  std::printf("%-9s %6s %6s %12s %12s", "id", "V", "B-V", "ra_deg", "dec_deg");
  if (frame != "icrs")
    std::printf(" %12s %12s", obs ? "az_deg" : "app_ra_deg", obs ? "zd_deg" : "app_dec_deg");
  std::printf(" %9s  %s\n", "dist_deg", "flags");
  for (const Row& r : rows) {
    const catalog::CatalogStar& s = cat[r.index];
    std::printf("%-9u %6.2f %6.2f %12.7f %+12.7f", s.id, static_cast<double>(s.vmag),
                static_cast<double>(s.b_v), rad_to_deg(s.ra_rad), rad_to_deg(s.dec_rad));
    if (r.has_place) std::printf(" %12.7f %12.7f", r.place_a_deg, r.place_b_deg);
    std::printf(" %9.5f  %s\n", r.distance_deg, flag_names(s.flags).c_str());
  }
}

}  // namespace

void add_catalog_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("catalog", "Build, inspect and query the star catalog");
  cmd->require_subcommand(1);

  auto build_options = std::make_shared<BuildOptions>();
  CLI::App* build = cmd->add_subcommand(
      "build", "Import Stellarium's star catalog (Debian stellarium-data) into a .stcat file");
  build->add_option("--stars-dir", build_options->stars_dir, "Stellarium's stars/default folder")
      ->capture_default_str();
  build
      ->add_option("--kstars", build_options->kstars,
                   "kstars-data's stars.dat, the J2000 reference for the epoch correction ('' "
                   "to skip it and flag every high-proper-motion star suspect)")
      ->capture_default_str();
  build->add_option("--out", build_options->out,
                    "output file (default " + default_catalog_path() + ")");
  build->callback([build_options] { run_build(*build_options); });

  auto info_path = std::make_shared<std::string>();
  CLI::App* info =
      cmd->add_subcommand("info", "Counts per magnitude bin, flags, epoch corrections");
  info->add_option("--catalog", *info_path,
                   "catalog file (default " + default_catalog_path() + ")");
  info->callback([info_path] { run_info(*info_path); });

  auto q = std::make_shared<QueryOptions>();
  CLI::App* query = cmd->add_subcommand(
      "query",
      "Stars in a cone, at J2000 (frame icrs) or at an instant (cirs, tete: geocentric "
      "apparent; observed: topocentric with refraction).\n"
      "Table by default. --json prints an array of objects with: id (HIP number, or 1000000 + "
      "index when has_hip is false: valid with the catalog's source checksum only), has_hip, "
      "vmag, b_v, ra_deg, dec_deg (ICRS, epoch J2000), pm_ra_cosdec_mas_yr, pm_dec_mas_yr, "
      "parallax_mas, flags, distance_deg (from the centre, in the frame asked for) and, when a "
      "time is given: frame, app_ra_deg, app_dec_deg (cirs or tete), or az_deg (from north "
      "through east), zd_deg (observed, refracted), enu [east, north, up], obs_ra_deg, "
      "obs_dec_deg, obs_ha_deg (observed).");
  query->add_option("--catalog", q->catalog_path,
                    "catalog file (default " + default_catalog_path() + ")");
  query->add_option("--ra", q->ra_deg,
                    "cone centre right ascension, deg: in the frame asked for (ICRS J2000 for "
                    "icrs and observed, apparent for cirs and tete)");
  query->add_option("--dec", q->dec_deg, "cone centre declination, deg (as --ra)");
  query->add_flag("--zenith", q->zenith, "centre the cone on the site's zenith at --time");
  query->add_option("--radius", q->radius_deg, "cone radius, deg")->required();
  query->add_option("--mag-limit", q->mag_limit, "faintest V magnitude")->required();
  query->add_option("--time", q->time, "UTC instant, ISO 8601 (2026-12-13T20:00:00Z)");
  query->add_option("--lon", q->lon_deg, "site longitude, deg east");
  query->add_option("--lat", q->lat_deg, "site geodetic latitude, deg");
  query->add_option("--height", q->height_m, "site height above the ellipsoid, m")
      ->capture_default_str();
  query->add_option("--pressure", q->pressure_hpa, "air pressure, hPa (0: no refraction)")
      ->capture_default_str();
  query->add_option("--temperature", q->temperature_c, "air temperature, C")->capture_default_str();
  query->add_option("--humidity", q->humidity, "relative humidity, 0..1")->capture_default_str();
  query->add_option("--wavelength", q->wavelength_um, "effective wavelength, um")
      ->capture_default_str();
  query->add_option("--dut1", q->dut1_s, "UT1 - UTC, s (|DUT1| <= 0.9; default 0)");
  query->add_option("--iers", q->iers, "IERS finals2000A file for DUT1 and polar motion");
  query->add_option("--frame", q->frame,
                    "icrs | cirs | tete | observed (default: observed with --zenith, else cirs "
                    "with --time, else icrs)");
  query->add_flag("--json", q->json, "print a JSON array instead of a table");
  query->callback([q] { run_query(*q); });
}

}  // namespace startrack::cli
