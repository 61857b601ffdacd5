#include "adapters/sim_output/sensor_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::sim_output {
namespace {

const std::string kGood = R"(
name: test
detector:
  width_px: 1024
  height_px: 1024
  pixel_pitch_um: 5.5
  bit_depth: 16
  gain_e_per_adu: 0.5
  read_noise_e: 5.0
  full_well_e: 30000
  psf_sigma_px: 1.0
optics:
  fov_deg: 2.0
  zero_point_e_per_s: 1.5e7
  magnitude_limit: 10.5
true_model:
  type: physical
  k1: 0.5
  rz_arcsec: 200
)";

// The error message of parsing `text`, or "" when it parses.
std::string error_of(const std::string& text) {
  try {
    parse_sensor_description(text, "bad.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string replaced(const std::string& from, const std::string& to) {
  std::string text = kGood;
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(SensorFile, ReadsAGoodDescription) {
  const sim::SensorDescription s = parse_sensor_description(kGood, "good.yaml");
  EXPECT_EQ(s.name, "test");
  // fov 2 deg across 1024 px: f = 512 / tan(1 deg) px.
  EXPECT_NEAR(s.focal_length_px(), 512.0 / std::tan(deg_to_rad(1.0)), 1e-9);
  EXPECT_NEAR(s.plate_scale_arcsec_per_px(), 7.03, 0.01);
  ASSERT_EQ(s.true_model_params.size(), 12u);
  EXPECT_EQ(s.true_model_params[4], 0.5);                             // k1
  EXPECT_NEAR(s.true_model_params[11], arcsec_to_rad(200.0), 1e-18);  // rz, arcsec -> rad
  EXPECT_EQ(s.true_model_params[0], s.focal_length_px());             // fx nominal
}

// The alias rule of the daemon's sensor_model holds here too: an angle is given in radians by
// its own name or in arcseconds as <base>_arcsec.
TEST(SensorFile, AngleParametersTakeRadiansOrArcseconds) {
  const sim::SensorDescription s =
      parse_sensor_description(replaced("rz_arcsec: 200", "rz_rad: 0.001"), "good.yaml");
  EXPECT_EQ(s.true_model_params[11], 0.001);  // rz_rad as given
  const std::string both = error_of(replaced("rz_arcsec: 200", "rz_arcsec: 200\n  rz_rad: 0.001"));
  EXPECT_NE(both.find("true_model.rz_arcsec"), std::string::npos) << both;
  EXPECT_NE(both.find("twice"), std::string::npos) << both;
  EXPECT_NE(both.find("bad.yaml line 19"), std::string::npos) << both;
}

// Errors name the key path with the file and its line, and an integer out of range states
// the range.
TEST(SensorFile, ErrorsNameTheLineAndTheRange) {
  const std::string width = error_of(replaced("width_px: 1024", "width_px: 1e23"));
  EXPECT_NE(width.find("detector.width_px '1e23' (from bad.yaml line 4)"), std::string::npos)
      << width;
  EXPECT_NE(width.find("[1, 100000]"), std::string::npos) << width;
  const std::string unknown = error_of(replaced("psf_sigma_px: 1.0", "psf_sigma: 1.0"));
  EXPECT_NE(unknown.find("'detector.psf_sigma' (from bad.yaml line 11)"), std::string::npos)
      << unknown;
  EXPECT_NE(unknown.find("psf_sigma_px"), std::string::npos) << unknown;  // the known keys
}

// A head's mounting: three angles in degrees (core/attitude/mounting.hpp) or a rotation
// matrix, never both; a matrix that is not a rotation is refused naming key, file and line.
TEST(SensorFile, MountingByAnglesOrMatrix) {
  const sim::SensorDescription nominal = parse_sensor_description(kGood, "good.yaml");
  EXPECT_EQ(nominal.base_from_head, Eigen::Matrix3d::Identity());
  const sim::SensorDescription angled = parse_sensor_description(
      kGood +
          "mounting:\n  boresight_elevation_deg: 60\n  boresight_azimuth_deg: 135\n"
          "  rotation_deg: 37\n",
      "good.yaml");
  const Eigen::Vector3d b = -angled.base_from_head.col(2);  // the boresight in the base
  EXPECT_NEAR(b.z(), -std::sin(deg_to_rad(60.0)), 1e-15);
  EXPECT_NEAR(std::atan2(b.y(), b.x()), deg_to_rad(135.0), 1e-15);
  const sim::SensorDescription matrix = parse_sensor_description(
      kGood + "mounting:\n  base_from_head: [[0, -1, 0], [1, 0, 0], [0, 0, 1]]\n", "good.yaml");
  EXPECT_NEAR(matrix.base_from_head(1, 0), 1.0, 1e-15);
  const std::string both = error_of(
      kGood +
      "mounting:\n  rotation_deg: 3\n  base_from_head: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n");
  EXPECT_NE(both.find("mounting.base_from_head"), std::string::npos) << both;
  EXPECT_NE(both.find("either"), std::string::npos) << both;
  const std::string reflection =
      error_of(kGood + "mounting:\n  base_from_head: [[1, 0, 0], [0, 1, 0], [0, 0, -1]]\n");
  EXPECT_NE(reflection.find("mounting.base_from_head"), std::string::npos) << reflection;
  EXPECT_NE(reflection.find("bad.yaml line 21"), std::string::npos) << reflection;
  EXPECT_NE(reflection.find("reflection"), std::string::npos) << reflection;
  const std::string shape = error_of(kGood + "mounting:\n  base_from_head: [[1, 0], [0, 1]]\n");
  EXPECT_NE(shape.find("3x3"), std::string::npos) << shape;
  const std::string steep = error_of(kGood + "mounting:\n  boresight_elevation_deg: 95\n");
  EXPECT_NE(steep.find("mounting.boresight_elevation_deg '95'"), std::string::npos) << steep;
}

// Every example sensor of config/sensors parses and validates.
TEST(SensorFile, ExampleSensorsLoad) {
  for (const char* name : {"seed-2deg", "wide-10deg", "wide-20deg"}) {
    const auto path = std::string(STARTRACK_SOURCE_DIR) + "/config/sensors/" + name + ".yaml";
    const sim::SensorDescription s = load_sensor_description(path);
    EXPECT_EQ(s.name, name);
  }
  // The seed sensor is the seed's: ~7"/px.
  const auto seed =
      load_sensor_description(std::string(STARTRACK_SOURCE_DIR) + "/config/sensors/seed-2deg.yaml");
  EXPECT_NEAR(seed.plate_scale_arcsec_per_px(), 7.03, 0.01);
}

// Negative, missing, non-numeric and unknown values are rejected with the key and file named.
TEST(SensorFile, RejectsBadDescriptionsNamingKeyAndFile) {
  struct Case {
    std::string text;
    std::string must_mention;
  };
  const std::vector<Case> cases = {
      {replaced("read_noise_e: 5.0", "read_noise_e: -5.0"), "read_noise_e"},
      {replaced("  read_noise_e: 5.0\n", ""), "read_noise_e"},
      {replaced("pixel_pitch_um: 5.5", "pixel_pitch_um: -1"), "pixel_pitch_um"},
      {replaced("width_px: 1024", "width_px: 0"), "width_px"},
      {replaced("width_px: 1024", "width_px: 10.5"), "width_px"},
      {replaced("gain_e_per_adu: 0.5", "gain_e_per_adu: fast"), "gain_e_per_adu"},
      {replaced("zero_point_e_per_s: 1.5e7", "zero_point_e_per_s: -3"), "zero_point_e_per_s"},
      {replaced("  magnitude_limit: 10.5\n", ""), "magnitude_limit"},
      {replaced("fov_deg: 2.0", "fov_deg: -2.0"), "fov_deg"},
      {replaced("  fov_deg: 2.0\n", ""), "focal_length_mm"},
      {replaced("fov_deg: 2.0", "fov_deg: 2.0\n  focal_length_mm: 100"), "fov_deg"},
      {replaced("psf_sigma_px: 1.0", "psf_sigma_px: 0"), "psf_sigma_px"},
      {replaced("psf_sigma_px: 1.0", "psf_sigma: 1.0"), "psf_sigma"},
      {replaced("type: physical", "type: fisheye"), "fisheye"},
      {replaced("k1: 0.5", "k9: 0.5"), "k9"},
      // The one alias rule (adapters/config/sensor_model_yaml.hpp): rz_rad and rz_arcsec are
      // the same parameter, so giving both is refused, naming both.
      {replaced("rz_arcsec: 200", "rz_arcsec: 200\n  rz_rad: 0.001"), "rz_rad"},
      {replaced("bit_depth: 16", "bit_depth: 10"), "bit_depth"},
      {"detector: [1, 2", "YAML"},
      {"", "detector"},
  };
  for (const Case& c : cases) {
    const std::string message = error_of(c.text);
    EXPECT_NE(message.find(c.must_mention), std::string::npos)
        << "message \"" << message << "\" does not name " << c.must_mention;
    EXPECT_NE(message.find("bad.yaml"), std::string::npos) << message;
  }
  EXPECT_THROW(load_sensor_description("/nonexistent/sensor.yaml"), InputError);
}

}  // namespace
}  // namespace startrack::sim_output
