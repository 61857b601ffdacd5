// bench_aravis: acquisition throughput and copy cost of the aravis frame source over real
// GigE Vision on loopback. For each size (1024^2, 2048^2, 4096^2) and format (Mono8,
// Mono16) it starts `startrack fakecam` as a separate process (test pattern, asking for
// --frame-rate frames per second) and reads frames for --seconds through the plugin.
// Prints a table: delivered fps, MB/s, client CPU per frame (getrusage of this process:
// Aravis' stream thread + the acquisition thread), the acquisition thread's CPU per frame
// (pop + the one copy + push back) and the drops by cause.
//
//   bench_aravis [--startrack PATH] [--seconds S] [--frame-rate HZ] [--packet-size B]
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "plugins/aravis/aravis_source.hpp"

extern char** environ;

namespace {

double cpu_s(int who) {
  rusage usage{};
  getrusage(who, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) * 1e-6;
}

double thread_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) * 1e-9;
}

pid_t spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) {
    std::fprintf(stderr, "bench_aravis: cannot start %s\n", argv[0]);
    std::exit(2);
  }
  return pid;
}

}  // namespace

int main(int argc, char** argv) {
  std::string startrack = STARTRACK_CLI;
  double seconds = 4.0, frame_rate = 200.0;
  int packet_size = 8192;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    if (key == "--startrack") {
      startrack = argv[i + 1];
    } else if (key == "--seconds") {
      seconds = std::atof(argv[i + 1]);
    } else if (key == "--frame-rate") {
      frame_rate = std::atof(argv[i + 1]);
    } else if (key == "--packet-size") {
      packet_size = std::atoi(argv[i + 1]);
    } else {
      std::fprintf(stderr,
                   "usage: bench_aravis [--startrack PATH] [--seconds S] "
                   "[--frame-rate HZ] [--packet-size B]\n");
      return 2;
    }
  }
  std::printf(
      "GigE Vision on loopback, packet size %d B, camera asked for %.0f fps, %.1f s per case\n",
      packet_size, frame_rate, seconds);
  std::printf("%-10s %-7s %8s %9s %12s %12s %10s %9s %9s %9s %10s\n", "size", "format", "fps",
              "MB/s", "cpu ms/frm", "copy ms/frm", "delivered", "incompl", "timeout", "other",
              "underruns");
  for (const int size : {1024, 2048, 4096}) {
    for (const std::string format : {"Mono8", "Mono16"}) {
      const std::string dims = std::to_string(size) + "x" + std::to_string(size);
      const pid_t camera = spawn({startrack, "fakecam", "--sensor-size", dims, "--pixel-format",
                                  format, "--frame-rate", std::to_string(frame_rate), "--exposure",
                                  "0.001", "--serial", "BENCH"});
      std::this_thread::sleep_for(std::chrono::milliseconds(1500));
      YAML::Node section = YAML::Load("address: 127.0.0.1\nbuffers: 16\nloss_timeout_s: 5\n");
      section["pixel_format"] = format;
      section["packet_size"] = packet_size;
      section["frame_rate_hz"] = frame_rate;
      section["exposure_s"] = 0.001;
      auto source = startrack::plugins::make_aravis_source(section, {"bench", "", "", "bench_aravis"});
      // Warm up: the first frames, then measure.
      for (int i = 0; i < 3; ++i) source->next_frame(std::chrono::milliseconds(2000));
      const auto before = source->health();
      const double cpu0 = cpu_s(RUSAGE_SELF), thread0 = thread_cpu_s();
      const auto start = std::chrono::steady_clock::now();
      std::uint64_t frames = 0, bytes = 0;
      while (std::chrono::steady_clock::now() - start < std::chrono::duration<double>(seconds)) {
        if (auto frame = source->next_frame(std::chrono::milliseconds(500))) {
          ++frames;
          bytes += frame->pixels.size_bytes();
        }
      }
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double cpu = cpu_s(RUSAGE_SELF) - cpu0, thread = thread_cpu_s() - thread0;
      const auto after = source->health();
      const auto underruns =
          after.other.count("stream_underruns") ? after.other.at("stream_underruns") : 0;
      const double per_frame = frames > 0 ? 1e3 / static_cast<double>(frames) : 0.0;
      std::printf(
          "%-10s %-7s %8.1f %9.1f %12.2f %12.2f %10llu %9llu %9llu %9llu %10llu\n", dims.c_str(),
          format.c_str(), static_cast<double>(frames) / wall,
          static_cast<double>(bytes) / wall / 1e6, cpu * per_frame, thread * per_frame,
          static_cast<unsigned long long>(frames),
          static_cast<unsigned long long>(after.dropped_incomplete - before.dropped_incomplete),
          static_cast<unsigned long long>(after.dropped_timeout - before.dropped_timeout),
          static_cast<unsigned long long>(after.dropped_other - before.dropped_other),
          static_cast<unsigned long long>(underruns));
      std::fflush(stdout);
      source.reset();
      kill(camera, SIGTERM);
      int status = 0;
      waitpid(camera, &status, 0);
    }
  }
  return 0;
}
