// Frames through the real GigE Vision protocol on 127.0.0.1: the aravis source receives
// exactly what the fake camera rendered, in each pixel format, with the settings read back.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>

#include <unistd.h>

#include <opencv2/imgcodecs.hpp>

#include "core/common/input_error.hpp"
#include "core/image/opencv_interop.hpp"
#include "tests/integration/aravis/fakecam_fixture.hpp"

namespace startrack {
namespace {

using namespace std::chrono_literals;

// Receives `count` frames and checks every pixel against the fake camera's record.
void expect_pixel_exact(const std::string& format, int expected_type, int expected_bits) {
  auto camera = test::start_camera(test::small_camera("Mono16"));
  auto source = plugins::make_aravis_source(
      test::camera_section("pixel_format: " + format + "\nexposure_s: 0.02\ngain: 6\n"),
      test::context());
  int checked = 0;
  for (int i = 0; i < 40 && checked < 5; ++i) {
    auto frame = source->next_frame(500ms);
    if (!frame) continue;
    ASSERT_EQ(startrack::image::to_mat(frame->pixels).type(), expected_type) << format;
    EXPECT_EQ(frame->bit_depth, expected_bits);
    ASSERT_EQ(startrack::image::to_mat(frame->pixels).cols, 320);
    ASSERT_EQ(startrack::image::to_mat(frame->pixels).rows, 240);
    // A fresh camera, no loss: source sequence 1 is the camera's first frame (index 0).
    const auto sent = camera->sent_frame(frame->source_sequence - 1);
    ASSERT_TRUE(sent.has_value()) << "frame id " << frame->source_sequence << " produced "
                                  << camera->frames_produced();
    ASSERT_EQ(sent->values.type(), expected_type);
    EXPECT_EQ(cv::countNonZero(startrack::image::to_mat(frame->pixels) != sent->values), 0)
        << format << " frame " << frame->source_sequence << " differs from what was sent";
    // The camera rendered with the exposure and gain the source set and read back.
    EXPECT_DOUBLE_EQ(sent->exposure_s, 0.02);
    EXPECT_DOUBLE_EQ(sent->gain_db, 6.0);
    EXPECT_DOUBLE_EQ(frame->exposure_s, 0.02);
    EXPECT_DOUBLE_EQ(frame->gain, 6.0);
    EXPECT_EQ(frame->time_source, plugins::FrameTimeSource::kHostCorrected);
    // Host-corrected time: receive time - exposure/2; within the loopback latency of now.
    const auto now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                            std::chrono::system_clock::now().time_since_epoch())
                            .count();
    EXPECT_LT(std::abs(static_cast<double>(now_ns - frame->utc_mid_exposure_ns)) * 1e-9, 0.5);
    ++checked;
  }
  EXPECT_EQ(checked, 5) << format;
  const auto health = source->health();
  EXPECT_EQ(health.state, plugins::CameraState::kStreaming) << health.detail;
  EXPECT_NE(health.detail.find(format), std::string::npos) << health.detail;
  EXPECT_DOUBLE_EQ(health.exposure_s, 0.02);
  EXPECT_DOUBLE_EQ(health.gain, 6.0);
}

TEST(AravisFrames, Mono16PixelExact) {
  expect_pixel_exact("Mono16", CV_16UC1, 16);
}
TEST(AravisFrames, Mono8PixelExact) {
  expect_pixel_exact("Mono8", CV_8UC1, 8);
}
TEST(AravisFrames, Mono12PixelExact) {
  expect_pixel_exact("Mono12", CV_16UC1, 12);
}
TEST(AravisFrames, Mono12pUnpackedExactly) {
  expect_pixel_exact("Mono12p", CV_16UC1, 12);
}
TEST(AravisFrames, Mono12PackedUnpackedExactly) {
  expect_pixel_exact("Mono12Packed", CV_16UC1, 12);
}

TEST(AravisFrames, Mono12FallsBackToPackedWhenOnlyPackedIsOffered) {
  auto options = test::small_camera("Mono8");
  options.genicam.pixel_formats = {"Mono8", "Mono12p"};
  auto camera = test::start_camera(options);
  auto source =
      plugins::make_aravis_source(test::camera_section("pixel_format: Mono12\n"), test::context());
  auto frame = test::wait_frame(*source, 3s);
  ASSERT_TRUE(frame.has_value()) << source->health().detail;
  const auto sent = camera->sent_frame(frame->source_sequence - 1);
  ASSERT_TRUE(sent.has_value());
  EXPECT_EQ(cv::countNonZero(startrack::image::to_mat(frame->pixels) != sent->values), 0);
  EXPECT_NE(source->health().detail.find("Mono12p"), std::string::npos);
}

TEST(AravisFrames, RegionIsAppliedAndReadBack) {
  auto camera = test::start_camera(test::small_camera("Mono8"));
  auto source = plugins::make_aravis_source(
      test::camera_section("pixel_format: Mono8\nwidth: 128\nheight: 64\noffset_x: 32\n"
                           "offset_y: 16\n"),
      test::context());
  auto frame = test::wait_frame(*source, 3s);
  ASSERT_TRUE(frame.has_value()) << source->health().detail;
  EXPECT_EQ(startrack::image::to_mat(frame->pixels).cols, 128);
  EXPECT_EQ(startrack::image::to_mat(frame->pixels).rows, 64);
  const auto sent = camera->sent_frame(frame->source_sequence - 1);
  ASSERT_TRUE(sent.has_value());
  EXPECT_EQ(cv::countNonZero(startrack::image::to_mat(frame->pixels) != sent->values), 0);
  // The test pattern at sensor (32 + 10, 16 + 5), exposure 0.01 s of reference 0.05 s, Mono8.
  const double expected = std::round(fakecam::test_pattern_value(42, 21) * 0.2) / 256.0;
  EXPECT_EQ(frame->pixels.at<std::uint8_t>(5, 10), static_cast<std::uint8_t>(expected));
}

TEST(AravisFrames, FramesFromAFolderArriveUnchanged) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("fakecam-folder-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  cv::Mat image(240, 320, CV_16UC1);
  cv::randu(image, 0, 65536);
  ASSERT_TRUE(cv::imwrite((dir / "a.png").string(), image));
  auto options = test::small_camera("Mono16");
  options.exposure_s = 0.1;  // the folder's reference exposure: no scaling
  auto camera =
      std::make_unique<fakecam::FakeCamera>(options, fakecam::make_folder_renderer(dir, 0.1));
  auto source =
      plugins::make_aravis_source(test::camera_section("pixel_format: Mono16\n"), test::context());
  const auto frame = test::wait_frame(*source, 3s);
  ASSERT_TRUE(frame.has_value()) << source->health().detail;
  EXPECT_EQ(cv::countNonZero(startrack::image::to_mat(frame->pixels) != image), 0);
  source.reset();
  camera.reset();
  std::filesystem::remove_all(dir);
}

TEST(AravisFrames, SoftwareTriggerPacesFrames) {
  auto options = test::small_camera("Mono8");
  auto camera = test::start_camera(options);
  auto source = plugins::make_aravis_source(
      test::camera_section("pixel_format: Mono8\ntrigger: software\nframe_rate_hz: 5\n"),
      test::context());
  ASSERT_TRUE(test::wait_frame(*source, 3s).has_value()) << source->health().detail;
  const auto start = std::chrono::steady_clock::now();
  int frames = 0;
  while (std::chrono::steady_clock::now() - start < 2s) {
    if (source->next_frame(200ms)) ++frames;
  }
  // 5 Hz for 2 s: 10 triggers, +-2 for the edges of the window.
  EXPECT_GE(frames, 8);
  EXPECT_LE(frames, 12);
}

}  // namespace
}  // namespace startrack
