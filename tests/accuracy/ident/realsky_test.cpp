// Blind identification of the real-sky photographs of ../shared/data/real-sky (29 images,
// README there) against astrometry.net's centres (peers.jsonl). Skips with a message when the
// images are absent (the catalog comes from the catalog_file fixture). Label: accuracy.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "adapters/fits/image_io.hpp"
#include "core/attitude/boresight.hpp"
#include "core/catalog/star_catalog.hpp"
#include "core/common/units.hpp"
#include "core/ident/catalog_input.hpp"
#include "core/ident/identifier.hpp"
#include "core/ident/point_sources.hpp"
#include "core/image/extract.hpp"

namespace startrack::ident {
namespace {

TEST(RealSky, BlindSolvesAgreeWithAstrometryNet) {
  const std::filesystem::path data =
      std::filesystem::path(STARTRACK_SOURCE_DIR) / ".." / "shared" / "data" / "real-sky";
  const std::filesystem::path catalog_path =
      std::filesystem::path(STARTRACK_STATE_DIR) / "catalog.stcat";
  if (!std::filesystem::exists(data / "peers.jsonl"))
    GTEST_SKIP() << "no real-sky data at " << data;
  if (!std::filesystem::exists(catalog_path))
    GTEST_SKIP() << "no catalog at " << catalog_path << " (startrack catalog build)";
  const auto catalog = catalog::StarCatalog::open(catalog_path);
  DatabaseBuildOptions options;
  options.fov_min_rad = deg_to_rad(8.0);
  options.fov_max_rad = deg_to_rad(32.0);
  options.mag_limit = 7.0;
  const auto db = PatternDatabase::from_image(
      build_pattern_database(database_input_from_catalog(catalog, 7.0), options, "test"),
      "real-sky test db");
  std::ifstream peers(data / "peers.jsonl");
  std::string line;
  int images = 0, solved = 0;
  while (std::getline(peers, line)) {
    const auto peer = nlohmann::json::parse(line);
    const std::string file = peer["file"];
    ++images;
    const auto loaded = adapters::read_image(data / file);
    image::ExtractOptions extract;
    extract.bit_depth = loaded.bit_depth;
    extract.max_stars = 300;
    const auto extracted = image::extract_stars(image::view_of(loaded.pixels), extract);
    std::vector<Detection> detections;
    for (const auto& s : extracted.stars)
      detections.push_back({s.x_px, s.y_px, s.flux_adu, s.snr, s.fwhm_px});
    const auto found =
        identify_point_sources(db, detections, extracted.width_px, extracted.height_px, {}, {});
    const Identification& id = found.identification;
    if (!id.solved) continue;
    ++solved;
    const auto b = attitude::boresight_of(id.sensor_from_icrs);
    const double ra = peer["astrometry_net"]["ra_deg"], dec = peer["astrometry_net"]["dec_deg"];
    const Eigen::Vector3d ref = astro::unit_vector({deg_to_rad(ra), deg_to_rad(dec)});
    const Eigen::Vector3d got = astro::unit_vector({b.ra_rad, b.dec_rad});
    // 60": the README's tolerance that tells right from wrong (peers differ by tens of ").
    EXPECT_LT(rad_to_arcsec(std::atan2(ref.cross(got).norm(), ref.dot(got))), 60.0) << file;
    EXPECT_LE(id.false_match_probability, 1e-9) << file;
  }
  EXPECT_EQ(images, 29);
  // All 29 (tree.jpg on the second, compact attempt); cedar-solve solved 27, tetra3 19.
  EXPECT_EQ(solved, 29);
}

}  // namespace
}  // namespace startrack::ident
