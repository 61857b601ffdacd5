#include "adapters/ins_file/ins_file.hpp"

#include <charconv>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/astro/posix_time.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::ins_file {
namespace {

using nlohmann::json;

double number_of(const json& j, const char* key, const std::string& where) {
  if (!j.contains(key) || !j[key].is_number())
    throw InputError(where + ": needs a number \"" + key + "\"");
  return j[key].get<double>();
}

Eigen::Quaterniond quaternion_of(double w, double x, double y, double z) {
  return Eigen::Quaterniond(w, x, y, z);  // not normalised: the series judges the norm
}

Eigen::Quaterniond quaternion_of_angles(double heading_deg, double pitch_deg, double roll_deg) {
  return Eigen::Quaterniond(frames::ned_from_base_of(
      {deg_to_rad(heading_deg), deg_to_rad(pitch_deg), deg_to_rad(roll_deg)}));
}

double parse_number(const std::string& text, const std::string& column, const std::string& where) {
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  while (begin < end && (*begin == ' ' || *begin == '\t')) ++begin;
  while (end > begin && (end[-1] == ' ' || end[-1] == '\t' || end[-1] == '\r')) --end;
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || ptr != end || begin == end)
    throw InputError(where + ": column " + column + " value '" + text + "' is not a number");
  return value;
}

std::int64_t parse_ns(const std::string& text, const std::string& where) {
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  while (begin < end && (*begin == ' ' || *begin == '\t')) ++begin;
  while (end > begin && (end[-1] == ' ' || end[-1] == '\t' || end[-1] == '\r')) --end;
  std::int64_t value = 0;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || ptr != end || begin == end)
    throw InputError(where + ": column utc_ns value '" + text + "' is not an integer (ns)");
  return value;
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

std::string trimmed(std::string s) {
  const auto b = s.find_first_not_of(" \t\r");
  const auto e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

class CsvColumns {
 public:
  CsvColumns(const std::string& header, const std::string& where) {
    const std::vector<std::string> names = split_csv(header);
    for (std::size_t i = 0; i < names.size(); ++i) index_[trimmed(names[i])] = i;
    if (!has("utc") && !has("utc_ns"))
      throw InputError(where + ": the CSV header names no time column (utc or utc_ns)");
    quaternion_ = has("qw") && has("qx") && has("qy") && has("qz");
    if (!quaternion_ && !(has("heading_deg") && has("pitch_deg") && has("roll_deg")))
      throw InputError(where +
                       ": the CSV header names no attitude (qw,qx,qy,qz or "
                       "heading_deg,pitch_deg,roll_deg)");
    if (!(has("sigma_x_deg") && has("sigma_y_deg") && has("sigma_z_deg")))
      throw InputError(where + ": the CSV header names no sigma_x_deg,sigma_y_deg,sigma_z_deg");
  }

  attitude::BaseAttitudeSample sample(const std::string& line, const std::string& where,
                                      const std::string& default_source) const {
    const std::vector<std::string> f = split_csv(line);
    auto field = [&](const char* name) -> const std::string& {
      const std::size_t i = index_.at(name);
      if (i >= f.size()) throw InputError(where + ": no value in column " + name);
      return f[i];
    };
    auto num = [&](const char* name) { return parse_number(field(name), name, where); };
    attitude::BaseAttitudeSample s;
    s.utc_ns = has("utc_ns") ? parse_ns(field("utc_ns"), where)
                             : astro::posix_ns_from_iso8601(trimmed(field("utc")), where);
    s.q_ned_from_base =
        quaternion_ ? quaternion_of(num("qw"), num("qx"), num("qy"), num("qz"))
                    : quaternion_of_angles(num("heading_deg"), num("pitch_deg"), num("roll_deg"));
    s.sigma_rad = Eigen::Vector3d(deg_to_rad(num("sigma_x_deg")), deg_to_rad(num("sigma_y_deg")),
                                  deg_to_rad(num("sigma_z_deg")));
    s.source = has("source") ? trimmed(field("source")) : default_source;
    if (s.source.empty()) s.source = default_source;
    return s;
  }

 private:
  bool has(const char* name) const { return index_.count(name) != 0; }
  std::map<std::string, std::size_t> index_;
  bool quaternion_ = false;
};

}  // namespace

attitude::BaseAttitudeSample ins_sample_of_json_line(const std::string& line,
                                                     const std::string& where,
                                                     const std::string& default_source) {
  json j;
  try {
    j = json::parse(line);
  } catch (const json::exception& e) {
    throw InputError(where + ": not JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw InputError(where + ": not a JSON object");
  attitude::BaseAttitudeSample s;
  if (j.contains("utc_ns")) {
    if (!j["utc_ns"].is_number_integer())
      throw InputError(where + ": \"utc_ns\" must be an integer (POSIX ns)");
    s.utc_ns = j["utc_ns"].get<std::int64_t>();
  } else if (j.contains("utc") && j["utc"].is_string()) {
    s.utc_ns = astro::posix_ns_from_iso8601(j["utc"].get<std::string>(), where);
  } else {
    throw InputError(where + ": needs \"utc_ns\" (POSIX ns) or \"utc\" (ISO 8601)");
  }
  if (j.contains("q_ned_from_base")) {
    const json& q = j["q_ned_from_base"];
    if (!q.is_array() || q.size() != 4 || !q[0].is_number() || !q[1].is_number() ||
        !q[2].is_number() || !q[3].is_number())
      throw InputError(where + ": \"q_ned_from_base\" must be [w, x, y, z] numbers");
    s.q_ned_from_base = quaternion_of(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(),
                                      q[3].get<double>());
  } else if (j.contains("heading_deg")) {
    s.q_ned_from_base =
        quaternion_of_angles(number_of(j, "heading_deg", where), number_of(j, "pitch_deg", where),
                             number_of(j, "roll_deg", where));
  } else {
    throw InputError(where +
                     ": needs \"q_ned_from_base\" or \"heading_deg\", \"pitch_deg\", \"roll_deg\"");
  }
  const json* sigma = j.contains("sigma_deg") ? &j["sigma_deg"] : nullptr;
  if (sigma == nullptr || !sigma->is_array() || sigma->size() != 3 || !(*sigma)[0].is_number() ||
      !(*sigma)[1].is_number() || !(*sigma)[2].is_number())
    throw InputError(where + ": needs \"sigma_deg\": [x, y, z] numbers (about base x, y, z)");
  s.sigma_rad =
      Eigen::Vector3d(deg_to_rad((*sigma)[0].get<double>()), deg_to_rad((*sigma)[1].get<double>()),
                      deg_to_rad((*sigma)[2].get<double>()));
  s.source = j.contains("source") && j["source"].is_string() ? j["source"].get<std::string>()
                                                             : default_source;
  return s;
}

std::vector<attitude::BaseAttitudeSample> read_ins_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError("INS file " + path.string() + " cannot be read");
  const std::string default_source = path.filename().string();
  std::vector<attitude::BaseAttitudeSample> samples;
  std::optional<CsvColumns> csv;
  bool json_lines = false;
  bool first = true;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string text = trimmed(line);
    if (text.empty() || text.front() == '#') continue;
    const std::string where = path.string() + ":" + std::to_string(number);
    if (first) {
      first = false;
      json_lines = text.front() == '{';
      if (!json_lines) {
        csv.emplace(text, where);
        continue;
      }
    }
    samples.push_back(json_lines ? ins_sample_of_json_line(text, where, default_source)
                                 : csv->sample(text, where, default_source));
  }
  if (in.bad()) throw InputError("INS file " + path.string() + " cannot be read");
  return samples;
}

void write_ins_file(const std::filesystem::path& path, const std::vector<InsRecord>& records) {
  const std::filesystem::path temporary = path.string() + ".tmp";
  {
    std::ofstream out(temporary);
    if (!out) throw InputError("INS file " + temporary.string() + " cannot be written");
    for (const InsRecord& r : records) {
      const Eigen::Quaterniond& q = r.sample.q_ned_from_base;
      json j;
      j["utc_ns"] = r.sample.utc_ns;
      j["utc"] = astro::format_utc_posix_ns(r.sample.utc_ns, 9);
      j["q_ned_from_base"] = {q.w(), q.x(), q.y(), q.z()};
      j["sigma_deg"] = {rad_to_deg(r.sample.sigma_rad.x()), rad_to_deg(r.sample.sigma_rad.y()),
                        rad_to_deg(r.sample.sigma_rad.z())};
      j["source"] = r.sample.source;
      if (r.truth)
        j["truth"] = {{"heading_deg", rad_to_deg(r.truth->yaw_rad)},
                      {"pitch_deg", rad_to_deg(r.truth->pitch_rad)},
                      {"roll_deg", rad_to_deg(r.truth->roll_rad)}};
      out << j.dump() << '\n';
    }
    if (!out) throw InputError("INS file " + temporary.string() + " cannot be written");
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) throw InputError("INS file " + path.string() + ": " + error.message());
}

}  // namespace startrack::ins_file
