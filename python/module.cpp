// The `startrack` Python module (pybind11): thin bindings over the code the CLI runs, no
// second pipeline. extract = core/image's extract_stars (`startrack extract`);
// solve_from_image = core/solve's SolveSession (`startrack solve`, one image, no tracking);
// solve_from_centroids = FrameSolver::solve_centroids (the same identification and attitude
// stages); Database = ident::PatternDatabase::open; image files through adapters/fits, the
// FITS observation keywords through adapters/fits/observation_keywords; solver settings
// through core/solve/solver_settings' one table; Monitor = adapters/dds (python/monitor.hpp).
// Results are plain dicts and numpy arrays (python/solution_dict.hpp: tetra3's keys and the
// CLI's). Every InputError becomes startrack.InputError (a ValueError) with its message; DDS
// failures startrack.DdsError (a RuntimeError). The GIL is released while C++ works.
// docs/python.md is the user's page.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "adapters/dds/dds_error.hpp"
#include "adapters/fits/image_io.hpp"
#include "adapters/fits/observation_keywords.hpp"
#include "core/astro/site.hpp"
#include "core/astro/time_scales.hpp"
#include "core/calib/calibration_file.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/common/version.hpp"
#include "core/ident/pattern_database.hpp"
#include "core/image/extract.hpp"
#include "core/solve/solve_session.hpp"
#include "core/solve/solver_settings.hpp"
#include "python/monitor.hpp"
#include "python/numpy_image.hpp"
#include "python/solution_dict.hpp"

namespace startrack::python {

namespace {

// ---------------------------------------------------------------------------------------
// Arguments

bool is_path(const py::handle& object) {
  return py::isinstance<py::str>(object) || py::hasattr(object, "__fspath__");
}

std::string path_text(const py::handle& object) {
  return py::str(py::module_::import("os").attr("fspath")(object));
}

// A pattern database opened once (memory-mapped) and shared by the calls given it.
class Database {
 public:
  explicit Database(const py::object& path) : path_(path_text(path)) {
    py::gil_scoped_release release;
    db_ = std::make_shared<const ident::PatternDatabase>(ident::PatternDatabase::open(path_));
  }
  const std::string& path() const { return path_; }
  const ident::PatternDatabase& db() const { return *db_; }
  std::shared_ptr<const ident::PatternDatabase> shared() const { return db_; }

 private:
  std::string path_;
  std::shared_ptr<const ident::PatternDatabase> db_;
};

std::shared_ptr<const ident::PatternDatabase> database_of(const py::handle& database) {
  if (py::isinstance<Database>(database)) return database.cast<const Database&>().shared();
  if (is_path(database)) return Database(py::reinterpret_borrow<py::object>(database)).shared();
  throw InputError("database: a startrack.Database or the path of a pattern database is needed");
}

// tetra3's argument names for rows of the solver settings table (same meaning and unit).
const char* table_key_of(const std::string& name) {
  if (name == "match_threshold") return "false_match_bound";
  if (name == "pattern_checking_stars") return "pattern_stars";
  return nullptr;
}

// What both solve functions take besides their input.
struct SolveArguments {
  solve::SolverSettings settings;
  // tetra3's fov_estimate: across the image WIDTH, deg (fov_deg is across the larger side).
  std::optional<double> width_fov_deg;
  adapters::ObservationOverrides overrides;
  std::optional<calib::CalibrationRecord> calibration;
  bool return_matches = false;

  solve::ModelInUse model() const {
    if (!calibration) return {};
    return {std::make_shared<const calib::SensorModel>(calibration->model), calibration->id};
  }

  // The settings for a frame of this size: tetra3's width FOV as the solver's FOV across
  // the larger side (the same pinhole: tan(fov/2) scales with the side).
  solve::SolverSettings settings_for(int width_px, int height_px) const {
    solve::SolverSettings s = settings;
    if (!width_fov_deg || *width_fov_deg <= 0.0) return s;
    const double larger = static_cast<double>(std::max(width_px, height_px)) / width_px;
    s.fov_deg = rad_to_deg(2.0 * std::atan(larger * std::tan(0.5 * deg_to_rad(*width_fov_deg))));
    solve::check(*solve::find_solver_setting("fov_deg"), s.fov_deg,
                 "fov_estimate= across the width, " + std::to_string(*width_fov_deg) +
                     " deg, over the image's larger side");
    return s;
  }
};

// The solver settings: each keyword is a key of core/solve/solver_settings' table (or one of
// tetra3's names above), checked against its range; fov_estimate / fov_max_error (deg) are
// tetra3's: the relative fov_tolerance here, the FOV itself per frame (settings_for).
solve::SolverSettings settings_of(const py::kwargs& kwargs, std::optional<double> fov_estimate,
                                  std::optional<double> fov_max_error) {
  solve::SolverSettings s;
  for (const auto& [key, value] : kwargs) {
    const std::string name = py::str(key);
    const char* alias = table_key_of(name);
    const solve::SolverSettingSpec* spec = solve::find_solver_setting(alias ? alias : name);
    if (spec == nullptr) {
      std::string keys;
      for (const solve::SolverSettingSpec& row : solve::solver_setting_specs()) {
        keys += std::string(keys.empty() ? "" : ", ") + row.key;
      }
      throw py::type_error("unexpected keyword argument '" + name + "' (solver settings: " + keys +
                           "; tetra3's match_threshold, pattern_checking_stars)");
    }
    double number = 0.0;
    try {
      number = value.cast<double>();
    } catch (const py::cast_error&) {
      throw py::type_error(name + "= must be a number");
    }
    solve::check(*spec, number, name + "=");
    spec->set(s, number);
  }
  if (fov_estimate) {
    solve::check(*solve::find_solver_setting("fov_deg"), *fov_estimate, "fov_estimate=");
  }
  if (fov_max_error) {
    if (!fov_estimate || *fov_estimate <= 0.0) {
      throw_bad_value("field-of-view error", *fov_max_error,
                      "fov_max_error=", "needs fov_estimate= (deg) as well");
    }
    const double tolerance = *fov_max_error / *fov_estimate;
    solve::check(*solve::find_solver_setting("fov_tolerance"), tolerance,
                 "fov_max_error= / fov_estimate=");
    s.fov_tolerance = tolerance;
  }
  solve::validate(s,
                  [](const solve::SolverSettingSpec& spec) { return std::string(spec.key) + "="; });
  return s;
}

SolveArguments solve_arguments(std::optional<double> fov_estimate,
                               std::optional<double> fov_max_error,
                               const std::optional<std::string>& time, std::optional<double> dut1_s,
                               std::optional<double> lon_deg, std::optional<double> lat_deg,
                               double height_m, const py::object& calibration, bool return_matches,
                               const py::kwargs& kwargs) {
  SolveArguments a;
  a.settings = settings_of(kwargs, fov_estimate, fov_max_error);
  a.width_fov_deg = fov_estimate;
  if (time) a.overrides.utc_mid = astro::parse_utc_iso8601(*time, "time=");
  a.overrides.dut1_s = dut1_s;
  if (lon_deg.has_value() != lat_deg.has_value()) {
    throw InputError("site: give both lon_deg= and lat_deg= (or neither)");
  }
  if (lon_deg) {
    a.overrides.site =
        astro::make_site_deg(*lon_deg, *lat_deg, height_m, "lon_deg/lat_deg/height_m");
  }
  if (!calibration.is_none()) a.calibration = calib::read_calibration_file(path_text(calibration));
  a.return_matches = return_matches;
  return a;
}

// Time, site and weather: the keyword arguments, else the FITS keywords of a file (as
// `startrack solve` resolves them). A site without a time is refused (yaw/pitch/roll need both).
solve::FrameConditions conditions_of(const adapters::ObservationKeywords& keywords,
                                     const SolveArguments& a, const std::string& source,
                                     py::dict& out) {
  const adapters::Observation obs = adapters::resolve_observation(keywords, a.overrides, source);
  if (obs.site && !obs.time) {
    throw InputError(source + ": site known (" + obs.site_source +
                     ") but no time (time= or DATE-OBS): yaw/pitch/roll need the time");
  }
  if (obs.time) out["time_source"] = obs.time_source;
  if (obs.site) out["site_source"] = obs.site_source;
  if (obs.pressure_known) out["weather_source"] = obs.weather_source;
  solve::FrameConditions c;
  c.time = obs.time;
  c.site = obs.site;
  c.weather = obs.weather;
  return c;
}

void add_calibration(py::dict& d, const SolveArguments& a) {
  if (!a.calibration) return;
  d["calibration_id"] = a.calibration->id;
  d["sensor_model"] = std::string(a.calibration->model.name());
}

py::dict merged(py::dict first, const py::dict& second) {
  for (const auto& [key, value] : second) first[key] = value;
  return first;
}

// ---------------------------------------------------------------------------------------
// Functions

// An image argument: a numpy array viewed in place, or a file read by adapters/fits.
struct Frame {
  std::optional<adapters::LoadedImage> loaded;  // file input
  ArrayImage array;                             // array input
  image::ImageView view;
  int bit_depth = 0;
  std::string source;
};

Frame frame_of(const py::object& image, std::optional<int> bit_depth) {
  Frame f;
  if (is_path(image)) {
    f.source = path_text(image);
    {
      py::gil_scoped_release release;
      f.loaded = adapters::read_image(f.source);
    }
    f.view = image::view_of(f.loaded->pixels);
    // As `startrack solve` and `startrack extract`: the file's depth, 0 (none) for float.
    f.bit_depth = f.loaded->bit_depth <= 16 ? f.loaded->bit_depth : 0;
    if (bit_depth) {
      if (*bit_depth < 1 || *bit_depth > f.bit_depth) {
        throw_bad_value("bit depth", *bit_depth, "bit_depth=",
                        "is outside 1.." + std::to_string(f.bit_depth) + " for " + f.source);
      }
      f.bit_depth = *bit_depth;
    }
  } else {
    f.source = "image array";
    f.array = view_of_array(image, bit_depth, f.source);
    f.view = f.array.view;
    f.bit_depth = f.array.bit_depth;
  }
  return f;
}

py::dict solve_from_image(const py::object& image, const py::object& database,
                          std::optional<int> bit_depth, std::optional<double> fov_estimate,
                          std::optional<double> fov_max_error,
                          const std::optional<std::string>& time, std::optional<double> dut1_s,
                          std::optional<double> lon_deg, std::optional<double> lat_deg,
                          double height_m, const py::object& calibration, bool return_matches,
                          const py::kwargs& kwargs) {
  const SolveArguments a = solve_arguments(fov_estimate, fov_max_error, time, dut1_s, lon_deg,
                                           lat_deg, height_m, calibration, return_matches, kwargs);
  const auto db = database_of(database);
  const Frame f = frame_of(image, bit_depth);
  py::dict sources;
  const solve::FrameConditions conditions =
      conditions_of(f.loaded ? adapters::read_observation_keywords(*f.loaded, f.source)
                             : adapters::ObservationKeywords{},
                    a, f.source, sources);
  const solve::SolverOptions options =
      solve::to_options(a.settings_for(f.view.width_px, f.view.height_px), false);
  solve::SessionResult result;
  {
    py::gil_scoped_release release;
    solve::SolveSession session(*db, options, a.model());
    result = session.solve(f.view, f.bit_depth, 0, std::nullopt, conditions);
  }
  py::dict d = merged(solution_dict(result.solution, a.return_matches, true), sources);
  add_calibration(d, a);
  return d;
}

py::dict solve_from_centroids(
    const py::object& star_centroids, const py::sequence& size, const py::object& database,
    const std::string& centroid_convention, const py::object& flux, const py::object& snr,
    const py::object& fwhm_px, const py::object& sigma_px, std::optional<double> fov_estimate,
    std::optional<double> fov_max_error, const std::optional<std::string>& time,
    std::optional<double> dut1_s, std::optional<double> lon_deg, std::optional<double> lat_deg,
    double height_m, const py::object& calibration, bool return_matches, const py::kwargs& kwargs) {
  const SolveArguments a = solve_arguments(fov_estimate, fov_max_error, time, dut1_s, lon_deg,
                                           lat_deg, height_m, calibration, return_matches, kwargs);
  if (py::len(size) < 2) throw InputError("size: (height, width) of the image is needed");
  const double height = size[0].cast<double>(), width = size[1].cast<double>();
  if (height != std::round(height) || width != std::round(width) || height < 1 || width < 1 ||
      height > 1e6 || width > 1e6) {
    throw InputError("size: (height, width) = (" + std::to_string(height) + ", " +
                     std::to_string(width) + ") is not a size in whole pixels");
  }
  const std::vector<solve::Centroid> centroids =
      centroids_of(star_centroids, convention_of(centroid_convention, "centroid_convention="), flux,
                   snr, fwhm_px, sigma_px);
  const solve::SolverOptions options =
      solve::to_options(a.settings_for(static_cast<int>(width), static_cast<int>(height)), false);
  const auto db = database_of(database);
  py::dict sources;
  const solve::FrameConditions conditions =
      conditions_of(adapters::ObservationKeywords{}, a, "star_centroids", sources);
  solve::FrameSolution solution;
  {
    py::gil_scoped_release release;
    const solve::ModelInUse model = a.model();
    const solve::FrameSolver solver(*db, options);
    solution = solver.solve_centroids(centroids, static_cast<int>(width), static_cast<int>(height),
                                      model.model.get(), conditions);
  }
  py::dict d = merged(solution_dict(solution, a.return_matches, false), sources);
  add_calibration(d, a);
  return d;
}

image::CentroidMethod method_of(const std::string& method) {
  if (method == "fit") return image::CentroidMethod::kGaussianFit;
  if (method == "win") return image::CentroidMethod::kWindowed;
  if (method == "cog") return image::CentroidMethod::kCentreOfGravity;
  throw_bad_value("method", "'" + method + "'", "method=", "must be 'fit', 'win' or 'cog'");
}

template <typename T, typename Get>
py::array_t<T> column(const std::vector<image::Star>& stars, const Get& get) {
  py::array_t<T> out(static_cast<py::ssize_t>(stars.size()));
  auto m = out.template mutable_unchecked<1>();
  for (std::size_t i = 0; i < stars.size(); ++i) m(static_cast<py::ssize_t>(i)) = get(stars[i]);
  return out;
}

py::dict extract(const py::object& image, std::optional<int> bit_depth, double threshold_sigma,
                 int min_area_px, int max_stars, double psf_sigma_px, double gain_e_per_adu,
                 double saturation_adu, const std::string& method, bool keep_rejected,
                 const std::string& centroid_convention) {
  const Convention convention = convention_of(centroid_convention, "centroid_convention=");
  image::ExtractOptions o;
  o.threshold_sigma = threshold_sigma;
  o.min_area_px = min_area_px;
  o.max_stars = max_stars;
  o.psf_sigma_px = psf_sigma_px;
  o.gain_e_per_adu = gain_e_per_adu;
  o.saturation_adu = saturation_adu;
  o.method = method_of(method);
  o.keep_rejected = keep_rejected;
  const Frame f = frame_of(image, bit_depth);
  o.bit_depth = f.bit_depth;
  image::ExtractionResult r;
  double t_ms = 0.0;
  {
    py::gil_scoped_release release;
    const auto t0 = std::chrono::steady_clock::now();
    r = image::extract_stars(f.view, o);
    t_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  const auto& s = r.stars;
  std::vector<double> x(s.size()), y(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    x[i] = s[i].x_px;
    y[i] = s[i].y_px;
  }
  py::dict d;
  d["centroids"] = centroid_array(x, y, convention);
  d["x_px"] = py::array_t<double>(static_cast<py::ssize_t>(x.size()), x.data());
  d["y_px"] = py::array_t<double>(static_cast<py::ssize_t>(y.size()), y.data());
  d["flux"] = column<double>(s, [](const image::Star& a) { return a.flux_adu; });
  d["snr"] = column<double>(s, [](const image::Star& a) { return a.snr; });
  // Per axis: the RMS of the fit's two 1-sigma errors (0 for the win and cog methods).
  d["sigma_px"] = column<double>(s, [](const image::Star& a) {
    return std::sqrt(0.5 * (a.x_err_px * a.x_err_px + a.y_err_px * a.y_err_px));
  });
  d["x_err_px"] = column<double>(s, [](const image::Star& a) { return a.x_err_px; });
  d["y_err_px"] = column<double>(s, [](const image::Star& a) { return a.y_err_px; });
  d["fwhm_px"] = column<double>(s, [](const image::Star& a) { return a.fwhm_px; });
  d["peak_adu"] = column<double>(s, [](const image::Star& a) { return a.peak_adu; });
  d["area_px"] = column<int>(s, [](const image::Star& a) { return a.area_px; });
  d["flags"] = column<std::uint32_t>(s, [](const image::Star& a) { return a.flags; });
  d["width"] = r.width_px;
  d["height"] = r.height_px;
  d["background_adu"] = r.background_adu;
  d["noise_adu"] = r.noise_adu;
  d["components"] = r.components;
  py::dict rejected;
  rejected["small"] = r.rejected_small;
  rejected["sharp"] = r.rejected_sharp;
  rejected["elongated"] = r.rejected_elongated;
  rejected["unmeasurable"] = r.rejected_unmeasurable;
  d["rejected"] = rejected;
  if (!r.reason.empty()) d["reason"] = r.reason;
  d["T_extract"] = t_ms;
  return d;
}

// A copy of a file's pixels as a numpy array: uint8, uint16 or float32 (height, width).
py::array read_image(const py::object& path) {
  const std::string file = path_text(path);
  adapters::LoadedImage loaded;
  {
    py::gil_scoped_release release;
    loaded = adapters::read_image(file);
  }
  const image::Image& p = loaded.pixels;
  const std::vector<py::ssize_t> shape{p.height_px(), p.width_px()};
  switch (p.type()) {
    case image::PixelType::kU8:
      return py::array_t<std::uint8_t>(shape, reinterpret_cast<const std::uint8_t*>(p.data()));
    case image::PixelType::kU16:
      return py::array_t<std::uint16_t>(shape, reinterpret_cast<const std::uint16_t*>(p.data()));
    case image::PixelType::kF32:
      break;
  }
  return py::array_t<float>(shape, reinterpret_cast<const float*>(p.data()));
}

}  // namespace

}  // namespace startrack::python

namespace py = pybind11;
using namespace pybind11::literals;

PYBIND11_MODULE(startrack, m) {
  using namespace startrack::python;
  m.doc() =
      "startrack: star extraction, lost-in-space identification and attitude (the code of the\n"
      "`startrack` CLI and startrackd), and a live subscriber to startrackd. docs/python.md.";
  // The one version of every program (core/common/version.hpp): "0.1.0", and the git revision.
  m.attr("__version__") = startrack::project_version();
  m.attr("__git_revision__") = startrack::git_revision();
  py::register_exception<startrack::InputError>(m, "InputError", PyExc_ValueError);
  py::register_exception<startrack::dds::DdsError>(m, "DdsError", PyExc_RuntimeError);

  py::class_<Database>(m, "Database",
                       "A pattern database (`startrack db build`), memory-mapped once and "
                       "shared by the solve calls given it.")
      .def(py::init<const py::object&>(), "path"_a)
      .def_property_readonly("path", &Database::path)
      .def_property_readonly(
          "fov_min_deg",
          [](const Database& d) { return startrack::rad_to_deg(d.db().header().fov_min_rad); })
      .def_property_readonly(
          "fov_max_deg",
          [](const Database& d) { return startrack::rad_to_deg(d.db().header().fov_max_rad); })
      .def_property_readonly("mag_limit",
                             [](const Database& d) { return d.db().header().mag_limit; })
      .def_property_readonly("star_count",
                             [](const Database& d) { return d.db().header().star_count; })
      .def_property_readonly("pattern_count",
                             [](const Database& d) { return d.db().header().pattern_count; })
      .def("__repr__", [](const Database& d) { return "startrack.Database('" + d.path() + "')"; });

  m.def("read_image", &read_image, "path"_a,
        "The pixels of an image file (FITS, PNG, TIFF, JPEG, PGM; colour to grey) as a (height, "
        "width) uint8, uint16 or float32 array, rows in stored order.");

  m.def("extract", &extract, "image"_a, py::kw_only(), "bit_depth"_a = py::none(),
        "threshold_sigma"_a = 5.0, "min_area_px"_a = 3, "max_stars"_a = 0, "psf_sigma_px"_a = 0.0,
        "gain_e_per_adu"_a = 0.0, "saturation_adu"_a = 0.0, "method"_a = "fit",
        "keep_rejected"_a = false, "centroid_convention"_a = "tetra3",
        "Stars of an image (2-D numpy array or file path), brightest first: `startrack "
        "extract`. Returns a dict of numpy arrays: centroids (N, 2) in centroid_convention "
        "('tetra3': (y, x) from the image corner; 'startrack': (x, y), (0, 0) = centre of the "
        "first pixel), x_px, y_px (startrack's), flux (ADU), snr, sigma_px, x_err_px, y_err_px, "
        "fwhm_px, peak_adu, area_px, flags; and width, height, background_adu, noise_adu, "
        "rejected, reason, T_extract (ms).");

  m.def("solve_from_image", &solve_from_image, "image"_a, "database"_a, py::kw_only(),
        "bit_depth"_a = py::none(), "fov_estimate"_a = py::none(), "fov_max_error"_a = py::none(),
        "time"_a = py::none(), "dut1_s"_a = py::none(), "lon_deg"_a = py::none(),
        "lat_deg"_a = py::none(), "height_m"_a = 0.0, "calibration"_a = py::none(),
        "return_matches"_a = false,
        "Identify the stars of one image (2-D numpy array or file path) and solve its attitude, "
        "as `startrack solve IMAGE` does. database: a startrack.Database or a path. Other "
        "keywords: the solver settings of `startrack solve` by their YAML keys (match_radius_px, "
        "max_stars, ...). Returns a dict: tetra3's keys (RA, Dec, Roll, FOV, RMSE, Matches, Prob, "
        "T_solve, T_extract) and `startrack solve --json`'s (docs/python.md).");

  m.def("solve_from_centroids", &solve_from_centroids, "star_centroids"_a, "size"_a, "database"_a,
        py::kw_only(), "centroid_convention"_a = "tetra3", "flux"_a = py::none(),
        "snr"_a = py::none(), "fwhm_px"_a = py::none(), "sigma_px"_a = py::none(),
        "fov_estimate"_a = py::none(), "fov_max_error"_a = py::none(), "time"_a = py::none(),
        "dut1_s"_a = py::none(), "lon_deg"_a = py::none(), "lat_deg"_a = py::none(),
        "height_m"_a = 0.0, "calibration"_a = py::none(), "return_matches"_a = false,
        "Solve from a star list: star_centroids (N, 2), tetra3's (y, x) from the image corner by "
        "default, brightest first unless flux is given; size = (height, width). The same "
        "identification and attitude as solve_from_image (docs/python.md).");

  py::class_<Monitor>(m, "Monitor",
                      "Live attitudes of startrackd (DDS topic startrack/Attitude): iterate to "
                      "get one dict per sample, the fields of `startrack monitor --json`.")
      .def(py::init([](const std::optional<std::string>& sensor_id, std::optional<double> timeout_s,
                       std::optional<dds_domainid_t> domain) {
             return std::make_unique<Monitor>(sensor_id.value_or(""), timeout_s, domain);
           }),
           "sensor_id"_a = py::none(), py::kw_only(), "timeout_s"_a = py::none(),
           "domain"_a = py::none())
      .def(
          "__iter__", [](Monitor& self) -> Monitor& { return self; },
          py::return_value_policy::reference_internal)
      .def("__next__", &Monitor::next)
      .def("close", &Monitor::close)
      .def(
          "__enter__", [](Monitor& self) -> Monitor& { return self; },
          py::return_value_policy::reference_internal)
      .def("__exit__", [](Monitor& self, const py::args&) { self.close(); })
      .def_property_readonly("closed", &Monitor::closed)
      .def_property_readonly("matched_writers", &Monitor::matched_writers)
      .def_property_readonly("sensor_id", &Monitor::sensor_id);
}
