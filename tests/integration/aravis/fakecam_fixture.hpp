#pragma once
// Shared set-up of the aravis integration tests: an in-process fake GigE camera on
// 127.0.0.1 (tools/fakecam) and the aravis source's configuration for it.

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include <yaml-cpp/yaml.h>

#include "plugins/aravis/aravis_source.hpp"
#include "tools/fakecam/fake_camera.hpp"
#include "tools/fakecam/scene_renderer.hpp"

namespace startrack::test {

inline fakecam::FakeCameraOptions small_camera(const std::string& pixel_format = "Mono16") {
  fakecam::FakeCameraOptions options;
  options.address = "127.0.0.1";
  options.serial = "ST-TEST";
  options.sensor_width = 320;
  options.sensor_height = 240;
  options.pixel_format = pixel_format;
  options.frame_rate_hz = 20.0;
  options.exposure_s = 0.01;
  options.history_frames = 64;
  return options;
}

inline std::unique_ptr<fakecam::FakeCamera> start_camera(fakecam::FakeCameraOptions options) {
  return std::make_unique<fakecam::FakeCamera>(std::move(options),
                                               fakecam::make_test_pattern(0.05));
}

inline YAML::Node camera_section(const std::string& extra_yaml = "") {
  YAML::Node node = YAML::Load(
      "address: 127.0.0.1\n"
      "buffers: 8\n"
      "loss_timeout_s: 1.0\n"
      "reconnect_backoff_s: {initial: 0.2, max: 1.0}\n" +
      extra_yaml);
  return node;
}

inline plugins::SourceContext context() {
  return {"source.aravis", "", "", ""};
}

// The first frame within `timeout` (polling next_frame in 100 ms calls).
inline std::optional<plugins::Frame> wait_frame(plugins::FrameSource& source,
                                                std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (auto frame = source.next_frame(std::chrono::milliseconds(100))) return frame;
  }
  return std::nullopt;
}

}  // namespace startrack::test
