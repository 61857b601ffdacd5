#pragma once
// The configuration section of the 'aravis' frame source (docs/camera.md), parsed and
// checked without touching the network.

#include <cstdint>
#include <optional>
#include <string>

#include <yaml-cpp/yaml.h>

#include "adapters/config/yaml_reader.hpp"
#include "plugins/frame_source.hpp"
#include "plugins/section_reader.hpp"

namespace startrack::plugins::aravis {

enum class TriggerMode { kFreeRun, kSoftware };
enum class TimeMode { kAuto, kPtp, kHost };

struct AravisSettings {
  // Exactly one of the three. address: opened directly (no discovery); device_id and
  // serial: Aravis' device list (a discovery broadcast on every interface).
  std::string address;
  std::string device_id;
  std::string serial;
  std::string pixel_format = "Mono16";  // Mono8, Mono12, Mono16, Mono12p, Mono12Packed
  std::optional<int> width, height, offset_x, offset_y;  // pixels; unset: keep the camera's
  std::optional<double> exposure_s;
  std::optional<double> gain;           // the camera's Gain feature (dB in SFNC)
  std::optional<double> frame_rate_hz;  // free-run rate, or the software trigger rate
  TriggerMode trigger = TriggerMode::kFreeRun;
  std::optional<int> packet_size;               // bytes of a GVSP packet (GevSCPSPacketSize)
  std::optional<std::int64_t> packet_delay_ns;  // inter-packet delay (GevSCPD)
  int buffers = 8;                              // stream buffer pool
  double frame_timeout_s = 0.2;      // a frame's missing packets are waited for this long
  double loss_timeout_s = 3.0;       // no buffer for this long: the camera is lost
  double reconnect_initial_s = 0.5;  // back-off: initial, doubling up to max
  double reconnect_max_s = 8.0;
  TimeMode time_mode = TimeMode::kAuto;
  double transfer_delay_s = 0.0;     // host mode: receive time - end of exposure
  double host_time_sigma_s = 0.005;  // host mode: 1-sigma of the corrected time

  std::string camera_name() const;  // the address, device id or serial, for messages
};

// Throws InputError naming the key path, the bad value, the file and line
// (adapters/config/yaml_reader.hpp), for unknown keys, wrong types, out-of-range values and a
// missing or ambiguous camera name.
AravisSettings parse_aravis_settings(config::MapReader r, const SourceContext& context);
// The same through section_reader(section, context).
AravisSettings parse_aravis_settings(const YAML::Node& section, const SourceContext& context);

}  // namespace startrack::plugins::aravis
