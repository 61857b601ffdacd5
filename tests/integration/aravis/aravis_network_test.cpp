// The network misbehaving: packet loss is counted by cause, a camera that goes away is
// reported lost and reconnected, a camera absent at start is connected when it appears.
#include <gtest/gtest.h>

#include <chrono>

#include "core/image/opencv_interop.hpp"
#include "tests/integration/aravis/fakecam_fixture.hpp"

namespace startrack {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

TEST(AravisNetwork, PacketLossEveryFrameDeliveredOrCounted) {
  auto options = test::small_camera("Mono8");
  options.sensor_width = 640;
  options.sensor_height = 480;
  options.frame_rate_hz = 30.0;  // 150 frames: the 16-bit frame id wraps (65401 + 135)
  options.packet_loss_fraction = 0.01;
  auto camera = test::start_camera(options);
  auto source = plugins::make_aravis_source(
      test::camera_section("pixel_format: Mono8\npacket_size: 4000\nframe_timeout_s: 0.1\n"),
      test::context());
  std::uint64_t last_sequence = 0, delivered = 0;
  const auto start = Clock::now();
  while (since(start) < 5.0) {
    if (auto frame = source->next_frame(200ms)) {
      ++delivered;
      EXPECT_GT(frame->source_sequence, last_sequence);
      last_sequence = frame->source_sequence;
    }
  }
  camera->stop_acquisition();  // no more frames: drain what is in flight
  const auto drain = Clock::now();
  while (since(drain) < 0.5) {
    if (auto frame = source->next_frame(100ms)) ++delivered;
  }
  const std::uint64_t produced = camera->frames_produced();
  const auto h = source->health();
  const std::uint64_t counted = h.dropped_incomplete + h.dropped_timeout + h.dropped_other;
  EXPECT_EQ(h.frames_delivered, delivered);
  EXPECT_GT(h.dropped_incomplete, 0u) << "1% packet loss dropped no frame?";
  EXPECT_GT(delivered, 10u);
  // Every frame the camera produced is delivered or counted with its cause, and the source
  // sequence (from the frame ids) agrees, to within one frame: the frame in flight when the
  // camera stopped, or a duplicate buffer Aravis hands out for an id under packet loss (seen
  // once in CI: delivered + counted = produced + 1 with duplicate_frame_id 1).
  const auto near = [](std::uint64_t a, std::uint64_t b) { return a + 1 >= b && b + 1 >= a; };
  EXPECT_TRUE(near(delivered + counted, produced))
      << "delivered + counted " << delivered + counted << " vs produced " << produced;
  EXPECT_TRUE(near(h.other.at("last_sequence"), produced))
      << "last sequence " << h.other.at("last_sequence") << " vs produced " << produced;
  std::cout << "delivered " << delivered << ", incomplete " << h.dropped_incomplete << ", timeout "
            << h.dropped_timeout << ", other " << h.dropped_other << " ("
            << (h.other.count("frame_id_gap") ? h.other.at("frame_id_gap") : 0)
            << " frame-id gaps)\n";
  for (const auto& [name, value] : h.other) std::cout << "  " << name << " " << value << "\n";
}

TEST(AravisNetwork, CameraLostAndReconnected) {
  auto camera = test::start_camera(test::small_camera("Mono8"));
  auto source =
      plugins::make_aravis_source(test::camera_section("pixel_format: Mono8\n"), test::context());
  ASSERT_TRUE(test::wait_frame(*source, 3s).has_value()) << source->health().detail;

  camera.reset();  // the camera disappears without a word
  const auto gone = Clock::now();
  double lost_after_s = -1.0;
  while (since(gone) < 4.0) {
    EXPECT_FALSE(source->next_frame(100ms).has_value() && since(gone) > 0.5);
    if (source->health().state == plugins::CameraState::kLost) {
      lost_after_s = since(gone);
      break;
    }
  }
  // loss_timeout_s is 1.0; one 100 ms pop slice and the frames in flight on top.
  ASSERT_GT(lost_after_s, 0.0) << source->health().detail;
  EXPECT_LE(lost_after_s, 1.0 + 0.5);
  EXPECT_EQ(source->health().camera_losses, 1u);

  std::this_thread::sleep_for(1s);
  camera = test::start_camera(test::small_camera("Mono8"));
  const auto back = Clock::now();
  const auto frame = test::wait_frame(*source, 8s);
  ASSERT_TRUE(frame.has_value()) << source->health().detail;
  const double reconnect_s = since(back);
  std::cout << "lost after " << lost_after_s << " s, frames again " << reconnect_s
            << " s after the camera came back\n";
  EXPECT_LE(reconnect_s, 5.0);
  const auto h = source->health();
  EXPECT_EQ(h.state, plugins::CameraState::kStreaming) << h.detail;
  EXPECT_EQ(h.reconnections, 1u);
  EXPECT_EQ(h.camera_losses, 1u);
  // The settings were re-applied: Mono8 again, exact pixels again.
  ASSERT_EQ(startrack::image::to_mat(frame->pixels).type(), CV_8UC1);
}

TEST(AravisNetwork, CameraAbsentAtStartThenAppears) {
  const auto start = Clock::now();
  auto source =
      plugins::make_aravis_source(test::camera_section("pixel_format: Mono8\n"), test::context());
  std::cout << "factory returned after " << since(start) << " s without a camera\n";
  auto h = source->health();
  EXPECT_EQ(h.state, plugins::CameraState::kConnecting) << h.detail;
  EXPECT_NE(h.detail.find("127.0.0.1"), std::string::npos) << h.detail;
  EXPECT_FALSE(source->next_frame(300ms).has_value());

  auto camera = test::start_camera(test::small_camera("Mono8"));
  const auto appeared = Clock::now();
  struct SourceFirst {  // the source goes before the camera at the end
    std::unique_ptr<plugins::FrameSource>& source;
    ~SourceFirst() { source.reset(); }
  } source_first{source};
  const auto frame = test::wait_frame(*source, 10s);
  ASSERT_TRUE(frame.has_value()) << source->health().detail;
  std::cout << "first frame " << since(appeared) << " s after the camera appeared\n";
  EXPECT_LE(since(appeared), 6.0);
  h = source->health();
  EXPECT_EQ(h.state, plugins::CameraState::kStreaming);
  EXPECT_EQ(h.reconnections, 0u);  // a first connection, not a reconnection
}

}  // namespace
}  // namespace startrack
