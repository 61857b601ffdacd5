#include "adapters/sim_output/truth_json.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "adapters/fits/image_io.hpp"
#include "adapters/sim_output/sim_fits.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/image/opencv_interop.hpp"
#include "tests/unit/sim/sim_test_support.hpp"

namespace startrack::sim_output {
namespace {

sim::SceneTruth site_truth() {
  sim::SceneSpec spec;
  sim::SitePointing p;
  p.site = astro::make_site_deg(121.39, 38.52, 50.0, "test");
  p.utc = astro::parse_utc_iso8601("2013-12-14T12:00:00Z", "test");
  p.weather = astro::Weather{1013.0, 5.0, 0.6, 0.6};
  p.base = {deg_to_rad(10.0), deg_to_rad(2.0), deg_to_rad(-3.0)};
  spec.pointing = p;
  spec.extras.false_stars = 2;
  spec.extras.streaks = 1;
  spec.extras.missing_fraction = 0.1;
  return sim::compute_scene(sim::testing::seed_like_sensor(), spec,
                            sim::testing::synthetic_stars());
}

// The truth sidecar read back from the file holds the same truth, and the self-consistency of
// issue 3 holds on the FILE's numbers: pixel -> sky with the true model -> pixel within 1e-6 px,
// and the sky direction equals the recorded place direction within 1e-6 arcsec.
TEST(TruthJson, FileRoundTripKeepsTheTruthExact) {
  const sim::SensorDescription sensor = sim::testing::seed_like_sensor();
  const sim::SceneTruth truth = site_truth();
  const auto path = std::filesystem::temp_directory_path() / "startrack_truth_test.json";
  write_truth_json(path, truth_to_json(truth, sensor, "frame.fits"));
  const sim::SceneTruth back = read_truth_json(path);
  std::filesystem::remove(path);
  ASSERT_EQ(back.stars.size(), truth.stars.size());
  EXPECT_EQ(back.place, sim::PlaceKind::kObserved);
  EXPECT_EQ(back.model_params, truth.model_params);
  EXPECT_EQ((back.base_from_icrs - truth.base_from_icrs).norm(), 0.0);
  EXPECT_EQ(back.false_objects.size(), 3u);
  const calib::SensorModel model = back.model();
  double worst_px = 0.0, worst_arcsec = 0.0;
  for (std::size_t i = 0; i < back.stars.size(); ++i) {
    const sim::TruthStar& t = back.stars[i];
    EXPECT_EQ(t.x_px, truth.stars[i].x_px);  // 17 significant digits: exact
    const auto d = model.pixel_to_base_direction({t.x_px, t.y_px});
    ASSERT_TRUE(d.has_value());
    worst_arcsec =
        std::max(worst_arcsec, rad_to_arcsec(frames::angle_between_rad(*d, t.base_direction)));
    const auto p = model.base_direction_to_pixel(*d);
    ASSERT_TRUE(p.has_value());
    worst_px = std::max({worst_px, std::fabs(p->x_px - t.x_px), std::fabs(p->y_px - t.y_px)});
  }
  EXPECT_LT(worst_px, 1e-6);
  EXPECT_LT(worst_arcsec, 1e-6);
}

TEST(TruthJson, RejectsBrokenFiles) {
  const auto path = std::filesystem::temp_directory_path() / "startrack_truth_bad.json";
  { std::ofstream(path) << "{\"format\": \"something-else\", \"version\": 1}"; }
  EXPECT_THROW(read_truth_json(path), InputError);
  { std::ofstream(path) << "{\"format\": \"startrack-sim-truth\", \"version\": 1}"; }
  try {
    read_truth_json(path);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("seed"), std::string::npos) << e.what();
  }
  { std::ofstream(path) << "{\"format\": "; }
  EXPECT_THROW(read_truth_json(path), InputError);
  std::filesystem::remove(path);
}

// The FITS file: 16-bit pixels in stored order and the standard keywords, read back with the
// extraction side's reader.
TEST(SimFits, WritesPixelsAndStandardKeywords) {
  const sim::SensorDescription sensor = sim::testing::seed_like_sensor();
  const sim::SceneTruth truth = site_truth();
  const cv::Mat frame = startrack::image::to_mat(sim::render_scene(sensor, truth));
  const auto path = std::filesystem::temp_directory_path() / "startrack_sim_test.fits";
  write_sim_fits(path, startrack::image::to_image(frame), sensor, truth, "x.truth.json");
  const adapters::LoadedImage image = adapters::read_image(path);
  std::filesystem::remove(path);
  ASSERT_EQ(startrack::image::to_mat(image.pixels).type(), CV_16UC1);
  EXPECT_EQ(cv::norm(startrack::image::to_mat(image.pixels), frame, cv::NORM_INF), 0.0);
  EXPECT_EQ(image.card("DATE-OBS"), "2013-12-14T11:59:59.900");  // start = mid - 0.1 s
  EXPECT_NEAR(std::stod(image.card("OBSGEO-B")), 38.52, 1e-9);
  EXPECT_NEAR(std::stod(image.card("OBSGEO-L")), 121.39, 1e-9);
  EXPECT_NEAR(std::stod(image.card("EXPTIME")), 0.2, 1e-12);
  EXPECT_NEAR(std::stod(image.card("PRESSURE")), 1013.0, 1e-9);
  EXPECT_EQ(image.card("CTYPE1"), "RA---TAN");
  // CRPIX is 1-based: the centre of a 1024 px axis is x = 511.5, FITS 512.5.
  EXPECT_NEAR(std::stod(image.card("CRPIX1")), 512.5, 1e-12);
}

}  // namespace
}  // namespace startrack::sim_output
