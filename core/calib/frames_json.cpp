#include "core/calib/frames_json.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>

#include "core/astro/time_scales.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::calib {

nlohmann::json frame_to_json(const CalibrationFrame& f) {
  nlohmann::json jf;
  jf["name"] = f.name;
  jf["reference_frame"] = to_string(f.reference_frame);
  if (f.utc) jf["utc"] = astro::format_utc_iso8601(*f.utc, 3);
  jf["dut1_s"] = f.dut1_s;
  if (f.site) {
    jf["site"] = {{"longitude_deg", rad_to_deg(f.site->longitude_rad)},
                  {"latitude_deg", rad_to_deg(f.site->latitude_rad)},
                  {"height_m", f.site->height_m}};
  }
  if (f.weather) {
    jf["weather"] = {{"pressure_hpa", f.weather->pressure_hpa},
                     {"temperature_c", f.weather->temperature_c},
                     {"relative_humidity", f.weather->relative_humidity},
                     {"wavelength_um", f.weather->wavelength_um}};
  }
  if (f.local_era_rad) jf["local_era_deg"] = rad_to_deg(*f.local_era_rad);
  if (f.ned_from_base) {
    nlohmann::json rows = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) {
      rows.push_back(
          {(*f.ned_from_base)(r, 0), (*f.ned_from_base)(r, 1), (*f.ned_from_base)(r, 2)});
    }
    jf["ned_from_base"] = rows;
  }
  if (f.base_covariance_rad2) {
    nlohmann::json rows = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) {
      rows.push_back({(*f.base_covariance_rad2)(r, 0), (*f.base_covariance_rad2)(r, 1),
                      (*f.base_covariance_rad2)(r, 2)});
    }
    jf["base_covariance_rad2"] = rows;
  }
  if (f.base_rate_rad_s) {
    jf["base_rate_deg_s"] = {rad_to_deg(f.base_rate_rad_s->x()), rad_to_deg(f.base_rate_rad_s->y()),
                             rad_to_deg(f.base_rate_rad_s->z())};
  }
  nlohmann::json stars = nlohmann::json::array();
  for (const MatchedStar& s : f.stars) {
    stars.push_back(
        {{"id", s.catalog_id},
         {"vmag", s.vmag},
         {"x_px", s.x_px},
         {"y_px", s.y_px},
         {"sigma_px", s.sigma_px},
         {"reference", {s.reference_unit.x(), s.reference_unit.y(), s.reference_unit.z()}}});
  }
  jf["stars"] = stars;
  return jf;
}

nlohmann::json to_json(const FramesDocument& d) {
  nlohmann::json j;
  j["format"] = "startrack-calibration-frames";
  j["version"] = 1;
  j["geometry"] = {{"width_px", d.geometry.width_px},
                   {"height_px", d.geometry.height_px},
                   {"focal_length_px", d.geometry.focal_length_px}};
  if (d.initial_model) {
    j["initial_model"] = {{"type", d.initial_model->name()},
                          {"params", std::vector<double>(d.initial_model->params().begin(),
                                                         d.initial_model->params().end())}};
  }
  nlohmann::json frames = nlohmann::json::array();
  for (const CalibrationFrame& f : d.frames) frames.push_back(frame_to_json(f));
  j["frames"] = frames;
  return j;
}

FramesDocument frames_document_from_json(const nlohmann::json& j, const std::string& source) {
  FramesDocument d;
  std::string where = source;
  try {
    if (j.value("format", "") != "startrack-calibration-frames") {
      throw InputError(source +
                       ": not a calibration-frames document (\"format\" is not "
                       "\"startrack-calibration-frames\")");
    }
    d.geometry = {j.at("geometry").at("width_px").get<int>(),
                  j.at("geometry").at("height_px").get<int>(),
                  j.at("geometry").at("focal_length_px").get<double>()};
    if (j.contains("initial_model")) {
      const auto& m = j["initial_model"];
      d.initial_model = SensorModel(sensor_model_type_from_string(m.at("type").get<std::string>(),
                                                                  source + " initial_model.type"),
                                    d.geometry, m.at("params").get<std::vector<double>>(),
                                    source + " initial_model");
    }
    const auto& frames = j.at("frames");
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const auto& jf = frames[k];
      CalibrationFrame f;
      f.name = jf.value("name", source + " frame " + std::to_string(k));
      where = source + " frame " + std::to_string(k) + " (" + f.name + ")";
      f.reference_frame =
          reference_frame_from_string(jf.at("reference_frame").get<std::string>(), where);
      if (jf.contains("utc"))
        f.utc = astro::parse_utc_iso8601(jf["utc"].get<std::string>(), where + " utc");
      f.dut1_s = jf.value("dut1_s", 0.0);
      if (jf.contains("site")) {
        f.site = astro::make_site_deg(jf["site"].at("longitude_deg").get<double>(),
                                      jf["site"].at("latitude_deg").get<double>(),
                                      jf["site"].value("height_m", 0.0), where + " site");
      }
      if (jf.contains("weather")) {
        const auto& w = jf["weather"];
        f.weather =
            astro::Weather{w.value("pressure_hpa", 0.0), w.value("temperature_c", 10.0),
                           w.value("relative_humidity", 0.5), w.value("wavelength_um", 0.55)};
        astro::validate_weather(*f.weather, where + " weather");
      }
      if (jf.contains("local_era_deg"))
        f.local_era_rad = deg_to_rad(jf["local_era_deg"].get<double>());
      if (jf.contains("ned_from_base")) {
        Eigen::Matrix3d r;
        for (int a = 0; a < 3; ++a) {
          for (int b = 0; b < 3; ++b) {
            r(a, b) = jf["ned_from_base"]
                          .at(static_cast<std::size_t>(a))
                          .at(static_cast<std::size_t>(b))
                          .get<double>();
          }
        }
        f.ned_from_base = r;
      }
      if (jf.contains("base_covariance_rad2")) {
        Eigen::Matrix3d c;
        for (int a = 0; a < 3; ++a) {
          for (int b = 0; b < 3; ++b) {
            c(a, b) = jf["base_covariance_rad2"]
                          .at(static_cast<std::size_t>(a))
                          .at(static_cast<std::size_t>(b))
                          .get<double>();
          }
        }
        if (!c.allFinite() || !c.isApprox(c.transpose(), 1e-9) ||
            c.selfadjointView<Eigen::Lower>().eigenvalues().minCoeff() < 0.0) {
          throw InputError(where +
                           ": base_covariance_rad2 is not a symmetric positive "
                           "semi-definite 3x3 matrix");
        }
        f.base_covariance_rad2 = c;
      }
      if (jf.contains("base_rate_deg_s")) {
        const auto v = jf["base_rate_deg_s"].get<std::vector<double>>();
        if (v.size() != 3 || !std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) {
          throw InputError(where + ": base_rate_deg_s must be three finite numbers");
        }
        f.base_rate_rad_s = Eigen::Vector3d(deg_to_rad(v[0]), deg_to_rad(v[1]), deg_to_rad(v[2]));
      }
      for (const auto& js : jf.at("stars")) {
        MatchedStar s;
        s.catalog_id = js.value("id", 0u);
        s.vmag = js.value("vmag", 0.0);
        s.x_px = js.at("x_px").get<double>();
        s.y_px = js.at("y_px").get<double>();
        s.sigma_px = js.value("sigma_px", 0.1);
        const auto r = js.at("reference").get<std::vector<double>>();
        if (r.size() != 3) throw InputError(where + ": a star's reference is not a 3-vector");
        s.reference_unit = Eigen::Vector3d(r[0], r[1], r[2]);
        f.stars.push_back(s);
      }
      validate_frame(f);
      d.frames.push_back(std::move(f));
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where + ": " + e.what());
  }
  return d;
}

}  // namespace startrack::calib
