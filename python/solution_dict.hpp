#pragma once
// A solved frame (solve::FrameSolution) as the plain dict the `startrack` Python module
// returns, in the spirit of tetra3 / cedar-solve (docs/python.md has the table):
//
// - tetra3's keys, with tetra3's meaning, in the CATALOG frame (J2000 astrometric, what a
//   plate solver fits; catalog_base_from_icrs when the time made the solution the true one):
//   RA, Dec (deg, the boresight = the image centre uncalibrated), Roll (deg, tetra3's: the
//   angle from the image's up axis (towards row 0) to north, towards the image's left,
//   = 180 deg - startrack's roll), FOV (deg, across the WIDTH, from the focal length),
//   RMSE (arcsec), Matches, Prob (our false-match probability of the identification),
//   T_solve, T_extract (ms); with return_matches: matched_centroids (M, 2) in tetra3's
//   (y, x) convention (python/numpy_image.hpp), matched_stars (M, 3) = catalog (RA, Dec,
//   magnitude) deg, deg, V; matched_catID (M,) = HIP number (or the catalog's own id).
//   Unsolved: each of these None except T_solve and T_extract, as tetra3 does.
// - `startrack solve --json`'s keys (lower case), with the CLI's names and meaning but not
//   rounded: status, solved, reason, mode, ra_deg, dec_deg, roll_deg (true attitude
//   with the time), ra_catalog_deg, dec_catalog_deg (with the time), fov_deg (across the
//   LARGER dimension), focal_px, matched, stars, rejected_wide, residual_rms_arcsec,
//   false_match_probability, centroid_sigma_px, attitude_sigma_arcsec {cross_boresight,
//   roll}, quaternion_base_from_icrs [w, x, y, z], width, height, t_extract_ms, t_solve_ms,
//   yaw_deg / pitch_deg / roll_base_deg / base_angles_sigma_arcsec / refraction (time and
//   site known), plus true_attitude (the CLI's `frame`: apparent places, aberration removed),
//   covariance_rad2 (3x3, base frame) and, with return_matches,
//   matched_x_px / matched_y_px (startrack pixel convention), matched_residual_arcsec.

#include <pybind11/pybind11.h>

#include "core/solve/frame_solver.hpp"

namespace startrack::python {

namespace py = pybind11;

// tetra3's Roll from startrack's (both radians): (pi - roll) wrapped to [0, 2 pi).
double tetra3_roll_rad(double startrack_roll_rad);

// `with_extract`: the solution came from an image (T_extract is reported).
py::dict solution_dict(const solve::FrameSolution& s, bool return_matches, bool with_extract);

}  // namespace startrack::python
