// plugins/aravis settings: parsed without any network; every error names the key path, the
// value, the configuration file and line; unknown keys are refused in every section.
#include "plugins/aravis/aravis_settings.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/common/input_error.hpp"

namespace startrack::plugins::aravis {
namespace {

const SourceContext kContext{"source.aravis", "", "", "startrackd.yaml"};

std::string error_of(const std::string& yaml) {
  try {
    (void)parse_aravis_settings(YAML::Load(yaml), kContext);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

void expect_error(const std::string& yaml, const std::vector<std::string>& parts) {
  const std::string message = error_of(yaml);
  for (const auto& part : parts) {
    EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
  }
}

TEST(AravisSettings, ParsesEveryKey) {
  const AravisSettings s = parse_aravis_settings(
      YAML::Load("address: 192.168.1.20\npixel_format: Mono12\nwidth: 1024\nheight: 768\n"
                 "offset_x: 8\noffset_y: 4\nexposure_s: 0.05\ngain: 3\nframe_rate_hz: 5\n"
                 "trigger: software\npacket_size: 8192\npacket_delay_ns: 2000\nbuffers: 16\n"
                 "frame_timeout_s: 0.5\nloss_timeout_s: 2\n"
                 "reconnect_backoff_s: {initial: 1, max: 4}\n"
                 "time: {mode: host, transfer_delay_s: 0.01, host_sigma_s: 0.002}\n"),
      kContext);
  EXPECT_EQ(s.address, "192.168.1.20");
  EXPECT_EQ(s.pixel_format, "Mono12");
  EXPECT_EQ(s.width, 1024);
  EXPECT_EQ(s.offset_y, 4);
  EXPECT_EQ(s.exposure_s, 0.05);
  EXPECT_EQ(s.gain, 3.0);
  EXPECT_EQ(s.frame_rate_hz, 5.0);
  EXPECT_EQ(s.trigger, TriggerMode::kSoftware);
  EXPECT_EQ(s.packet_size, 8192);
  EXPECT_EQ(s.packet_delay_ns, 2000);
  EXPECT_EQ(s.buffers, 16);
  EXPECT_EQ(s.frame_timeout_s, 0.5);
  EXPECT_EQ(s.loss_timeout_s, 2.0);
  EXPECT_EQ(s.reconnect_initial_s, 1.0);
  EXPECT_EQ(s.reconnect_max_s, 4.0);
  EXPECT_EQ(s.time_mode, TimeMode::kHost);
  EXPECT_EQ(s.transfer_delay_s, 0.01);
  EXPECT_EQ(s.host_time_sigma_s, 0.002);
  const AravisSettings d = parse_aravis_settings(YAML::Load("serial: ABC\n"), kContext);
  EXPECT_EQ(d.serial, "ABC");
  EXPECT_EQ(d.pixel_format, "Mono16");
  EXPECT_EQ(d.buffers, 8);
  EXPECT_EQ(d.time_mode, TimeMode::kAuto);
}

TEST(AravisSettings, ErrorsNameKeyValueFileAndLine) {
  expect_error("address: 127.0.0.1\nbuffers: x\n",
               {"source.aravis.buffers 'x' (from startrackd.yaml line 2)", "[2, 1024]"});
  expect_error(
      "address: 127.0.0.1\nwidth: 1e23\n",
      {"source.aravis.width '1e23' (from startrackd.yaml line 2)", "is outside [1, 65535]"});
  expect_error("address: 300.1.2.3\n",
               {"source.aravis.address '300.1.2.3' (from startrackd.yaml line 1)", "IPv4"});
  expect_error("address: 127.0.0.1\npixel_format: RGB8\n",
               {"source.aravis.pixel_format 'RGB8'", "line 2", "Mono8, Mono12, Mono16"});
  expect_error("address: 127.0.0.1\ntrigger: hardware\n",
               {"source.aravis.trigger 'hardware'", "free-run, software"});
  expect_error("address: 127.0.0.1\nserial: X\n", {"source.aravis", "exactly one of"});
  expect_error("address: 127.0.0.1\nreconnect_backoff_s: {initial: 4, max: 1}\n",
               {"source.aravis.reconnect_backoff_s.max '1'", "line 2", "below the initial 4 s"});
}

TEST(AravisSettings, UnknownKeysAreRefusedInEverySection) {
  expect_error("address: 127.0.0.1\nexposure: 1\n",
               {"'source.aravis.exposure' (from startrackd.yaml line 2)", "unknown", "exposure_s"});
  expect_error("address: 127.0.0.1\nreconnect_backoff_s: {initial: 1, maximum: 2}\n",
               {"'source.aravis.reconnect_backoff_s.maximum'", "line 2", "known: initial, max"});
  expect_error("address: 127.0.0.1\ntime:\n  mode: ptp\n  sigma: 1\n",
               {"'source.aravis.time.sigma' (from startrackd.yaml line 4)",
                "known: mode, transfer_delay_s, host_sigma_s"});
}

}  // namespace
}  // namespace startrack::plugins::aravis
