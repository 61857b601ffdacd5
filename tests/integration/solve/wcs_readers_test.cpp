// The WCS headers of `startrack solve --wcs-dir` (adapters/fits/wcs_file over
// core/solve/sip_wcs) as the tools users trust read them: astropy (Debian python3-astropy)
// and astrometry.net's wcsinfo. A strongly distorted lens (TAN-SIP) and a pinhole (TAN).
// Bounds: astropy reproduces our own evaluation of the header within 0.05" (the header
// carries the fit faithfully: 14-17 significant digits), and the sensor model within the
// fit's 0.01 px target; wcsinfo's centre is CRVAL within 1"; wcs-xy2rd at the corners is the
// model within 0.01 px.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "adapters/fits/wcs_file.hpp"
#include "core/calib/sensor_model.hpp"
#include "core/common/units.hpp"
#include "core/solve/sip_wcs.hpp"
#include "tests/integration/support/child_process.hpp"

namespace startrack {
namespace {

using namespace std::chrono_literals;
using testing::ChildProcess;
namespace fs = std::filesystem;

Eigen::Vector3d unit_of(double ra_deg, double dec_deg) {
  const double a = deg_to_rad(ra_deg), d = deg_to_rad(dec_deg);
  return {std::cos(d) * std::cos(a), std::cos(d) * std::sin(a), std::sin(d)};
}

double angle_rad(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

void radec_of(const Eigen::Vector3d& d, double& ra_deg, double& dec_deg) {
  ra_deg = rad_to_deg(std::atan2(d.y(), d.x()));
  if (ra_deg < 0.0) ra_deg += 360.0;
  dec_deg = rad_to_deg(std::asin(std::clamp(d.z(), -1.0, 1.0)));
}

bool astropy_available() {
  return std::system("/usr/bin/python3 -c 'import astropy.wcs' >/dev/null 2>&1") == 0;
}

class WcsReaders : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("startrack-wcs-readers-" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // pixel -> sky of the model under test, and the local pixel scale there.
  using Sky = std::function<Eigen::Vector3d(double, double)>;

  void check(const std::string& name, const solve::TanSipWcs& wcs, const Sky& sky, int width,
             int height, bool expect_sip) {
    const fs::path header = dir_ / (name + ".wcs");
    adapters::write_wcs_file(header, wcs, {name + ".fits", name});
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> ux(-0.5, width - 0.5), uy(-0.5, height - 0.5);
    std::vector<Eigen::Vector2d> pixels;
    for (int i = 0; i < 600; ++i) pixels.emplace_back(ux(rng), uy(rng));
    pixels.emplace_back(-0.5, -0.5);  // the corners
    pixels.emplace_back(width - 0.5, height - 0.5);
    {
      std::ofstream table(dir_ / (name + ".txt"));
      table.precision(17);
      for (const auto& p : pixels) {
        double ra, dec;
        radec_of(sky(p.x(), p.y()), ra, dec);
        table << p.x() << ' ' << p.y() << ' ' << ra << ' ' << dec << '\n';
      }
    }

    // astrometry.net: wcsinfo's centre ((W + 1) / 2, (H + 1) / 2 in FITS pixels) = CRVAL.
    ChildProcess info({"/usr/bin/wcsinfo", header.string()}, {}, dir_ / (name + "-wcsinfo"));
    ASSERT_EQ(info.wait(30s).value_or(-1), 0) << info.stderr_text();
    double ra_c = NAN, dec_c = NAN;
    std::istringstream in(info.stdout_text());
    for (std::string key, value; in >> key >> value;) {
      if (key == "ra_center") ra_c = std::stod(value);
      if (key == "dec_center") dec_c = std::stod(value);
    }
    const Eigen::Vector3d centre = sky(0.5 * (width - 1), 0.5 * (height - 1));
    EXPECT_LT(rad_to_arcsec(angle_rad(unit_of(ra_c, dec_c), centre)), 1.0) << info.stdout_text();

    // astrometry.net's wcs-xy2rd (FITS 1-based pixels) at the corners, where the distortion
    // is largest: the model within 0.01 px; with -t (TAN only, SIP ignored) the distorted
    // lens is pixels away, so the SIP terms are what it read.
    double xy2rd_px = 0.0, tan_only_px = 0.0;
    for (const auto& [x, y] : std::vector<std::pair<double, double>>{{-0.5, -0.5},
                                                                     {width - 0.5, -0.5},
                                                                     {-0.5, height - 0.5},
                                                                     {width - 0.5, height - 0.5}}) {
      const Eigen::Vector3d model = sky(x, y);
      const double px_rad = angle_rad(model, sky(x + 1.0, y));
      for (const bool tan_only : {false, true}) {
        std::vector<std::string> argv{"/usr/bin/wcs-xy2rd",    "-w", header.string(),        "-x",
                                      std::to_string(x + 1.0), "-y", std::to_string(y + 1.0)};
        if (tan_only) argv.push_back("-t");
        ChildProcess xy2rd(argv, {}, dir_ / (name + "-xy2rd"));
        ASSERT_EQ(xy2rd.wait(30s).value_or(-1), 0) << xy2rd.stderr_text();
        const std::string out = xy2rd.stdout_text();
        double ra = NAN, dec = NAN;
        const auto at = out.find("RA,Dec (");
        ASSERT_NE(at, std::string::npos) << out;
        ASSERT_EQ(std::sscanf(out.c_str() + at, "RA,Dec (%lf, %lf)", &ra, &dec), 2) << out;
        const double e = angle_rad(unit_of(ra, dec), model) / px_rad;
        (tan_only ? tan_only_px : xy2rd_px) = std::max(tan_only ? tan_only_px : xy2rd_px, e);
      }
    }
    EXPECT_LE(xy2rd_px, 0.01) << name;
    if (expect_sip) {
      EXPECT_GT(tan_only_px, 1.0) << name;
    }
    std::printf("%s: wcs-xy2rd at the corners vs the model %.2e px (TAN only: %.2f px)\n",
                name.c_str(), xy2rd_px, tan_only_px);

    if (!astropy_available()) {
      GTEST_SKIP() << "python3-astropy is not installed (apt-get install python3-astropy): "
                      "the astropy half of this test did not run";
    }
    ChildProcess py(
        {"/usr/bin/python3",
         std::string(STARTRACK_SOURCE_DIR) + "/tests/integration/solve/check_wcs_astropy.py",
         header.string(), (dir_ / (name + ".txt")).string()},
        {}, dir_ / (name + "-astropy"));
    ASSERT_EQ(py.wait(60s).value_or(-1), 0) << py.stderr_text();
    const nlohmann::json j = nlohmann::json::parse(py.stdout_text());
    EXPECT_EQ(j["sip"].get<bool>(), expect_sip);
    double vs_ours_arcsec = 0.0, vs_model_px = 0.0, back_px = 0.0;
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      const double x = pixels[i].x(), y = pixels[i].y();
      const Eigen::Vector3d astropy = unit_of(j["ra_deg"][i], j["dec_deg"][i]);
      const Eigen::Vector3d model = sky(x, y);
      const double px_rad = angle_rad(model, sky(x + 1.0, y));
      vs_ours_arcsec =
          std::max(vs_ours_arcsec, rad_to_arcsec(angle_rad(astropy, wcs.pixel_to_direction(x, y))));
      vs_model_px = std::max(vs_model_px, angle_rad(astropy, model) / px_rad);
      back_px = std::max(
          back_px, std::hypot(j["x_px"][i].get<double>() - x, j["y_px"][i].get<double>() - y));
    }
    EXPECT_LT(vs_ours_arcsec, 0.05) << name;
    EXPECT_LE(vs_model_px, 0.01) << name;
    EXPECT_LE(back_px, 0.01) << name;
    std::printf(
        "%s (%s): astropy vs our header evaluation %.2e\", vs the model %.2e px, "
        "all_world2pix %.2e px; wcsinfo centre ok\n",
        name.c_str(), j["ctype"][0].get<std::string>().c_str(), vs_ours_arcsec, vs_model_px,
        back_px);
  }

  fs::path dir_;
};

Eigen::Matrix3d some_attitude() {
  return (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(2.1, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(-1.3, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

TEST_F(WcsReaders, DistortedLensAsTanSip) {
  // 20 deg, 2048 x 1536, k1 = -0.15 (9 px at the corners), k2, decentring, tilt.
  const calib::NominalGeometry g{2048, 1536, 1024.0 / std::tan(deg_to_rad(10.0))};
  const double f = g.focal_length_px;
  const calib::SensorModel model(calib::SensorModelType::kPhysical, g,
                                 {f * 1.003, f * 1.0035, 1031.7, 760.2, -0.15, 0.06, 0.0, 2e-4,
                                  -1e-4, deg_to_rad(0.05), deg_to_rad(-0.03), deg_to_rad(0.7)},
                                 "test lens");
  const Eigen::Matrix3d r = some_attitude();
  const solve::TanSipWcs wcs = solve::fit_tan_sip(model, r);
  ASSERT_TRUE(wcs.is_sip());
  check(
      "distorted", wcs,
      [&](double x, double y) {
        return Eigen::Vector3d(r.transpose() * *model.pixel_to_base_direction({x, y}));
      },
      g.width_px, g.height_px, true);
}

TEST_F(WcsReaders, PinholeAsTan) {
  const ident::PinholeCamera camera = ident::PinholeCamera::centred(1024, 1024, 5852.0);
  const Eigen::Matrix3d r = some_attitude();
  const solve::TanSipWcs wcs = solve::fit_tan_sip(camera, r);
  ASSERT_FALSE(wcs.is_sip());
  check(
      "pinhole", wcs,
      [&](double x, double y) { return Eigen::Vector3d(r.transpose() * camera.direction(x, y)); },
      1024, 1024, false);
}

TEST_F(WcsReaders, SipFittedToMatchedStars) {
  // An uncalibrated solve's WCS: TAN-SIP fitted to noisy matched stars of a distorted lens
  // (fit_sip_to_stars). astropy's pixel -> sky of the matched stars must be ours within 1 % of
  // the fit's RMS (the header carries the fit, not just roughly), so its RMS against the
  // catalog is the RMS solve reports within 1 %; all_world2pix of the catalog places is our
  // AP/BP inverse within its 0.05 px bound.
  const calib::NominalGeometry g{2048, 1536, 1024.0 / std::tan(deg_to_rad(10.0))};
  const calib::SensorModel lens(calib::SensorModelType::kPhysical, g,
                                {g.focal_length_px, g.focal_length_px, 1023.5, 767.5, -0.15, 0.06,
                                 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
                                "test lens");
  const Eigen::Matrix3d r = some_attitude();
  const auto sky = [&](double x, double y) {
    return Eigen::Vector3d(r.transpose() * *lens.pixel_to_base_direction({x, y}));
  };
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> ux(0.0, g.width_px - 1.0), uy(0.0, g.height_px - 1.0);
  std::normal_distribution<double> noise(0.0, 0.15);
  std::vector<solve::SkyStar> stars;
  for (int i = 0; i < 120; ++i) {
    const double x = ux(rng), y = uy(rng);
    stars.push_back({x + noise(rng), y + noise(rng), sky(x, y)});
  }
  const solve::TanSipWcs tan =
      solve::fit_tan_sip(calib::SensorModel::nominal(calib::SensorModelType::kPhysical, g), r);
  const solve::StarSipFit fit = solve::fit_sip_to_stars(tan, stars);
  ASSERT_TRUE(fit.sip) << fit.reason;
  const fs::path header = dir_ / "stars.wcs";
  adapters::write_wcs_file(header, fit.wcs, {"stars.fits", "pinhole + SIP fitted to stars"});
  {
    std::ofstream table(dir_ / "stars.txt");
    table.precision(17);
    for (const auto& s : stars) {
      double ra, dec;
      radec_of(s.icrs_unit, ra, dec);
      table << s.x_px << ' ' << s.y_px << ' ' << ra << ' ' << dec << '\n';
    }
  }
  if (!astropy_available()) {
    GTEST_SKIP() << "python3-astropy is not installed (apt-get install python3-astropy)";
  }
  ChildProcess py(
      {"/usr/bin/python3",
       std::string(STARTRACK_SOURCE_DIR) + "/tests/integration/solve/check_wcs_astropy.py",
       header.string(), (dir_ / "stars.txt").string()},
      {}, dir_ / "stars-astropy");
  ASSERT_EQ(py.wait(60s).value_or(-1), 0) << py.stderr_text();
  const nlohmann::json j = nlohmann::json::parse(py.stdout_text());
  EXPECT_TRUE(j["sip"].get<bool>());
  EXPECT_EQ(j["ctype"][0].get<std::string>(), "RA---TAN-SIP");
  double vs_ours_arcsec = 0.0, sum2 = 0.0, back_px = 0.0;
  for (std::size_t i = 0; i < stars.size(); ++i) {
    const Eigen::Vector3d astropy = unit_of(j["ra_deg"][i], j["dec_deg"][i]);
    vs_ours_arcsec = std::max(
        vs_ours_arcsec, rad_to_arcsec(angle_rad(
                            astropy, fit.wcs.pixel_to_direction(stars[i].x_px, stars[i].y_px))));
    sum2 += std::pow(rad_to_arcsec(angle_rad(astropy, stars[i].icrs_unit)), 2);
    const auto ours = fit.wcs.direction_to_pixel(stars[i].icrs_unit);
    ASSERT_TRUE(ours.has_value());
    back_px = std::max(back_px, std::hypot(j["x_px"][i].get<double>() - ours->x(),
                                           j["y_px"][i].get<double>() - ours->y()));
  }
  const double astropy_rms = std::sqrt(sum2 / static_cast<double>(stars.size()));
  EXPECT_LT(vs_ours_arcsec, 0.01 * fit.rms_arcsec);
  EXPECT_NEAR(astropy_rms, fit.rms_arcsec, 0.01 * fit.rms_arcsec);
  EXPECT_LE(back_px, 0.05);
  std::printf(
      "stars: %s; astropy vs ours %.2e\" (fit rms %.2f\"), astropy rms vs catalog %.3f\", "
      "all_world2pix vs our AP/BP %.2e px\n",
      fit.reason.c_str(), vs_ours_arcsec, fit.rms_arcsec, astropy_rms, back_px);
}

}  // namespace
}  // namespace startrack
