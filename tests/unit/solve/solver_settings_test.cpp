// core/solve/solver_settings: the one table of solver settings (CLI flags and YAML keys),
// its ranges, the names in its errors, and the options it gives.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/solve/solver_settings.hpp"

namespace startrack::solve {
namespace {

std::string error_of(const SolverSettingSpec& spec, double value, const std::string& source) {
  try {
    check(spec, value, source);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SolverSettings, DefaultsLieInTheirRangesAndNamesAreUnique) {
  EXPECT_NO_THROW(validate(SolverSettings{}, [](const SolverSettingSpec& s) { return s.flag; }));
  std::set<std::string> keys, flags;
  for (const SolverSettingSpec& spec : solver_setting_specs()) {
    EXPECT_TRUE(keys.insert(spec.key).second) << spec.key;
    EXPECT_TRUE(flags.insert(spec.flag).second) << spec.flag;
    EXPECT_EQ(find_solver_setting(spec.key), &spec);
    EXPECT_NE((spec.real != nullptr), spec.integer()) << spec.key;
  }
  EXPECT_EQ(find_solver_setting("no_such_key"), nullptr);
}

TEST(SolverSettings, OneRangePerSettingWithTheSourceInTheError) {
  const SolverSettingSpec& radius = *find_solver_setting("match_radius_px");
  EXPECT_EQ(error_of(radius, 100.0, "--match-radius"), "");
  EXPECT_EQ(error_of(radius, 100.0001, "--match-radius"),
            "match radius 100.0001 (from --match-radius) is outside (0, 100] px");
  EXPECT_NE(error_of(radius, 0.0, "solver.match_radius_px in d.yaml line 3")
                .find("(from solver.match_radius_px in d.yaml line 3)"),
            std::string::npos);
  const SolverSettingSpec& ratio = *find_solver_setting("degraded_residual_ratio");
  EXPECT_NE(error_of(ratio, 1.0, "--degraded-residual-ratio").find("(1, 1000]"),
            std::string::npos);  // FrameSolver refuses 1: the table does too
  EXPECT_EQ(error_of(ratio, 1.5, "x"), "");
  const SolverSettingSpec& pattern = *find_solver_setting("pattern_stars");
  EXPECT_NE(error_of(pattern, 12.5, "--pattern-stars").find("is not an integer"),
            std::string::npos);
  EXPECT_NE(error_of(pattern, 41.0, "--pattern-stars").find("4..40"), std::string::npos);
  const SolverSettingSpec& fov = *find_solver_setting("fov_deg");
  EXPECT_EQ(error_of(fov, 0.0, "--fov"), "");
  EXPECT_NE(error_of(fov, 120.0, "--fov").find("[0, 120) deg"), std::string::npos);
  EXPECT_NE(error_of(fov, std::nan(""), "--fov").find("outside"), std::string::npos);
}

TEST(SolverSettings, ValidateNamesTheSourceOfTheBadField) {
  SolverSettings s;
  s.max_stars = 2;
  try {
    validate(s, [](const SolverSettingSpec& spec) { return std::string("key ") + spec.key; });
    FAIL() << "max_stars 2 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("(from key max_stars)"), std::string::npos) << e.what();
  }
}

TEST(SolverSettings, EverySettingReachesTheSolverOptions) {
  SolverSettings s;
  s.fov_deg = 12.0;
  s.fov_tolerance = 0.3;
  s.match_radius_px = 2.0;
  s.false_match_bound = 1e-6;
  s.max_stars = 33;
  s.min_snr = 8.0;
  s.max_fwhm_ratio = 4.0;
  s.pattern_stars = 9;
  s.max_verifications = 50;
  s.centroid_sigma_px = 0.4;
  s.gain_e_per_adu = 0.5;
  s.degraded_residual_ratio = 6.0;
  const SolverOptions o = to_options(s, false);
  EXPECT_NEAR(o.identify.fov_estimate_rad, deg_to_rad(12.0), 1e-15);
  EXPECT_EQ(o.identify.fov_tolerance, 0.3);
  EXPECT_EQ(o.identify.match_radius_px, 2.0);
  EXPECT_EQ(o.track.match_radius_px, 2.0);
  EXPECT_EQ(o.identify.false_match_bound, 1e-6);
  EXPECT_EQ(o.track.false_match_bound, 1e-6);
  EXPECT_EQ(o.points.max_stars, 33);
  EXPECT_EQ(o.points.min_snr, 8.0);
  EXPECT_EQ(o.points.max_fwhm_ratio, 4.0);
  EXPECT_EQ(o.identify.pattern_image_stars, 9);
  EXPECT_EQ(o.identify.max_verifications, 50);
  EXPECT_EQ(o.centroid_sigma_px, 0.4);
  EXPECT_EQ(o.extract.gain_e_per_adu, 0.5);
  EXPECT_EQ(o.degraded_residual_ratio, 6.0);
  EXPECT_FALSE(o.tracking);
  EXPECT_TRUE(to_options(s, true).tracking);
  // set() and get() through the table agree with the fields.
  SolverSettings t;
  for (const SolverSettingSpec& spec : solver_setting_specs()) spec.set(t, spec.get(s));
  EXPECT_EQ(t.max_verifications, 50);
  EXPECT_EQ(t.degraded_residual_ratio, 6.0);
}

}  // namespace
}  // namespace startrack::solve
