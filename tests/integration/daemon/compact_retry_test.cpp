// startrackd on a frame whose extended bright blobs own the median detection width, as the lit
// foliage does in the real-sky tree.jpg: the first lost-in-space attempt (point sources cut at
// 2.5 x the median width, brightest first) sees mostly blobs and fails; the compact second
// attempt (ident::identify_point_sources) solves it. The frame is rendered from the real
// catalog with exact truth, the blobs are clusters of faint point sources spread over 6-59 px
// FWHM (a decade, like foliage: no common width), the daemon replays it and must publish a
// VALID attitude within 3 sigma of the truth: the daemon solves through the same code as
// `startrack solve`, which is what made tree.jpg solve.
#include <signal.h>

#include <random>

#include "adapters/fits/image_io.hpp"
#include "adapters/sim_output/sensor_file.hpp"
#include "adapters/sim_output/sim_fits.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/ident/point_sources.hpp"
#include "core/image/extract.hpp"
#include "core/sim/sky_scene.hpp"
#include "core/sim/sky_sequence.hpp"
#include "tests/integration/daemon/daemon_test_support.hpp"

namespace startrack::testing {
namespace {

using namespace std::chrono_literals;

// Extended light: `count` blobs at random places, each `points_per_blob` point sources, each
// far below the detection limit alone (10-100 e-), together a smooth blob,
// scattered by a Gaussian of standard deviation sigma (log-uniform in [2.5, 25] px, i.e. FWHM
// 6-59 px), each blob carrying log-uniform 2e4-2e5 electrons: brighter than all but the
// brightest stars of a 10 deg field to V 7 (V 4 gives 5e3 e- with this sensor).
std::vector<sim::PointSource> foliage(int width_px, int height_px, int count, std::uint64_t seed) {
  constexpr int points_per_blob = 2000;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> x(40.0, width_px - 40.0), y(40.0, height_px - 40.0);
  std::uniform_real_distribution<double> log_sigma(std::log(2.5), std::log(25.0));
  std::uniform_real_distribution<double> log_flux(std::log(2e4), std::log(2e5));
  std::normal_distribution<double> unit;
  std::vector<sim::PointSource> out;
  for (int b = 0; b < count; ++b) {
    const double cx = x(rng), cy = y(rng), sigma = std::exp(log_sigma(rng));
    const double flux = std::exp(log_flux(rng)) / points_per_blob;
    for (int k = 0; k < points_per_blob; ++k) {
      out.push_back({cx + sigma * unit(rng), cy + sigma * unit(rng), flux});
    }
  }
  return out;
}

TEST(DaemonCompactRetry, BlobsOwningTheMedianWidthSolveOnTheCompactAttempt) {
  const std::string state = STARTRACK_STATE_DIR;
  const auto dir = scratch_dir("compact");
  std::filesystem::create_directories(dir / "frames");
  const sim::SensorDescription sensor = sim_output::load_sensor_description(
      std::filesystem::path(STARTRACK_SOURCE_DIR) / "config/sensors/wide-10deg.yaml");
  sim::SceneSpec spec;
  sim::IcrsPointing pointing;
  pointing.sky = {deg_to_rad(84.0), deg_to_rad(2.0), deg_to_rad(30.0)};  // Orion's belt
  pointing.utc = astro::utc_from_calendar(2026, 12, 13, 20, 0, 0.0, "test");
  spec.pointing = pointing;
  spec.seed = 11;
  const sim::SceneTruth truth =
      sim::compute_scene(sensor, spec, sim::catalog_star_source(state + "/catalog.stcat"));
  std::vector<sim::PointSource> sources = sim::point_sources(truth);
  int stars_on_detector = 0;
  for (const auto& s : truth.stars) stars_on_detector += s.on_detector && s.rendered ? 1 : 0;
  // Twice as many blobs as stars: they own the median width.
  const auto blobs =
      foliage(sensor.detector.width_px, sensor.detector.height_px, 3 * stars_on_detector / 2, 5);
  sources.insert(sources.end(), blobs.begin(), blobs.end());
  const auto frame = sim::render_frame(sensor.detector, sources, sim::exposure_spec(truth));
  const auto file = dir / "frames" / "foliage.fits";
  sim_output::write_sim_fits(file, frame, sensor, truth, "foliage.truth.json");

  // The frame is what the test says it is: lost-in-space on the point sources of the first cut
  // fails, the compact retry solves (the CLI's and the daemon's common path).
  const ident::PatternDatabase db = ident::PatternDatabase::open(state + "/wide-10deg.stpdb");
  const auto loaded = adapters::read_image(file);
  image::ExtractOptions extract;
  extract.bit_depth = loaded.bit_depth;
  extract.max_stars = 300;
  const auto extracted = image::extract_stars(image::view_of(loaded.pixels), extract);
  std::vector<ident::Detection> detections;
  for (const auto& s : extracted.stars) {
    detections.push_back({s.x_px, s.y_px, s.flux_adu, s.snr, s.fwhm_px});
  }
  ident::IdentifyOptions identify;
  identify.fov_estimate_rad = deg_to_rad(10.0);
  const ident::PointSourceIdentification found = ident::identify_point_sources(
      db, detections, extracted.width_px, extracted.height_px, {}, identify);
  ASSERT_TRUE(found.identification.solved) << found.identification.reason;
  ASSERT_TRUE(found.compact_retry)
      << "the first attempt solved: the blobs do not own the median width (" << detections.size()
      << " detections, " << stars_on_detector << " stars)";

  const std::string sensor_id = "it-compact";
  {
    std::ofstream out(dir / "startrackd.yaml");
    out << "sensor_id: " << sensor_id << "\n"
        << "log_level: debug\n"
        << "state_dir: " << dir.string() << "\n"
        << "catalog: " << state << "/catalog.stcat\n"
        << "database: " << state << "/wide-10deg.stpdb\n"
        << "sensor_model:\n  type: physical\n  width_px: 1024\n  height_px: 1024\n"
        << "  fov_deg: 10.0\n"
        << "  params: {k1: -0.05, p1: 1.0e-5, rx_arcsec: 60.0, ry_arcsec: 30.0, rz_arcsec: "
           "-90.0}\n"
        << "pipeline: {workers: 1, queue_capacity: 4}\n"
        << "health: {period_s: 0.5}\n"
        << "source:\n  type: replay\n  replay:\n"
        << "    folder: " << (dir / "frames").string() << "\n"
        << "    frame_rate_hz: 2.0\n";
  }
  Subscriber subscriber(sensor_id);
  ChildProcess daemon(daemon_argv(dir / "startrackd.yaml"), loopback_env(), dir / "startrackd");
  const bool got = subscriber.wait_until([](const auto& r) { return !r.attitudes.empty(); }, 60s);
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(5s).value_or(-1), 0) << daemon.stderr_text();
  ASSERT_TRUE(got) << daemon.stderr_text();
  const dds::Attitude a = subscriber.snapshot().attitudes.front();
  ASSERT_EQ(a.status, startrack_ATTITUDE_VALID) << dds::to_string(a.reason) << "\n"
                                                << daemon.stderr_text();
  EXPECT_EQ(a.mode, startrack_MODE_LOST_IN_SPACE);
  const double ratio = worst_three_sigma_ratio(a, truth.base_from_icrs);
  EXPECT_LE(ratio, 4.0 / 3.0) << "cross-boresight error "
                              << cross_boresight_error_arcsec(a, truth.base_from_icrs)
                              << "\", sigma " << rad_to_arcsec(a.sigma_cross_boresight_rad) << "\"";
  std::printf("compact retry in the daemon: %u/%u stars, |error| / (3 sigma + 0.3\") %.2f\n",
              a.stars_matched, a.stars_extracted, ratio);
}

}  // namespace
}  // namespace startrack::testing
