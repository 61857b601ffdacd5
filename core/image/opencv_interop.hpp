#pragma once
// cv::Mat <-> image::Image for the code that still uses OpenCV for real work (the fake
// camera's resampling) and for tests that compare or write frames with OpenCV. Header-only:
// only a target that links opencv_core may include it; no production library of the solve
// or extract path does (core/image/image.hpp says why).

#include <cstring>
#include <string>

#include <opencv2/core.hpp>

#include "core/common/input_error.hpp"
#include "core/image/image.hpp"
#include "core/image/image_view.hpp"

namespace startrack::image {

// Views a single-channel cv::Mat of type CV_8UC1, CV_16UC1 or CV_32FC1 (no copy). Throws
// InputError for any other type.
inline ImageView view_of(const cv::Mat& mat) {
  ImageView view;
  switch (mat.type()) {
    case CV_8UC1:
      view.type = PixelType::kU8;
      break;
    case CV_16UC1:
      view.type = PixelType::kU16;
      break;
    case CV_32FC1:
      view.type = PixelType::kF32;
      break;
    default:
      throw InputError("image of OpenCV type " + std::to_string(mat.type()) +
                       " is not a single-channel 8-bit, 16-bit or float frame");
  }
  view.data = reinterpret_cast<const std::byte*>(mat.data);
  view.width_px = mat.cols;
  view.height_px = mat.rows;
  view.stride_bytes = mat.step[0];
  return view;
}

// A copy of a single-channel 8-bit, 16-bit or float cv::Mat.
inline Image to_image(const cv::Mat& mat) {
  return copy_of(view_of(mat));
}

inline int opencv_type(PixelType type) {
  return type == PixelType::kU8 ? CV_8UC1 : (type == PixelType::kU16 ? CV_16UC1 : CV_32FC1);
}

// A cv::Mat header over the pixels of `image` (no copy; valid while `image` lives unchanged).
inline cv::Mat as_mat(const Image& image) {
  return cv::Mat(image.height_px(), image.width_px(), opencv_type(image.type()),
                 const_cast<std::byte*>(image.data()), image.stride_bytes());
}

// A cv::Mat copy of `image` (safe on a temporary).
inline cv::Mat to_mat(const Image& image) {
  return as_mat(image).clone();
}

// A cv::Mat (CV_64FC1) copy of a Raster<double>.
inline cv::Mat to_mat(const Raster<double>& raster) {
  return cv::Mat(raster.height_px(), raster.width_px(), CV_64FC1,
                 const_cast<double*>(raster.values().data()))
      .clone();
}

// A Raster<double> copy of a CV_64FC1 cv::Mat.
inline Raster<double> to_raster(const cv::Mat& mat) {
  if (mat.type() != CV_64FC1) {
    throw InputError("image of OpenCV type " + std::to_string(mat.type()) + " is not CV_64FC1");
  }
  Raster<double> out(mat.cols, mat.rows);
  for (int y = 0; y < mat.rows; ++y) {
    std::memcpy(out.row(y), mat.ptr<double>(y),
                static_cast<std::size_t>(mat.cols) * sizeof(double));
  }
  return out;
}

}  // namespace startrack::image
