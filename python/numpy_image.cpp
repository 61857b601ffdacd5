#include "python/numpy_image.hpp"

#include <cstddef>
#include <cstdint>
#include <string>

#include "core/common/input_error.hpp"

namespace startrack::python {

namespace {

std::string shape_text(const py::array& a) {
  std::string text = "(";
  for (py::ssize_t k = 0; k < a.ndim(); ++k) {
    if (k > 0) text += ", ";
    text += std::to_string(a.shape(k));
  }
  return text + (a.ndim() == 1 ? ",)" : ")");
}

template <typename T>
ArrayImage view_as(const py::handle& object, image::PixelType type) {
  ArrayImage out;
  auto a = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(object);
  if (!a) throw py::error_already_set();
  out.array = a;
  out.view.data = reinterpret_cast<const std::byte*>(a.data());
  out.view.height_px = static_cast<int>(a.shape(0));
  out.view.width_px = static_cast<int>(a.shape(1));
  out.view.stride_bytes = static_cast<std::size_t>(a.shape(1)) * sizeof(T);
  out.view.type = type;
  return out;
}

// Values of an optional per-star argument: none (empty), one for every star, or n.
std::vector<double> per_star(const py::handle& values, std::size_t n, const char* name) {
  if (values.is_none()) return {};
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(values);
  if (!a) throw py::error_already_set();
  if (a.ndim() == 0) return std::vector<double>(n, *a.data());
  if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != n) {
    throw InputError(std::string(name) + ": shape " + shape_text(a) + ", expected (" +
                     std::to_string(n) + ",) like the centroids, or one number");
  }
  return {a.data(), a.data() + n};
}

}  // namespace

ArrayImage view_of_array(const py::handle& object, std::optional<int> bit_depth,
                         const std::string& source) {
  const py::array probe = py::array::ensure(object);
  if (!probe) {
    throw InputError(source + ": not an image (a 2-D numpy array or a file path is needed)");
  }
  if (probe.ndim() != 2) {
    throw InputError(source + ": array of shape " + shape_text(probe) +
                     ": a 2-D grey image (height, width) is needed (convert colour to grey first)");
  }
  if (probe.shape(0) == 0 || probe.shape(1) == 0) {
    throw InputError(source + ": empty image " + shape_text(probe));
  }
  const char kind = probe.dtype().kind();
  if (kind != 'u' && kind != 'i' && kind != 'f') {
    throw InputError(source + ": pixels of dtype " + std::string(py::str(probe.dtype())) +
                     ": real numbers are needed (uint8, uint16, float32 viewed in place)");
  }
  ArrayImage out;
  int max_bits = 0;
  if (probe.dtype().is(py::dtype::of<std::uint8_t>())) {
    out = view_as<std::uint8_t>(object, image::PixelType::kU8);
    max_bits = 8;
  } else if (probe.dtype().is(py::dtype::of<std::uint16_t>())) {
    out = view_as<std::uint16_t>(object, image::PixelType::kU16);
    max_bits = 16;
  } else {
    out = view_as<float>(object, image::PixelType::kF32);
  }
  if (bit_depth) {
    if (max_bits == 0) {
      throw_bad_value("bit depth", *bit_depth, "bit_depth=",
                      "is given for float pixels (it applies to uint8 and uint16 arrays)");
    }
    if (*bit_depth < 1 || *bit_depth > max_bits) {
      throw_bad_value("bit depth", *bit_depth, "bit_depth=",
                      "is outside 1.." + std::to_string(max_bits) + " for " +
                          std::string(py::str(probe.dtype())) + " pixels");
    }
    out.bit_depth = *bit_depth;
  } else {
    out.bit_depth = max_bits;
  }
  return out;
}

Convention convention_of(const std::string& name, const std::string& source) {
  if (name == "tetra3") return Convention::kTetra3;
  if (name == "startrack") return Convention::kStartrack;
  throw_bad_value("centroid convention", "'" + name + "'", source,
                  "is not 'tetra3' ((y, x) from the image corner) or 'startrack' ((x, y), (0, 0) "
                  "= centre of the first pixel)");
}

std::vector<solve::Centroid> centroids_of(const py::handle& centroids, Convention convention,
                                          const py::handle& flux, const py::handle& snr,
                                          const py::handle& fwhm_px, const py::handle& sigma_px) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(centroids);
  if (!a) throw py::error_already_set();
  const bool empty = a.size() == 0;
  if (!empty && (a.ndim() != 2 || a.shape(1) != 2)) {
    throw InputError("star_centroids: shape " + shape_text(a) + ", expected (N, 2)");
  }
  const std::size_t n = empty ? 0 : static_cast<std::size_t>(a.shape(0));
  const std::vector<double> f = per_star(flux, n, "flux");
  const std::vector<double> s = per_star(snr, n, "snr");
  const std::vector<double> w = per_star(fwhm_px, n, "fwhm_px");
  const std::vector<double> e = per_star(sigma_px, n, "sigma_px");
  std::vector<solve::Centroid> out(n);
  const double* p = a.data();
  for (std::size_t i = 0; i < n; ++i) {
    solve::Centroid& c = out[i];
    if (convention == Convention::kTetra3) {
      c.y_px = p[2 * i] - 0.5;
      c.x_px = p[2 * i + 1] - 0.5;
    } else {
      c.x_px = p[2 * i];
      c.y_px = p[2 * i + 1];
    }
    if (!f.empty()) c.flux = f[i];
    if (!s.empty()) c.snr = s[i];
    if (!w.empty()) c.fwhm_px = w[i];
    if (!e.empty()) c.sigma_px = e[i];
  }
  return out;
}

py::array_t<double> centroid_array(const std::vector<double>& x_px, const std::vector<double>& y_px,
                                   Convention convention) {
  const auto n = static_cast<py::ssize_t>(x_px.size());
  py::array_t<double> out({n, py::ssize_t{2}});
  auto m = out.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (convention == Convention::kTetra3) {
      m(i, 0) = y_px[k] + 0.5;
      m(i, 1) = x_px[k] + 0.5;
    } else {
      m(i, 0) = x_px[k];
      m(i, 1) = y_px[k];
    }
  }
  return out;
}

}  // namespace startrack::python
