// startrackd on real sky: the replay source on the 8 ESA tetra3 TIFFs of ../shared/data/real-sky
// (one FLIR camera, 1024 x 768, its field of view in the configuration, no calibration), the
// 10 deg pattern database, Cyclone DDS on loopback. Every frame must come out as one VALID
// Attitude whose boresight lies within 60" of astrometry.net's centre (peers.jsonl; 60" is the
// README's tolerance that tells a right identification from a wrong one): the daemon solves
// through the same FrameSolver as `startrack solve` (accuracy_ident_realsky asserts the CLI's
// side). Skips with a message when the images are absent.
#include <signal.h>

#include <algorithm>
#include <set>

#include "core/astro/places.hpp"
#include "core/astro/posix_time.hpp"
#include "core/astro/time_scales.hpp"
#include "core/attitude/apparent_directions.hpp"
#include "tests/integration/daemon/daemon_test_support.hpp"

namespace startrack::testing {
namespace {

using namespace std::chrono_literals;

// astrometry.net's centre (catalog frame, J2000 astrometric) of each esa_tetra3 image.
std::map<std::string, astro::RaDec> astrometry_net_centres(const std::filesystem::path& data) {
  std::map<std::string, astro::RaDec> centres;
  std::ifstream in(data / "peers.jsonl");
  std::string line;
  while (std::getline(in, line)) {
    const auto j = nlohmann::json::parse(line);
    const std::string file = j.at("file");
    if (file.rfind("esa_tetra3/", 0) != 0) continue;
    const auto& a = j.at("astrometry_net");
    if (!a.at("solved").get<bool>()) continue;
    centres[std::filesystem::path(file).filename().string()] = {
        deg_to_rad(a.at("ra_deg").get<double>()), deg_to_rad(a.at("dec_deg").get<double>())};
  }
  return centres;
}

TEST(DaemonRealSky, ReplayOfTheTetra3FramesGivesEightValidAttitudesOnAstrometryNet) {
  const std::filesystem::path data =
      std::filesystem::path(STARTRACK_SOURCE_DIR) / ".." / "shared" / "data" / "real-sky";
  if (!std::filesystem::exists(data / "peers.jsonl")) {
    GTEST_SKIP() << "no real-sky data at " << data;
  }
  const auto centres = astrometry_net_centres(data);
  ASSERT_EQ(centres.size(), 8u) << "esa_tetra3 entries solved by astrometry.net in peers.jsonl";

  const auto dir = scratch_dir("realsky");
  const std::string state = STARTRACK_STATE_DIR;
  const std::string sensor_id = "it-realsky";
  // The frames carry no time: the replay gives frame k the time start_time + k / rate, and the
  // daemon's boresight is then the true (apparent) one at that time; it is turned back into
  // the catalog frame astrometry.net fits before the comparison.
  {
    std::ofstream out(dir / "startrackd.yaml");
    out << "sensor_id: " << sensor_id << "\n"
        << "log_level: debug\n"
        << "state_dir: " << dir.string() << "\n"
        << "catalog: " << state << "/catalog.stcat\n"
        << "database: " << state
        << "/wide-10deg.stpdb\n"
        // The FLIR Blackfly S with its 35 mm lens: 1024 x 768 px, 11.42 deg across the width
        // (what cedar-solve and tetra3 report in peers.jsonl); no calibration.
        << "sensor_model: {type: physical, width_px: 1024, height_px: 768, fov_deg: 11.42, "
           "params: {}}\n"
        // Its centroid noise per axis. The camera's gain is unknown, so the extractor's own
        // estimate leaves out the stars' photon noise and sits at its 0.05 px floor, while the
        // residuals of these 8 frames are 4-9" RMS at 40"/px (0.07-0.16 px per axis): with the
        // floor every frame would be DEGRADED for noise the model cannot remove.
        << "solver: {centroid_sigma_px: 0.1}\n"
        << "pipeline: {workers: 2, queue_capacity: 8}\n"
        << "health: {period_s: 0.5}\n"
        << "source:\n  type: replay\n  replay:\n"
        << "    folder: " << (data / "esa_tetra3").string() << "\n"
        << "    pattern: '*.tiff'\n"
        << "    start_time: 2019-07-29T20:47:26Z\n"
        << "    frame_rate_hz: 2.0\n";
  }
  Subscriber subscriber(sensor_id);
  ChildProcess daemon(daemon_argv(dir / "startrackd.yaml"), loopback_env(), dir / "startrackd");
  const bool all =
      subscriber.wait_until([](const auto& r) { return r.attitudes.size() >= 8; }, 60s);
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(5s).value_or(-1), 0) << daemon.stderr_text();
  const auto received = subscriber.snapshot();
  ASSERT_TRUE(all) << received.attitudes.size() << " attitudes received\n" << daemon.stderr_text();
  ASSERT_EQ(received.attitudes.size(), 8u);

  // The replay reads the folder in file-name order: frame k is the k-th name.
  std::vector<std::string> names;
  for (const auto& [name, centre] : centres) names.push_back(name);
  std::sort(names.begin(), names.end());
  std::set<std::uint64_t> sequences;
  for (const dds::Attitude& a : received.attitudes) {
    ASSERT_LT(a.sequence, names.size());
    sequences.insert(a.sequence);
    const std::string& name = names[a.sequence];
    EXPECT_EQ(a.status, startrack_ATTITUDE_VALID) << name << ": " << dds::to_string(a.reason);
    if (a.status != startrack_ATTITUDE_VALID) continue;
    const astro::TimeScales t = astro::time_scales_from_utc(
        astro::utc_from_posix_ns(a.frame_time.utc_posix_ns), 0.0, "test");
    const attitude::ApparentDirections apparent(t);
    const Eigen::Vector3d got =
        apparent.astrometric_of(astro::unit_vector({a.boresight_ra_rad, a.boresight_dec_rad}));
    const Eigen::Vector3d want = astro::unit_vector(centres.at(name));
    const double off_arcsec = rad_to_arcsec(std::atan2(want.cross(got).norm(), want.dot(got)));
    EXPECT_LT(off_arcsec, 60.0) << name;
    EXPECT_LE(a.false_match_probability, 1e-9) << name;
    std::printf("%s: %.1f\" from astrometry.net, %u/%u stars, rms %.1f\"\n", name.c_str(),
                off_arcsec, a.stars_matched, a.stars_extracted, rad_to_arcsec(a.residual_rms_rad));
  }
  EXPECT_EQ(sequences.size(), 8u) << "each frame published once";
}

}  // namespace
}  // namespace startrack::testing
