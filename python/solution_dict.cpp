#include "python/solution_dict.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <pybind11/numpy.h>

#include "core/attitude/frames.hpp"
#include "core/common/units.hpp"
#include "core/ident/identifier.hpp"
#include "python/numpy_image.hpp"

namespace startrack::python {

namespace {

// The keys tetra3 sets to None when it finds no solution (it leaves the match keys out).
void add_tetra3_unsolved(py::dict& d) {
  for (const char* key : {"RA", "Dec", "Roll", "FOV", "RMSE", "Matches", "Prob"}) {
    d[key] = py::none();
  }
}

void add_tetra3_solved(py::dict& d, const solve::FrameSolution& s) {
  const frames::SkyPointing catalog = frames::sky_pointing_of(solve::catalog_base_from_icrs(s));
  d["RA"] = rad_to_deg(catalog.ra_rad);
  d["Dec"] = rad_to_deg(catalog.dec_rad);
  d["Roll"] = rad_to_deg(tetra3_roll_rad(catalog.roll_rad));
  d["FOV"] = rad_to_deg(2.0 * std::atan(0.5 * s.width_px / s.focal_px));
  d["RMSE"] = s.residual_rms_arcsec;
  d["Matches"] = s.matched.size();
  d["Prob"] = s.false_match_probability;
}

void add_matches(py::dict& d, const solve::FrameSolution& s) {
  const auto m = static_cast<py::ssize_t>(s.matched.size());
  std::vector<double> x(s.matched.size()), y(s.matched.size());
  py::array_t<double> stars({m, py::ssize_t{3}});
  py::array_t<std::uint32_t> ids(m);
  py::array_t<double> residual(m);
  auto st = stars.mutable_unchecked<2>();
  auto id = ids.mutable_unchecked<1>();
  auto res = residual.mutable_unchecked<1>();
  for (py::ssize_t i = 0; i < m; ++i) {
    const solve::SolvedStar& star = s.matched[static_cast<std::size_t>(i)];
    x[static_cast<std::size_t>(i)] = star.x_px;
    y[static_cast<std::size_t>(i)] = star.y_px;
    st(i, 0) = rad_to_deg(star.ra_rad);
    st(i, 1) = rad_to_deg(star.dec_rad);
    st(i, 2) = star.vmag;
    id(i) = star.catalog_id;
    res(i) = star.residual_arcsec;
  }
  d["matched_centroids"] = centroid_array(x, y, Convention::kTetra3);
  d["matched_stars"] = stars;
  d["matched_catID"] = ids;
  d["matched_x_px"] = py::array_t<double>(m, x.data());
  d["matched_y_px"] = py::array_t<double>(m, y.data());
  d["matched_residual_arcsec"] = residual;
}

void add_native_attitude(py::dict& d, const solve::FrameSolution& s) {
  d["ra_deg"] = rad_to_deg(s.pointing.ra_rad);
  d["dec_deg"] = rad_to_deg(s.pointing.dec_rad);
  d["roll_deg"] = rad_to_deg(s.pointing.roll_rad);
  if (s.true_attitude) {
    const frames::SkyPointing c = frames::sky_pointing_of(solve::catalog_base_from_icrs(s));
    d["ra_catalog_deg"] = rad_to_deg(c.ra_rad);
    d["dec_catalog_deg"] = rad_to_deg(c.dec_rad);
  }
  d["fov_deg"] = rad_to_deg(2.0 * std::atan(0.5 * std::max(s.width_px, s.height_px) / s.focal_px));
  d["focal_px"] = s.focal_px;
  d["matched"] = s.matched.size();
  d["residual_rms_arcsec"] = s.residual_rms_arcsec;
  d["false_match_probability"] = s.false_match_probability;
  d["centroid_sigma_px"] = s.centroid_sigma_px;
  py::dict sigma;
  sigma["cross_boresight"] = rad_to_arcsec(s.sigma_cross_boresight_rad);
  sigma["roll"] = rad_to_arcsec(s.sigma_roll_rad);
  d["attitude_sigma_arcsec"] = sigma;
  const auto q = frames::scalar_first(frames::attitude_quaternion(s.base_from_icrs));
  d["quaternion_base_from_icrs"] = py::make_tuple(q[0], q[1], q[2], q[3]);
  py::array_t<double> covariance({py::ssize_t{3}, py::ssize_t{3}});
  auto c = covariance.mutable_unchecked<2>();
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) c(r, k) = s.covariance_rad2(r, k);
  }
  d["covariance_rad2"] = covariance;
  if (s.base_angles) {
    d["yaw_deg"] = rad_to_deg(s.base_angles->yaw_rad);
    d["pitch_deg"] = rad_to_deg(s.base_angles->pitch_rad);
    d["roll_base_deg"] = rad_to_deg(s.base_angles->roll_rad);
    py::dict base_sigma;
    base_sigma["yaw"] = rad_to_arcsec(s.base_angles_sigma_rad[0]);
    base_sigma["pitch"] = rad_to_arcsec(s.base_angles_sigma_rad[1]);
    base_sigma["roll"] = rad_to_arcsec(s.base_angles_sigma_rad[2]);
    d["base_angles_sigma_arcsec"] = base_sigma;
    d["refraction"] = s.refraction_applied;
  }
}

}  // namespace

double tetra3_roll_rad(double startrack_roll_rad) {
  const double two_pi = 2.0 * std::numbers::pi;
  const double roll = std::fmod(std::numbers::pi - startrack_roll_rad, two_pi);
  return roll < 0.0 ? roll + two_pi : roll;
}

py::dict solution_dict(const solve::FrameSolution& s, bool return_matches, bool with_extract) {
  py::dict d;
  const bool solved = solve::has_attitude(s);
  if (solved) {
    add_tetra3_solved(d, s);
    if (return_matches) add_matches(d, s);
  } else {
    add_tetra3_unsolved(d);
  }
  d["T_solve"] = s.t_identify_ms + s.t_attitude_ms;
  if (with_extract) d["T_extract"] = s.t_extract_ms;

  d["status"] = solve::to_string(s.status);
  d["solved"] = solved;
  if (!s.reason.empty()) d["reason"] = s.reason;
  d["mode"] = ident::to_string(s.mode);
  d["calibrated"] = s.calibrated;
  d["true_attitude"] = s.true_attitude;
  d["width"] = s.width_px;
  d["height"] = s.height_px;
  d["stars"] = s.stars_extracted;
  d["rejected_wide"] = s.rejected_wide;
  d["compact_retry"] = s.compact_retry;
  d["t_extract_ms"] = s.t_extract_ms;
  d["t_solve_ms"] = s.t_identify_ms + s.t_attitude_ms;
  if (solved) add_native_attitude(d, s);
  return d;
}

}  // namespace startrack::python
