// JSON at the CLI edge: units converted, names carry them, NaN becomes null.
#include "adapters/dds/json.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "adapters/dds/enum_names.hpp"
#include "core/common/input_error.hpp"
#include "tests/unit/dds/samples.hpp"

namespace startrack::dds {
namespace {

TEST(DdsJson, AttitudeAnglesInDegreesAndArcsec) {
  Attitude a = test::make_attitude("S1", 7);
  a.boresight_ra_rad = std::numbers::pi / 2;                          // 90 deg
  a.boresight_dec_rad = -std::numbers::pi / 6;                        // -30 deg
  a.sigma_cross_boresight_rad = std::numbers::pi / (180.0 * 3600.0);  // 1 arcsec
  const nlohmann::json j = attitude_to_json(a);
  EXPECT_DOUBLE_EQ(j.at("ra_deg").get<double>(), 90.0);
  EXPECT_DOUBLE_EQ(j.at("dec_deg").get<double>(), -30.0);
  EXPECT_DOUBLE_EQ(j.at("sigma_cross_boresight_arcsec").get<double>(), 1.0);
  EXPECT_EQ(j.at("sequence").get<std::uint64_t>(), 7U);
  EXPECT_EQ(j.at("status"), "degraded");
  EXPECT_EQ(j.at("mode"), "tracking");
  EXPECT_EQ(j.at("time_source"), "ptp");
  EXPECT_EQ(j.at("q_base_from_icrs").size(), 4U);
  EXPECT_EQ(j.at("q_base_from_icrs")[0].get<double>(), 0.5);  // scalar first, unchanged
  EXPECT_EQ(j.at("covariance_rad2").size(), 9U);
  EXPECT_DOUBLE_EQ(j.at("latency_s").get<double>(), 0.012345678);
  EXPECT_EQ(j.at("frame_time").at("tai_ns").get<std::int64_t>() -
                j.at("frame_time").at("utc_posix_ns").get<std::int64_t>(),
            37'000'000'000LL);
  EXPECT_TRUE(j.contains("yaw_deg"));
}

TEST(DdsJson, LocalLevelOnlyWhenValid) {
  Attitude a = test::make_attitude("S1", 1);
  a.local_level_valid = false;
  const nlohmann::json j = attitude_to_json(a);
  EXPECT_FALSE(j.contains("yaw_deg"));
  EXPECT_FALSE(j.at("local_level_valid").get<bool>());
}

TEST(DdsJson, UnknownValuesAreNull) {
  SensorHealth h = test::make_health("S1");
  h.exposure_s = std::numeric_limits<double>::quiet_NaN();
  const nlohmann::json j = health_to_json(h);
  EXPECT_TRUE(j.at("exposure_s").is_null());
  EXPECT_EQ(j.at("camera_state"), "reconnecting");
  EXPECT_EQ(j.at("dropped_timeout").get<std::uint64_t>(), 3U);
}

TEST(DdsJson, StatusInArcsec) {
  CalibrationStatus s = test::make_status("S1", "r1", startrack_CALIBRATION_APPLIED);
  s.rms_out_of_sample_rad = 2.0 * std::numbers::pi / (180.0 * 3600.0);
  const nlohmann::json j = status_to_json(s);
  EXPECT_EQ(j.at("state"), "applied");
  EXPECT_DOUBLE_EQ(j.at("rms_out_of_sample_arcsec").get<double>(), 2.0);
}

TEST(DdsEnumNames, NamesAndParsing) {
  EXPECT_EQ(to_string(startrack_CALIBRATION_DRY_RUN_DONE), "dry_run_done");
  EXPECT_TRUE(is_final(startrack_CALIBRATION_REJECTED));
  EXPECT_FALSE(is_final(startrack_CALIBRATION_VALIDATING));
  EXPECT_EQ(calibration_mode_from_string("leading", "--mode"), startrack_CALIBRATION_LEADING);
  EXPECT_THROW(calibration_mode_from_string("sideways", "--mode"), InputError);
}

}  // namespace
}  // namespace startrack::dds
