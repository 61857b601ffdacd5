#include "plugins/aravis/aravis_settings.hpp"

#include <arpa/inet.h>

#include <cmath>
#include <set>
#include <sstream>

#include "core/common/input_error.hpp"

namespace startrack::plugins::aravis {
namespace {

class Reader {
 public:
  Reader(const YAML::Node& section, std::string key_path)
      : section_(section), path_(std::move(key_path)) {}

  std::string key(const std::string& name) const { return path_ + "." + name; }

  YAML::Node get(const std::string& name) const { return section_[name]; }

  std::string text(const YAML::Node& node, const std::string& name) const {
    if (!node.IsScalar()) throw InputError(key(name) + ": expected a text value");
    return node.Scalar();
  }

  double number(const YAML::Node& node, const std::string& name, double min, double max,
                const std::string& unit) const {
    const std::string value = text(node, name);
    double parsed = 0.0;
    try {
      std::size_t used = 0;
      parsed = std::stod(value, &used);
      if (used != value.size()) throw std::invalid_argument(value);
    } catch (const std::exception&) {
      throw_bad_value(key(name), "'" + value + "'", "", "is not a number");
    }
    if (!std::isfinite(parsed) || parsed < min || parsed > max) {
      throw_bad_value(key(name), value, "",
                      "is outside [" + format(min) + ", " + format(max) + "]" +
                          (unit.empty() ? "" : " " + unit));
    }
    return parsed;
  }

  long long integer(const YAML::Node& node, const std::string& name, long long min,
                    long long max) const {
    const std::string value = text(node, name);
    long long parsed = 0;
    try {
      std::size_t used = 0;
      parsed = std::stoll(value, &used);
      if (used != value.size()) throw std::invalid_argument(value);
    } catch (const std::exception&) {
      throw_bad_value(key(name), "'" + value + "'", "", "is not an integer");
    }
    if (parsed < min || parsed > max) {
      throw_bad_value(key(name), value, "",
                      "is outside [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    }
    return parsed;
  }

 private:
  static std::string format(double value) {
    std::ostringstream text;
    text << value;
    return text.str();
  }
  const YAML::Node& section_;
  std::string path_;
};

void check_keys(const YAML::Node& node, const std::set<std::string>& known,
                const std::string& path) {
  for (const auto& item : node) {
    const std::string name = item.first.as<std::string>();
    if (known.count(name) == 0) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw InputError(path + "." + name + ": unknown key (known: " + list + ")");
    }
  }
}

}  // namespace

std::string AravisSettings::camera_name() const {
  if (!address.empty()) return "address " + address;
  if (!device_id.empty()) return "device_id " + device_id;
  return "serial " + serial;
}

AravisSettings parse_aravis_settings(const YAML::Node& section, const SourceContext& context) {
  const std::string& path = context.key_path;
  if (!section || !section.IsMap()) {
    throw InputError(path + ": expected a map with the camera's settings (address, ...)");
  }
  check_keys(
      section,
      {"address", "device_id", "serial", "pixel_format", "width", "height", "offset_x", "offset_y",
       "exposure_s", "gain", "frame_rate_hz", "trigger", "packet_size", "packet_delay_ns",
       "buffers", "frame_timeout_s", "loss_timeout_s", "reconnect_backoff_s", "time"},
      path);
  const Reader r(section, path);
  AravisSettings s;
  int names = 0;
  for (const char* name : {"address", "device_id", "serial"}) {
    if (const auto node = r.get(name)) {
      ++names;
      const std::string value = r.text(node, name);
      if (value.empty()) throw InputError(r.key(name) + ": empty");
      if (std::string(name) == "address") {
        in_addr parsed{};
        if (inet_pton(AF_INET, value.c_str(), &parsed) != 1) {
          throw_bad_value(r.key(name), "'" + value + "'", "", "is not an IPv4 address");
        }
        s.address = value;
      } else if (std::string(name) == "device_id") {
        s.device_id = value;
      } else {
        s.serial = value;
      }
    }
  }
  if (names != 1) {
    throw InputError(path + ": give exactly one of address, device_id or serial (found " +
                     std::to_string(names) + ")");
  }
  if (const auto node = r.get("pixel_format")) {
    s.pixel_format = r.text(node, "pixel_format");
    static const std::set<std::string> known{"Mono8", "Mono12", "Mono16", "Mono12p",
                                             "Mono12Packed"};
    if (known.count(s.pixel_format) == 0) {
      throw_bad_value(path + ".pixel_format", "'" + s.pixel_format + "'", "",
                      "is not supported (Mono8, Mono12, Mono16, Mono12p, Mono12Packed)");
    }
  }
  const auto optional_int = [&](const char* name, long long min, long long max) {
    std::optional<int> value;
    if (const auto node = r.get(name)) value = static_cast<int>(r.integer(node, name, min, max));
    return value;
  };
  s.width = optional_int("width", 1, 65535);
  s.height = optional_int("height", 1, 65535);
  s.offset_x = optional_int("offset_x", 0, 65535);
  s.offset_y = optional_int("offset_y", 0, 65535);
  if (const auto node = r.get("exposure_s"))
    s.exposure_s = r.number(node, "exposure_s", 1e-7, 100.0, "s");
  if (const auto node = r.get("gain")) s.gain = r.number(node, "gain", -100.0, 100.0, "");
  if (const auto node = r.get("frame_rate_hz")) {
    s.frame_rate_hz = r.number(node, "frame_rate_hz", 1e-3, 10000.0, "Hz");
  }
  if (const auto node = r.get("trigger")) {
    const std::string value = r.text(node, "trigger");
    if (value == "free-run") {
      s.trigger = TriggerMode::kFreeRun;
    } else if (value == "software") {
      s.trigger = TriggerMode::kSoftware;
    } else {
      throw_bad_value(path + ".trigger", "'" + value + "'", "", "is neither free-run nor software");
    }
  }
  if (const auto node = r.get("packet_size")) {
    s.packet_size = static_cast<int>(r.integer(node, "packet_size", 576, 65500));
  }
  if (const auto node = r.get("packet_delay_ns")) {
    s.packet_delay_ns = r.integer(node, "packet_delay_ns", 0, 1000000000);
  }
  if (const auto node = r.get("buffers"))
    s.buffers = static_cast<int>(r.integer(node, "buffers", 2, 1024));
  if (const auto node = r.get("frame_timeout_s")) {
    s.frame_timeout_s = r.number(node, "frame_timeout_s", 0.001, 60.0, "s");
  }
  if (const auto node = r.get("loss_timeout_s")) {
    s.loss_timeout_s = r.number(node, "loss_timeout_s", 0.1, 3600.0, "s");
  }
  if (const auto node = r.get("reconnect_backoff_s")) {
    const std::string sub = path + ".reconnect_backoff_s";
    if (!node.IsMap()) throw InputError(sub + ": expected a map {initial: S, max: S}");
    check_keys(node, {"initial", "max"}, sub);
    const Reader rb(node, sub);
    if (const auto v = node["initial"])
      s.reconnect_initial_s = rb.number(v, "initial", 0.01, 3600.0, "s");
    if (const auto v = node["max"]) s.reconnect_max_s = rb.number(v, "max", 0.01, 3600.0, "s");
    if (s.reconnect_max_s < s.reconnect_initial_s) {
      throw_bad_value(
          sub + ".max", s.reconnect_max_s, "",
          "s is below the initial back-off " + std::to_string(s.reconnect_initial_s) + " s");
    }
  }
  if (const auto node = r.get("time")) {
    const std::string sub = path + ".time";
    if (!node.IsMap()) throw InputError(sub + ": expected a map {mode: auto|ptp|host, ...}");
    check_keys(node, {"mode", "transfer_delay_s", "host_sigma_s"}, sub);
    const Reader rt(node, sub);
    if (const auto v = node["mode"]) {
      const std::string mode = rt.text(v, "mode");
      if (mode == "auto") {
        s.time_mode = TimeMode::kAuto;
      } else if (mode == "ptp") {
        s.time_mode = TimeMode::kPtp;
      } else if (mode == "host") {
        s.time_mode = TimeMode::kHost;
      } else {
        throw_bad_value(sub + ".mode", "'" + mode + "'", "", "is none of auto, ptp, host");
      }
    }
    if (const auto v = node["transfer_delay_s"]) {
      s.transfer_delay_s = rt.number(v, "transfer_delay_s", 0.0, 10.0, "s");
    }
    if (const auto v = node["host_sigma_s"])
      s.host_time_sigma_s = rt.number(v, "host_sigma_s", 0.0, 10.0, "s");
  }
  if (s.frame_rate_hz && s.loss_timeout_s * *s.frame_rate_hz < 2.0) {
    throw_bad_value(
        path + ".loss_timeout_s", s.loss_timeout_s, "",
        "s is shorter than two frame periods at frame_rate_hz " + std::to_string(*s.frame_rate_hz));
  }
  return s;
}

}  // namespace startrack::plugins::aravis
