// Writes the seed corpora of the reader fuzz targets (fuzz_*.cpp), one folder each under DIR,
// from the project's real files and from files its own writers make:
//   daemon_config/      config/startrackd.yaml and config/sensors/*.yaml (copied)
//   calibration_file/   a calibration written by write_calibration_file (physical and affine6)
//   catalog_file/       a 300-star catalog written by write_catalog_file
//   pattern_database/   a database built from that catalog's stars (version 2, XXH3)
//   iers_table/         tests/unit/astro/data/finals2000A_sample.txt (an IERS excerpt)
//   calibration_request/ the bytes of CalibrationRequest samples as `startrack calibrate
//                       --remote` fills them (optical by frames; leading with site and weather)
// Usage: make_fuzz_seeds SOURCE_DIR DIR
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/topic_traits.hpp"
#include "core/calib/calibration_file.hpp"
#include "core/catalog/catalog_file.hpp"
#include "core/catalog/star_catalog.hpp"
#include "core/common/units.hpp"
#include "core/ident/pattern_database.hpp"

namespace fs = std::filesystem;
using namespace startrack;

namespace {

void write_bytes(const fs::path& path, const void* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

void copy_into(const fs::path& file, const fs::path& dir) {
  fs::copy_file(file, dir / file.filename(), fs::copy_options::overwrite_existing);
}

calib::CalibrationRecord calibration(calib::SensorModelType type) {
  const calib::NominalGeometry g{1024, 1024, 5851.0};
  calib::CalibrationRecord r;
  r.created_utc = "2026-12-13T20:00:00.000Z";
  r.software_version = "make_fuzz_seeds";
  r.mode = type == calib::SensorModelType::kPhysical ? "leading" : "optical";
  r.model = calib::SensorModel::nominal(type, g);
  const std::size_t n = r.model.params().size();
  r.param_free.assign(n, true);
  r.covariance = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  for (Eigen::Index i = 0; i < r.covariance.rows(); ++i)
    r.covariance(i, i) = 1e-6 * static_cast<double>(i + 1);
  r.statistics = {{"out_of_sample", {{"total_rms_arcsec", 1.2}}}};
  r.provenance = {{"frames", 12}, {"site", {{"lat_deg", 38.5}, {"lon_deg", 121.4}}}};
  r.warnings = {"seed"};
  calib::finalize_record(r);
  return r;
}

std::vector<catalog::CatalogStar> stars(std::size_t count) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<catalog::CatalogStar> out(count);
  for (auto& s : out) {
    s.ra_rad = 2.0 * kPi * u(rng);
    s.dec_rad = std::asin(2.0 * u(rng) - 1.0);
    s.vmag = static_cast<float>(1.0 + 5.0 * u(rng));
    s.b_v = 0.6f;
    s.pm_ra_cosdec_rad_per_yr = 1e-9;
    s.pm_dec_rad_per_yr = -1e-9;
    s.parallax_mas = 10.0f;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: make_fuzz_seeds SOURCE_DIR DIR\n");
    return 2;
  }
  const fs::path source = argv[1], dir = argv[2];
  for (const char* sub : {"daemon_config", "calibration_file", "catalog_file", "pattern_database",
                          "iers_table", "calibration_request"}) {
    fs::create_directories(dir / sub);
  }
  copy_into(source / "config/startrackd.yaml", dir / "daemon_config");
  for (const auto& e : fs::directory_iterator(source / "config/sensors")) {
    copy_into(e.path(), dir / "daemon_config");
  }
  copy_into(source / "tests/unit/astro/data/finals2000A_sample.txt", dir / "iers_table");

  calib::write_calibration_file(calibration(calib::SensorModelType::kPhysical),
                                dir / "calibration_file/physical.json");
  calib::write_calibration_file(calibration(calib::SensorModelType::kAffine6),
                                dir / "calibration_file/affine6.json");

  const fs::path cat_path = dir / "catalog_file/stars300.stcat";
  catalog::write_catalog_file(cat_path, stars(300), std::string(64, 'a'), 18);
  const auto cat = catalog::StarCatalog::open(cat_path);
  std::vector<ident::DatabaseStarInput> inputs;
  for (std::uint32_t i = 0; i < cat.size(); ++i) {
    ident::DatabaseStarInput s;
    s.icrs_unit = cat.unit_vector(i);
    s.vmag = static_cast<double>(cat[i].vmag);
    s.astrometry = catalog::to_astrometry(cat[i]);
    s.catalog_id = cat[i].id;
    s.catalog_index = i;
    inputs.push_back(s);
  }
  ident::DatabaseBuildOptions options;
  options.fov_min_rad = deg_to_rad(20.0);
  options.fov_max_rad = deg_to_rad(30.0);
  options.pattern_stars_per_field = 6;
  const auto image = ident::build_pattern_database(inputs, options, cat.source_checksum());
  write_bytes(dir / "pattern_database/stars300.stpdb", image.data(), image.size());

  dds::CalibrationRequest optical{};
  dds::copy_bounded(optical.sensor_id, "startrack");
  dds::copy_bounded(optical.request_id, "req-1");
  dds::copy_bounded(optical.requester, "operator@bridge");
  optical.mode = startrack_CALIBRATION_OPTICAL;
  dds::copy_bounded(optical.model, "physical");
  optical.frames = 40;
  write_bytes(dir / "calibration_request/optical.bin", &optical, sizeof optical);
  dds::CalibrationRequest leading = optical;
  dds::copy_bounded(leading.request_id, "req-2");
  leading.mode = startrack_CALIBRATION_LEADING;
  dds::copy_bounded(leading.model, "poly14");
  leading.frames = 0;
  leading.duration_s = 120.0;
  leading.site_override = true;
  leading.site_lon_rad = deg_to_rad(121.394444);
  leading.site_lat_rad = deg_to_rad(38.522222);
  leading.site_height_m = 50.0;
  leading.weather_override = true;
  leading.pressure_hpa = 1013.0;
  leading.temperature_c = 5.0;
  leading.relative_humidity = 0.6;
  leading.dut1_s = 0.1;
  leading.dry_run = true;
  write_bytes(dir / "calibration_request/leading.bin", &leading, sizeof leading);
  std::printf("seed corpora written to %s\n", dir.c_str());
  return 0;
}
