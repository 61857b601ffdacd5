#include "plugins/sim/truth_lines.hpp"

#include "core/astro/posix_time.hpp"
#include "core/attitude/frames.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::plugins {

nlohmann::json truth_line(const sim::SequenceFrame& frame, std::uint64_t source_sequence) {
  nlohmann::json line;
  line["source_sequence"] = source_sequence;
  line["utc"] = astro::format_utc_posix_ns(frame.utc_mid_exposure_ns, 9);
  line["utc_posix_ns"] = frame.utc_mid_exposure_ns;
  const auto q = frames::scalar_first(frames::attitude_quaternion(frame.base_from_icrs));
  line["q_base_from_icrs"] = {q[0], q[1], q[2], q[3]};
  line["ra_deg"] = rad_to_deg(frame.pointing.ra_rad);
  line["dec_deg"] = rad_to_deg(frame.pointing.dec_rad);
  line["roll_deg"] = rad_to_deg(frame.pointing.roll_rad);
  if (frame.base_angles) {
    line["yaw_deg"] = rad_to_deg(frame.base_angles->yaw_rad);
    line["pitch_deg"] = rad_to_deg(frame.base_angles->pitch_rad);
    line["roll_base_deg"] = rad_to_deg(frame.base_angles->roll_rad);
  }
  line["stars_rendered"] = frame.stars_rendered;
  line["exposure_s"] = frame.exposure_s;
  line["gain_factor"] = frame.gain_factor;
  line["place"] = sim::to_string(frame.scene.place);
  return line;
}

TruthLineWriter::TruthLineWriter(const std::filesystem::path& path)
    : path_(path), out_(path, std::ios::out | std::ios::trunc) {
  if (!out_) throw InputError("truth file " + path.string() + " cannot be created");
}

void TruthLineWriter::write(const sim::SequenceFrame& frame, std::uint64_t source_sequence) {
  out_ << truth_line(frame, source_sequence).dump() << '\n';
  out_.flush();
  if (!out_) throw InputError("truth file " + path_.string() + ": write failed");
}

}  // namespace startrack::plugins
