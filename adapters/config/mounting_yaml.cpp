#include "adapters/config/mounting_yaml.hpp"

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "core/attitude/mounting.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::config {

Eigen::Matrix3d read_mounting(MapReader& r) {
  r.allow({"boresight_elevation_deg", "boresight_azimuth_deg", "rotation_deg", "base_from_head"});
  const bool angles =
      r.has("boresight_elevation_deg") || r.has("boresight_azimuth_deg") || r.has("rotation_deg");
  if (r.has("base_from_head")) {
    if (angles) {
      r.fail("base_from_head",
             "is given together with mounting angles: give either the angles or the matrix");
    }
    const YAML::Node rows = r.node("base_from_head");
    const auto bad_shape = [&] {
      r.fail("base_from_head", "must be a 3x3 matrix: three rows of three numbers");
    };
    if (!rows.IsSequence() || rows.size() != 3) bad_shape();
    Eigen::Matrix3d m;
    for (int i = 0; i < 3; ++i) {
      const YAML::Node row = rows[static_cast<std::size_t>(i)];
      if (!row.IsSequence() || row.size() != 3) bad_shape();
      for (int j = 0; j < 3; ++j) {
        const YAML::Node cell = row[static_cast<std::size_t>(j)];
        const auto value = cell.IsScalar() ? parse_real(cell.Scalar()) : std::nullopt;
        if (!value) {
          r.fail("base_from_head", "row " + std::to_string(i + 1) + " column " +
                                       std::to_string(j + 1) + " is not a finite number");
        }
        m(i, j) = *value;
      }
    }
    r.finish();
    const std::string defect = frames::rotation_defect(m);
    if (!defect.empty()) r.fail("base_from_head", defect);
    return frames::checked_rotation(m, r.path_of("base_from_head"));
  }
  frames::MountingAngles a;
  a.boresight_elevation_rad = deg_to_rad(
      r.real("boresight_elevation_deg", Bounds::closed(-90.0, 90.0), "deg").value_or(90.0));
  a.boresight_azimuth_rad =
      deg_to_rad(r.real("boresight_azimuth_deg", Bounds::any(), "deg").value_or(0.0));
  a.rotation_rad = deg_to_rad(r.real("rotation_deg", Bounds::any(), "deg").value_or(0.0));
  r.finish();
  return frames::base_from_head_of(a, r.where());
}

Eigen::Matrix3d read_mounting_option(const std::string& text, const std::string& flag) {
  if (text.find(',') != std::string::npos) {
    std::vector<double> v;
    std::size_t start = 0;
    while (start <= text.size()) {
      const std::size_t comma = std::min(text.find(',', start), text.size());
      const auto value = parse_real(text.substr(start, comma - start));
      if (!value) {
        throw_bad_value(flag, '"' + text + '"', "the command line",
                        "is not ELEV,AZ,ROT: three finite numbers, degrees");
      }
      v.push_back(*value);
      start = comma + 1;
    }
    if (v.size() != 3) {
      throw_bad_value(flag, '"' + text + '"', "the command line",
                      "is not ELEV,AZ,ROT: three numbers (boresight elevation, azimuth and "
                      "rotation about it, degrees)");
    }
    frames::MountingAngles a;
    a.boresight_elevation_rad = deg_to_rad(v[0]);
    a.boresight_azimuth_rad = deg_to_rad(v[1]);
    a.rotation_rad = deg_to_rad(v[2]);
    return frames::base_from_head_of(a, flag + " " + text);
  }
  const std::filesystem::path file(text);
  const YAML::Node root = load_yaml_file(file);
  if (!root.IsMap() || !root["mounting"]) {
    throw InputError(flag + " " + text + ": the file has no `mounting` section");
  }
  const std::filesystem::path absolute = std::filesystem::absolute(file).lexically_normal();
  MapReader r(root, "", Origin{file.string(), absolute.parent_path()});
  MapReader mounting = r.map("mounting");
  return read_mounting(mounting);
}

}  // namespace startrack::config
