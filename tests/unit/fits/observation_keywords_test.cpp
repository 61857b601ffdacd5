// Unit tests of the FITS observation keywords (adapters/fits/observation_keywords.hpp), the
// time, site and weather `startrack calibrate` takes from image headers.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "adapters/fits/observation_keywords.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::adapters {
namespace {

LoadedImage header(std::vector<std::pair<std::string, std::string>> cards) {
  LoadedImage image;
  image.format = "fits";
  for (auto& [name, value] : cards) image.header.push_back({name, value, ""});
  return image;
}

double seconds(astro::TwoPartJd a, astro::TwoPartJd b) {
  return ((a.jd1 - b.jd1) + (a.jd2 - b.jd2)) * kSecondsPerDay;
}

// The InputError message of `f`, or "" when it does not throw one.
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ObservationKeywords, WhatTheSimulatorWrites) {
  const auto k = read_observation_keywords(header({{"EXPTIME", "0.1"},
                                                   {"TIMESYS", "UTC"},
                                                   {"DATE-OBS", "2026-12-13T09:59:59.950"},
                                                   {"DATE-AVG", "2026-12-13T10:00:00.000"},
                                                   {"DUT1", "-0.1"},
                                                   {"OBSGEO-B", "38.522222"},
                                                   {"OBSGEO-L", "121.394444"},
                                                   {"OBSGEO-H", "50"},
                                                   {"PRESSURE", "1013.25"},
                                                   {"TEMPERAT", "10"},
                                                   {"RELHUM", "0.5"},
                                                   {"WAVELENG", "0.55"}}),
                                           "sim.fits");
  ASSERT_TRUE(k.utc_mid);
  EXPECT_EQ(k.time_source, "DATE-AVG");
  EXPECT_NEAR(seconds(*k.utc_mid, astro::parse_utc_iso8601("2026-12-13T10:00:00Z", "t")), 0.0,
              1e-6);
  EXPECT_EQ(k.site_source, "OBSGEO-B/-L/-H");
  ASSERT_TRUE(k.site);
  EXPECT_NEAR(rad_to_deg(k.site->latitude_rad), 38.522222, 1e-12);
  EXPECT_NEAR(rad_to_deg(k.site->longitude_rad), 121.394444, 1e-12);
  EXPECT_DOUBLE_EQ(k.site->height_m, 50.0);
  EXPECT_DOUBLE_EQ(*k.dut1_s, -0.1);
  EXPECT_DOUBLE_EQ(*k.pressure_hpa, 1013.25);
  EXPECT_DOUBLE_EQ(*k.relative_humidity, 0.5);
}

// The base's attitude a ship's camera records (and the simulator writes): degrees, all
// three or none; a pitch beyond 90 deg named.
TEST(ObservationKeywords, BaseAttitudeKeywords) {
  const ObservationKeywords k = read_observation_keywords(
      header({{"BASEYAW", "123.5"}, {"BASEPIT", "-2.5"}, {"BASEROL", "7.25"}}), "x.fits");
  ASSERT_TRUE(k.base_angles);
  EXPECT_NEAR(k.base_angles->yaw_rad, deg_to_rad(123.5), 1e-15);
  EXPECT_NEAR(k.base_angles->pitch_rad, deg_to_rad(-2.5), 1e-15);
  EXPECT_NEAR(k.base_angles->roll_rad, deg_to_rad(7.25), 1e-15);
  EXPECT_FALSE(read_observation_keywords(header({}), "x.fits").base_angles);
  const std::string partial = error_of([] {
    read_observation_keywords(header({{"BASEYAW", "1"}, {"BASEROL", "2"}}), "x.fits");
  });
  EXPECT_NE(partial.find("x.fits"), std::string::npos) << partial;
  EXPECT_NE(partial.find("only 2 of the three"), std::string::npos) << partial;
  const std::string pitch = error_of([] {
    read_observation_keywords(header({{"BASEYAW", "1"}, {"BASEPIT", "95"}, {"BASEROL", "2"}}),
                              "x.fits");
  });
  EXPECT_NE(pitch.find("BASEPIT"), std::string::npos) << pitch;
}

TEST(ObservationKeywords, DateObsIsTheStartOfTheExposure) {
  const auto k = read_observation_keywords(
      header({{"DATE-OBS", "2026-12-13T10:00:00"}, {"EXPTIME", "30"}}), "a.fits");
  ASSERT_TRUE(k.utc_mid);
  EXPECT_NEAR(seconds(*k.utc_mid, astro::parse_utc_iso8601("2026-12-13T10:00:15Z", "t")), 0.0,
              1e-6);
  EXPECT_EQ(k.time_source, "DATE-OBS + EXPTIME/2");
  // DATE-AVG that disagrees with DATE-OBS + EXPTIME/2 by more than 1 s: both named.
  const std::string e = error_of([] {
    read_observation_keywords(header({{"DATE-OBS", "2026-12-13T10:00:00"},
                                      {"EXPTIME", "30"},
                                      {"DATE-AVG", "2026-12-13T10:00:00"}}),
                              "b.fits");
  });
  EXPECT_NE(e.find("b.fits"), std::string::npos) << e;
  EXPECT_NE(e.find("DATE-AVG"), std::string::npos) << e;
  EXPECT_NE(e.find("DATE-OBS"), std::string::npos) << e;
}

TEST(ObservationKeywords, MalformedValuesNameFileKeywordAndValue) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"DATE-OBS", "13/12/26"},  {"DATE-OBS", "2026-13-45T25:00:00"},
      {"DATE-AVG", "yesterday"}, {"EXPTIME", "0.1s"},
      {"EXPTIME", "-1"},         {"PRESSURE", "high"},
      {"PRESSURE", "5000"},      {"TEMPERAT", "nan"},
      {"RELHUM", "50"},          {"HUMIDITY", "150"},
      {"DUT1", "1.5"},           {"OBSGEO-H", ""},
      {"SITELAT", "38 61 00"},   {"TIMESYS", "TAI"},
      {"WAVELENG", "550"}};
  for (const auto& [key, value] : bad) {
    auto cards = std::vector<std::pair<std::string, std::string>>{{key, value}};
    if (key == "SITELAT") cards.push_back({"SITELONG", "121"});
    if (key == "OBSGEO-H") {
      cards.push_back({"OBSGEO-B", "38"});
      cards.push_back({"OBSGEO-L", "121"});
    }
    const std::string e = error_of([&] { read_observation_keywords(header(cards), "x.fits"); });
    EXPECT_NE(e.find("x.fits"), std::string::npos) << key << " = " << value << ": " << e;
    EXPECT_NE(e.find(key), std::string::npos) << key << " = " << value << ": " << e;
    EXPECT_NE(e.find("'" + value + "'"), std::string::npos) << key << " = " << value << ": " << e;
  }
}

TEST(ObservationKeywords, SexagesimalSiteAndPercentHumidity) {
  const auto k = read_observation_keywords(header({{"SITELAT", "+38 31 20"},
                                                   {"SITELONG", "121:23:40"},
                                                   {"SITEELEV", "50"},
                                                   {"HUMIDITY", "60"}}),
                                           "c.fits");
  ASSERT_TRUE(k.site);
  EXPECT_EQ(k.site_source, "SITELAT/SITELONG/SITEELEV");
  EXPECT_NEAR(rad_to_deg(k.site->latitude_rad), 38.0 + 31.0 / 60 + 20.0 / 3600, 1e-12);
  EXPECT_NEAR(rad_to_deg(k.site->longitude_rad), 121.0 + 23.0 / 60 + 40.0 / 3600, 1e-12);
  EXPECT_NEAR(*k.relative_humidity, 0.6, 1e-15);
  const auto south = read_observation_keywords(
      header({{"SITELAT", "-33 52 00"}, {"SITELONG", "151.2"}}), "d.fits");
  EXPECT_NEAR(rad_to_deg(south.site->latitude_rad), -(33.0 + 52.0 / 60), 1e-12);
}

TEST(ObservationKeywords, ConflictingSitesAreNamed) {
  const std::string e = error_of([] {
    read_observation_keywords(header({{"OBSGEO-B", "38.522222"},
                                      {"OBSGEO-L", "121.394444"},
                                      {"SITELAT", "38.6"},
                                      {"SITELONG", "121.394444"}}),
                              "e.fits");
  });
  EXPECT_NE(e.find("e.fits"), std::string::npos) << e;
  EXPECT_NE(e.find("OBSGEO"), std::string::npos) << e;
  EXPECT_NE(e.find("SITELAT"), std::string::npos) << e;
  // Agreeing within 2" (sexagesimal rounding): fine, OBSGEO wins.
  const auto k = read_observation_keywords(header({{"OBSGEO-B", "38.522222"},
                                                   {"OBSGEO-L", "121.394444"},
                                                   {"SITELAT", "38 31 20"},
                                                   {"SITELONG", "121 23 40"}}),
                                           "f.fits");
  EXPECT_EQ(k.site_source, "OBSGEO-B/-L/-H");
  // Half a site is an error.
  EXPECT_NE(error_of([] {
              read_observation_keywords(header({{"OBSGEO-B", "38"}}), "g.fits");
            }).find("OBSGEO-L"),
            std::string::npos);
}

TEST(ObservationKeywords, OptionsOverrideKeywords) {
  const auto k = read_observation_keywords(header({{"DATE-AVG", "2026-12-13T10:00:00"},
                                                   {"OBSGEO-B", "38.5"},
                                                   {"OBSGEO-L", "121.4"},
                                                   {"PRESSURE", "1013"},
                                                   {"TEMPERAT", "10"},
                                                   {"DUT1", "0.2"}}),
                                           "h.fits");
  ObservationOverrides o;
  o.utc_mid = astro::parse_utc_iso8601("2026-12-13T11:00:00Z", "--time");
  o.site = astro::make_site_deg(10.0, 50.0, 100.0, "--site");
  o.pressure_hpa = 900.0;
  const Observation obs = resolve_observation(k, o, "h.fits");
  ASSERT_TRUE(obs.time);
  EXPECT_NEAR(seconds(obs.time->utc, *o.utc_mid), 0.0, 1e-6);
  EXPECT_EQ(obs.time_source, "--time");
  EXPECT_NEAR(rad_to_deg(obs.site->latitude_rad), 50.0, 1e-12);
  EXPECT_DOUBLE_EQ(obs.weather.pressure_hpa, 900.0);
  EXPECT_DOUBLE_EQ(obs.weather.temperature_c, 10.0);  // from TEMPERAT
  EXPECT_DOUBLE_EQ(obs.dut1_s, 0.2);                  // from DUT1
  EXPECT_TRUE(obs.pressure_known);
  EXPECT_NE(obs.weather_source.find("--pressure"), std::string::npos);
  EXPECT_NE(obs.weather_source.find("TEMPERAT"), std::string::npos);
  // Nothing anywhere: no time, no site, no refraction.
  const Observation none =
      resolve_observation(read_observation_keywords(header({}), "i.png"), {}, "i.png");
  EXPECT_FALSE(none.time);
  EXPECT_FALSE(none.site);
  EXPECT_FALSE(none.pressure_known);
  EXPECT_DOUBLE_EQ(none.weather.pressure_hpa, 0.0);
}

}  // namespace
}  // namespace startrack::adapters
