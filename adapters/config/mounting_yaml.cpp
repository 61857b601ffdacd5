#include "adapters/config/mounting_yaml.hpp"

#include <string>

#include "core/attitude/mounting.hpp"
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

}  // namespace startrack::config
