// Settings the camera cannot take: a named message (feature and value), never a crash.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "core/common/input_error.hpp"
#include "tests/integration/aravis/fakecam_fixture.hpp"

namespace startrack {
namespace {

using namespace std::chrono_literals;

std::string start_error(const std::string& yaml) {
  try {
    auto source = plugins::make_aravis_source(test::camera_section(yaml), test::context());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(AravisFeatures, UnsupportedPixelFormatIsNamed) {
  auto options = test::small_camera("Mono8");
  options.genicam.pixel_formats = {"Mono8", "Mono16"};
  auto camera = test::start_camera(options);
  const std::string message = start_error("pixel_format: Mono12\n");
  EXPECT_NE(message.find("source.aravis.pixel_format"), std::string::npos) << message;
  EXPECT_NE(message.find("PixelFormat"), std::string::npos) << message;
  EXPECT_NE(message.find("Mono12"), std::string::npos) << message;
  EXPECT_NE(message.find("Mono8, Mono16"), std::string::npos) << message;
}

TEST(AravisFeatures, ExposureOutOfRangeIsNamed) {
  auto camera = test::start_camera(test::small_camera());
  const std::string message = start_error("exposure_s: 20\n");
  EXPECT_NE(message.find("source.aravis.exposure_s 20"), std::string::npos) << message;
  EXPECT_NE(message.find("ExposureTime = 20000000 us"), std::string::npos) << message;
  EXPECT_NE(message.find("[10, 10000000]"), std::string::npos) << message;
}

TEST(AravisFeatures, GainOutOfRangeIsNamed) {
  auto camera = test::start_camera(test::small_camera());
  const std::string message = start_error("gain: 30\n");
  EXPECT_NE(message.find("source.aravis.gain 30"), std::string::npos) << message;
  EXPECT_NE(message.find("Gain = 30"), std::string::npos) << message;
}

TEST(AravisFeatures, RegionOutsideTheSensorIsNamed) {
  auto camera = test::start_camera(test::small_camera());
  const std::string message = start_error("width: 4000\n");
  EXPECT_NE(message.find("source.aravis.width 4000"), std::string::npos) << message;
  EXPECT_NE(message.find("Width = 4000"), std::string::npos) << message;
  EXPECT_NE(message.find("[1, 320]"), std::string::npos) << message;
}

TEST(AravisFeatures, CameraWithoutExposureFeatureWarnsAndStreams) {
  auto options = test::small_camera();
  options.genicam.exposure_feature = false;
  auto camera = test::start_camera(options);
  auto source =
      plugins::make_aravis_source(test::camera_section("exposure_s: 0.02\n"), test::context());
  const auto frame = test::wait_frame(*source, 3s);
  ASSERT_TRUE(frame.has_value()) << source->health().detail;
  EXPECT_TRUE(std::isnan(frame->exposure_s));
  const auto health = source->health();
  EXPECT_NE(health.detail.find("warning: source.aravis.exposure_s 0.02: the camera has no "
                               "exposure feature"),
            std::string::npos)
      << health.detail;
  EXPECT_EQ(health.other.at("warnings"), 1u);
}

TEST(AravisFeatures, UnsupportedPixelFormatAfterReconnectionIsCountedNotFatal) {
  // No camera at start: the factory returns (connecting); then a camera without Mono12 appears.
  auto source =
      plugins::make_aravis_source(test::camera_section("pixel_format: Mono12\n"), test::context());
  EXPECT_EQ(source->health().state, plugins::CameraState::kConnecting);
  auto options = test::small_camera("Mono8");
  options.genicam.pixel_formats = {"Mono8", "Mono16"};
  auto camera = test::start_camera(options);
  struct SourceFirst {
    std::unique_ptr<plugins::FrameSource>& source;
    ~SourceFirst() { source.reset(); }
  } source_first{source};
  const auto end = std::chrono::steady_clock::now() + 4s;
  while (std::chrono::steady_clock::now() < end &&
         source->health().other.count("config_errors") == 0) {
    EXPECT_FALSE(source->next_frame(100ms).has_value());
  }
  const auto health = source->health();
  ASSERT_EQ(health.other.count("config_errors"), 1u) << health.detail;
  EXPECT_GE(health.other.at("config_errors"), 1u);
  EXPECT_NE(health.detail.find("PixelFormat has no entry Mono12"), std::string::npos)
      << health.detail;
  EXPECT_NE(health.state, plugins::CameraState::kStreaming);
}

TEST(AravisFeatures, InvalidConfigurationIsRefusedBeforeAnyNetwork) {
  const auto refused = [](const std::string& yaml) {
    try {
      plugins::make_aravis_source(YAML::Load(yaml), test::context());
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string unknown = refused("address: 127.0.0.1\nexposure: 1\n");
  EXPECT_NE(unknown.find("'source.aravis.exposure'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("is unknown"), std::string::npos) << unknown;
  EXPECT_NE(refused("address: 300.1.2.3\n").find("source.aravis.address '300.1.2.3'"),
            std::string::npos);
  EXPECT_NE(refused("address: 127.0.0.1\nserial: X\n").find("exactly one of"), std::string::npos);
  EXPECT_NE(refused("address: 127.0.0.1\npixel_format: RGB8\n").find("pixel_format 'RGB8'"),
            std::string::npos);
  EXPECT_NE(refused("address: 127.0.0.1\nbuffers: x\n").find("source.aravis.buffers 'x'"),
            std::string::npos);
  EXPECT_NE(
      refused("address: 127.0.0.1\ntime: {mode: gps}\n").find("source.aravis.time.mode 'gps'"),
      std::string::npos);
  EXPECT_NE(refused("address: 127.0.0.1\nframe_rate_hz: 1\nloss_timeout_s: 1\n")
                .find("source.aravis.loss_timeout_s '1'"),
            std::string::npos);
}

}  // namespace
}  // namespace startrack
