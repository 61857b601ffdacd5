// `startrack fakecam` as a real process (as the daemon's end-to-end test will run it): the
// sky rendered live from a sensor file reaches the aravis source over GigE Vision on
// 127.0.0.1 with its truth line, and a SIGKILLed camera process that is started again is
// reported lost and reconnected.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/image/opencv_interop.hpp"
#include "tests/integration/aravis/fakecam_fixture.hpp"

extern char** environ;

namespace startrack {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// A child process, SIGKILLed and reaped when the object goes (also when a test fails).
class Child {
 public:
  explicit Child(const std::vector<std::string>& args) {
    int out[2];
    if (pipe(out) != 0) throw std::runtime_error("pipe");
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, out[1], 1);
    posix_spawn_file_actions_addclose(&actions, out[0]);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
    close(out[1]);
    stdout_ = fdopen(out[0], "r");
  }
  ~Child() {
    kill_now();
    if (stdout_ != nullptr) fclose(stdout_);
  }
  // Reads stdout lines until one starts with `prefix` (true) or the stream ends (false).
  bool wait_line(const std::string& prefix) {
    char line[4096];
    while (stdout_ != nullptr && std::fgets(line, sizeof line, stdout_) != nullptr) {
      if (std::string(line).rfind(prefix, 0) == 0) return true;
    }
    return false;
  }
  void kill_now() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }

 private:
  pid_t pid_ = -1;
  FILE* stdout_ = nullptr;
};

std::map<std::uint64_t, nlohmann::json> read_truth(const std::filesystem::path& path) {
  std::map<std::uint64_t, nlohmann::json> lines;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    auto json = nlohmann::json::parse(line, nullptr, false);
    if (json.is_object()) lines[json["frame_index"].get<std::uint64_t>()] = json;
  }
  return lines;
}

TEST(FakecamCli, SkyFramesWithTruthThenKillAndRestart) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("fakecam-cli-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const auto truth = dir / "truth.jsonl";
  const std::vector<std::string> args{
      STARTRACK_CLI,
      "fakecam",
      "--sensor",
      std::string(STARTRACK_SOURCE_DIR) + "/config/sensors/seed-2deg.yaml",
      "--synthetic-sky",
      "--ra-deg",
      "80",
      "--dec-deg",
      "20",
      "--frame-rate",
      "4",
      "--truth",
      truth.string(),
      "--serial",
      "CLI-TEST"};
  auto camera = std::make_unique<Child>(args);
  ASSERT_TRUE(camera->wait_line("fakecam: ready")) << "startrack fakecam did not start";

  auto source = plugins::make_aravis_source(
      test::camera_section("pixel_format: Mono16\nexposure_s: 0.2\n"), test::context());
  int frames = 0;
  for (int i = 0; i < 20 && frames < 3; ++i) {
    auto frame = source->next_frame(1000ms);
    if (!frame) continue;
    ++frames;
    ASSERT_EQ(startrack::image::to_mat(frame->pixels).type(), CV_16UC1);
    ASSERT_EQ(startrack::image::to_mat(frame->pixels).cols, 1024);
    ASSERT_EQ(startrack::image::to_mat(frame->pixels).rows, 1024);
    // Stars: the brightest pixel far above the median sky (bias 200 ADU + sky).
    double max_value = 0.0;
    cv::minMaxLoc(startrack::image::to_mat(frame->pixels), nullptr, &max_value);
    EXPECT_GT(max_value, 2000.0);
    // Its truth line: same sequence, pointing as asked, time within the loopback latency.
    const auto lines = read_truth(truth);
    const auto it = lines.find(frame->source_sequence - 1);
    ASSERT_NE(it, lines.end()) << "no truth line for sequence " << frame->source_sequence;
    EXPECT_EQ(it->second["source_sequence"].get<std::uint64_t>(), frame->source_sequence);
    EXPECT_NEAR(it->second["ra_deg"].get<double>(), 80.0, 1e-6);
    EXPECT_NEAR(it->second["dec_deg"].get<double>(), 20.0, 1e-6);
    EXPECT_DOUBLE_EQ(it->second["exposure_s"].get<double>(), 0.2);
    const double dt_s = static_cast<double>(frame->utc_mid_exposure_ns -
                                            it->second["utc_posix_ns"].get<std::int64_t>()) *
                        1e-9;
    std::cout << "frame " << frame->source_sequence
              << ": host-corrected time - truth time = " << dt_s * 1e3
              << " ms (rendering + transfer)\n";
    // The truth time assumes the frame leaves when rendering ends, predicting the render
    // time from the previous frames: the host-corrected time differs by that prediction's
    // error (in the truth line) plus the loopback transfer (a few ms).
    const double prediction_error_s = it->second["render_prediction_error_s"].get<double>();
    EXPECT_NEAR(dt_s, prediction_error_s, 0.05);
  }
  ASSERT_EQ(frames, 3) << source->health().detail;

  camera->kill_now();  // kill -9: the camera vanishes mid-stream
  const auto gone = Clock::now();
  while (source->health().state != plugins::CameraState::kLost && Clock::now() - gone < 4s) {
    source->next_frame(100ms);
  }
  const double lost_s = std::chrono::duration<double>(Clock::now() - gone).count();
  ASSERT_EQ(source->health().state, plugins::CameraState::kLost) << source->health().detail;
  // loss_timeout_s 1 at 4 fps: up to one frame period (0.25 s) in flight, one pop slice.
  EXPECT_LE(lost_s, 1.0 + 0.25 + 0.2);

  camera = std::make_unique<Child>(args);
  ASSERT_TRUE(camera->wait_line("fakecam: ready"));
  const auto back = Clock::now();
  const auto frame = test::wait_frame(*source, 8s);
  ASSERT_TRUE(frame.has_value()) << source->health().detail;
  const double back_s = std::chrono::duration<double>(Clock::now() - back).count();
  std::cout << "lost after " << lost_s << " s; frames again " << back_s << " s after restart\n";
  EXPECT_LE(back_s, 5.0);
  EXPECT_EQ(source->health().reconnections, 1u);
  EXPECT_EQ(source->health().camera_losses, 1u);
  source.reset();
  camera.reset();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace startrack
