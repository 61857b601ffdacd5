#pragma once
// numpy arrays <-> startrack's frames and star lists, for the `startrack` Python module.
//
// An image is a 2-D array (height, width) = (rows, columns): row 0 is the first stored row,
// as adapters/fits reads files (docs/conventions.md "Pixels"). uint8, uint16 and float32
// arrays are viewed in place when C-contiguous (else copied once); any other real dtype
// (float64, int32, ...) is converted to float32, as tetra3 converts every image to float.
//
// Centroid arrays (N, 2) come in one of two conventions (Convention below): tetra3's (y, x)
// measured from the top-left CORNER of the image (a pixel centre at +0.5, tetra3's
// get_centroids_from_image and solve_from_centroids), or startrack's (x, y) with (0, 0) the
// CENTRE of the first stored pixel (core/calib/sensor_models.hpp, `startrack extract`):
//   x_startrack = x_tetra3 - 0.5,  y_startrack = y_tetra3 - 0.5.
// Both put the image centre at the same point: tetra3's (height/2, width/2) is startrack's
// ((width - 1)/2, (height - 1)/2).

#include <optional>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "core/image/image_view.hpp"
#include "core/solve/frame_solver.hpp"

namespace startrack::python {

namespace py = pybind11;

// A frame viewed from a numpy array; `array` keeps the viewed buffer alive (the caller's
// array, or the converted copy).
struct ArrayImage {
  py::array array;
  image::ImageView view;
  int bit_depth = 0;  // for the extractor: 8 or 16 (or the caller's), 0 for float pixels
};

// Throws InputError naming `source` for an array that is not 2-D, is empty or is not real
// numbers, and for a bit depth outside 1..8 (uint8), 1..16 (uint16) or given for float data.
ArrayImage view_of_array(const py::handle& object, std::optional<int> bit_depth,
                         const std::string& source);

enum class Convention { kTetra3, kStartrack };
// "tetra3" or "startrack"; InputError naming `source` otherwise.
Convention convention_of(const std::string& name, const std::string& source);

// (N, 2) centroids in `convention` -> startrack Centroids. `flux`, `snr`, `fwhm_px`,
// `sigma_px`: None, a scalar (every star) or N values. InputError for wrong shapes.
std::vector<solve::Centroid> centroids_of(const py::handle& centroids, Convention convention,
                                          const py::handle& flux, const py::handle& snr,
                                          const py::handle& fwhm_px, const py::handle& sigma_px);

// Pixel positions (startrack convention) -> an (N, 2) float64 array in `convention`.
py::array_t<double> centroid_array(const std::vector<double>& x_px, const std::vector<double>& y_px,
                                   Convention convention);

}  // namespace startrack::python
