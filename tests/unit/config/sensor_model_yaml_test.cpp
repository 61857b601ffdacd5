// adapters/config/sensor_model_yaml: the one alias rule for angles, the parameter groups each
// model declares (core/calib/sensor_models.hpp), and the principal point placed through them.
#include "adapters/config/sensor_model_yaml.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::config {
namespace {

using calib::ParamGroup;
using calib::SensorModelType;

calib::SensorModel model_of(const std::string& text) {
  MapReader r(parse_yaml_text(text, "m.yaml"), "sensor_model", Origin{"m.yaml", {}});
  return read_sensor_model(r);
}

std::string error_of(const std::string& text) {
  try {
    (void)model_of(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// Every model declares a group for each parameter and exactly one principal-point pair.
TEST(ParamGroups, EveryModelDeclaresThem) {
  for (const auto type :
       {SensorModelType::kAffine6, SensorModelType::kPoly14, SensorModelType::kPhysical}) {
    SCOPED_TRACE(calib::to_string(type));
    EXPECT_EQ(calib::param_groups(type).size(), static_cast<std::size_t>(calib::num_params(type)));
    EXPECT_EQ(calib::param_indices(type, ParamGroup::kPrincipalPoint).size(), 2u);
    EXPECT_EQ(calib::param_indices(type, ParamGroup::kFocal).size(), 2u);
  }
  const auto names = calib::param_names(SensorModelType::kPhysical);
  const auto pp = calib::param_indices(SensorModelType::kPhysical, ParamGroup::kPrincipalPoint);
  EXPECT_EQ(names[static_cast<std::size_t>(pp[0])], "cx_px");
  EXPECT_EQ(names[static_cast<std::size_t>(pp[1])], "cy_px");
  EXPECT_TRUE(calib::principal_point_in_pixels(SensorModelType::kPhysical));
  EXPECT_FALSE(calib::principal_point_in_pixels(SensorModelType::kAffine6));
  // Every rotation parameter is an angle in radians, so it has an arcsec alias.
  for (const auto type : {SensorModelType::kAffine6, SensorModelType::kPhysical}) {
    const auto all = calib::param_names(type);
    for (const int i : calib::param_indices(type, ParamGroup::kRotation)) {
      EXPECT_TRUE(arcsec_alias(all[static_cast<std::size_t>(i)]).has_value())
          << all[static_cast<std::size_t>(i)];
    }
  }
}

TEST(AliasRule, AnAngleIsGivenInRadiansOrInArcsecondsNeverBoth) {
  EXPECT_EQ(arcsec_alias("rz_rad"), "rz_arcsec");
  EXPECT_EQ(arcsec_alias("t1_rad"), "t1_arcsec");
  EXPECT_FALSE(arcsec_alias("k1").has_value());
  EXPECT_FALSE(arcsec_alias("_rad").has_value());
  const calib::SensorModel m = model_of(
      "{type: physical, width_px: 100, height_px: 80, focal_px: 500,"
      " params: {rx_rad: 0.0002, rz_arcsec: -90}}");
  EXPECT_EQ(m.params()[9], 0.0002);
  EXPECT_NEAR(m.params()[11], arcsec_to_rad(-90.0), 1e-18);
  const std::string both = error_of(
      "type: physical\nwidth_px: 100\nheight_px: 80\nfocal_px: 500\n"
      "params:\n  rz_rad: 0.001\n  rz_arcsec: 3\n");
  EXPECT_NE(both.find("sensor_model.params.rz_arcsec '3' (from m.yaml line 7)"), std::string::npos)
      << both;
  EXPECT_NE(both.find("twice"), std::string::npos) << both;
  const std::string unknown = error_of(
      "type: affine6\nwidth_px: 100\nheight_px: 80\nfocal_px: 500\nparams:\n  rz_arcsec: 3\n");
  EXPECT_NE(unknown.find("'rz_arcsec' (from m.yaml line 6)"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("affine6"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("t1_arcsec, t2_arcsec"), std::string::npos) << unknown;
}

// The boresight pixel goes where the model's principal-point group says, for every model.
TEST(PrincipalPoint, PlacedThroughTheModelsGroups) {
  for (const char* type : {"affine6", "poly14", "physical"}) {
    SCOPED_TRACE(type);
    const calib::SensorModel m = model_of(std::string("{type: ") + type +
                                          ", width_px: 640, height_px: 480, fov_deg: 10,"
                                          " cx_px: 300.5, cy_px: 250}");
    const auto centre = m.pixel_to_tangent({300.5, 250.0});
    ASSERT_TRUE(centre.has_value());
    EXPECT_NEAR(centre->mu, 0.0, 1e-12);
    EXPECT_NEAR(centre->nu, 0.0, 1e-12);
  }
  const std::string conflict = error_of(
      "{type: affine6, width_px: 64, height_px: 64, focal_px: 90, cy_px: 3,"
      " params: {f: 0.01}}");
  EXPECT_NE(conflict.find("sensor_model.cy_px '3'"), std::string::npos) << conflict;
  EXPECT_NE(conflict.find("params.f"), std::string::npos) << conflict;
}

}  // namespace
}  // namespace startrack::config
