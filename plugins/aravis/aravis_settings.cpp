#include "plugins/aravis/aravis_settings.hpp"

#include <arpa/inet.h>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/common/input_error.hpp"

namespace startrack::plugins::aravis {

using config::Bounds;
using config::MapReader;

std::string AravisSettings::camera_name() const {
  if (!address.empty()) return "address " + address;
  if (!device_id.empty()) return "device_id " + device_id;
  return "serial " + serial;
}

namespace {

// Exactly one of address, device_id and serial.
void read_camera_name(MapReader& r, AravisSettings& s) {
  int names = 0;
  for (const char* name : {"address", "device_id", "serial"}) {
    const std::optional<std::string> value = r.text(name);
    if (!value) continue;
    ++names;
    if (value->empty()) r.fail(name, "is empty");
    if (std::string_view(name) == "address") {
      in_addr parsed{};
      if (inet_pton(AF_INET, value->c_str(), &parsed) != 1) r.fail(name, "is not an IPv4 address");
      s.address = *value;
    } else if (std::string_view(name) == "device_id") {
      s.device_id = *value;
    } else {
      s.serial = *value;
    }
  }
  if (names != 1) {
    r.fail_here("must give exactly one of address, device_id or serial (found " +
                std::to_string(names) + ")");
  }
}

void read_back_off(MapReader rb, AravisSettings& s) {
  rb.allow({"initial", "max"});
  s.reconnect_initial_s =
      rb.real("initial", Bounds::closed(0.01, 3600.0), "s").value_or(s.reconnect_initial_s);
  s.reconnect_max_s = rb.real("max", Bounds::closed(0.01, 3600.0), "s").value_or(s.reconnect_max_s);
  if (s.reconnect_max_s < s.reconnect_initial_s) {
    rb.fail(rb.has("max") ? "max" : "initial",
            "leaves the maximum back-off " + config::number_text(s.reconnect_max_s) +
                " s below the initial " + config::number_text(s.reconnect_initial_s) + " s");
  }
}

void read_time(MapReader rt, AravisSettings& s) {
  rt.allow({"mode", "transfer_delay_s", "host_sigma_s"});
  s.time_mode =
      rt.enumeration<TimeMode>(
            "mode", {{"auto", TimeMode::kAuto}, {"ptp", TimeMode::kPtp}, {"host", TimeMode::kHost}})
          .value_or(s.time_mode);
  s.transfer_delay_s =
      rt.real("transfer_delay_s", Bounds::closed(0.0, 10.0), "s").value_or(s.transfer_delay_s);
  s.host_time_sigma_s =
      rt.real("host_sigma_s", Bounds::closed(0.0, 10.0), "s").value_or(s.host_time_sigma_s);
}

}  // namespace

AravisSettings parse_aravis_settings(config::MapReader r, const SourceContext&) {
  r.allow({"address", "device_id", "serial", "pixel_format", "width", "height", "offset_x",
           "offset_y", "exposure_s", "gain", "frame_rate_hz", "trigger", "packet_size",
           "packet_delay_ns", "buffers", "frame_timeout_s", "loss_timeout_s", "reconnect_backoff_s",
           "time"});
  AravisSettings s;
  read_camera_name(r, s);
  const std::vector<std::string> formats = {"Mono8", "Mono12", "Mono16", "Mono12p", "Mono12Packed"};
  if (const auto format = r.choice("pixel_format", formats)) s.pixel_format = formats[*format];
  const auto optional_int = [&](const char* name, int lo, int hi) -> std::optional<int> {
    const std::optional<long long> value = r.integer(name, lo, hi);
    if (!value) return std::nullopt;
    return static_cast<int>(*value);
  };
  s.width = optional_int("width", 1, 65535);
  s.height = optional_int("height", 1, 65535);
  s.offset_x = optional_int("offset_x", 0, 65535);
  s.offset_y = optional_int("offset_y", 0, 65535);
  s.exposure_s = r.real("exposure_s", Bounds::closed(1e-7, 100.0), "s");
  s.gain = r.real("gain", Bounds::closed(-100.0, 100.0));
  s.frame_rate_hz = r.real("frame_rate_hz", Bounds::closed(1e-3, 10000.0), "Hz");
  s.trigger = r.enumeration<TriggerMode>("trigger", {{"free-run", TriggerMode::kFreeRun},
                                                     {"software", TriggerMode::kSoftware}})
                  .value_or(s.trigger);
  s.packet_size = optional_int("packet_size", 576, 65500);
  s.packet_delay_ns = r.integer("packet_delay_ns", 0, 1000000000);
  s.buffers = optional_int("buffers", 2, 1024).value_or(s.buffers);
  s.frame_timeout_s =
      r.real("frame_timeout_s", Bounds::closed(0.001, 60.0), "s").value_or(s.frame_timeout_s);
  s.loss_timeout_s =
      r.real("loss_timeout_s", Bounds::closed(0.1, 3600.0), "s").value_or(s.loss_timeout_s);
  if (r.has("reconnect_backoff_s")) read_back_off(r.map("reconnect_backoff_s"), s);
  if (r.has("time")) read_time(r.map("time"), s);
  if (s.frame_rate_hz && s.loss_timeout_s * *s.frame_rate_hz < 2.0) {
    r.fail("loss_timeout_s", "s is shorter than two frame periods at frame_rate_hz " +
                                 config::number_text(*s.frame_rate_hz) + " Hz");
  }
  return s;
}

AravisSettings parse_aravis_settings(const YAML::Node& section, const SourceContext& context) {
  return parse_aravis_settings(section_reader(section, context), context);
}

}  // namespace startrack::plugins::aravis
