// fake_startrackd: a stand-in for startrackd's DDS side, to test the CLI companions
// (`startrack monitor`, `startrack calibrate --remote`) before and without the daemon.
//
//   fake_startrackd --sensor-id ID [--domain D] [--attitude-hz R]
//
// Publishes Attitude at R Hz and SensorHealth once per second, and answers each
// CalibrationRequest for ID with a scripted CalibrationStatus sequence chosen by its model
// (a convention of this test only): "physical" collecting (10 steps) -> fitting ->
// validating -> applied (dry_run_done when dry_run); "affine6" -> rejected; "poly14" ->
// collecting -> fitting -> failed. Runs until SIGTERM/SIGINT.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/timestamp.hpp"
#include "adapters/dds/topic.hpp"
#include "tests/integration/fastdds/attitude_pattern.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_stop(int) {
  g_stop = 1;
}

using namespace startrack::dds;

CalibrationStatus status_of(const CalibrationRequest& r, startrack_CalibrationState state) {
  CalibrationStatus s{};
  copy_bounded(s.sensor_id, to_string(r.sensor_id));
  copy_bounded(s.request_id, to_string(r.request_id));
  copy_bounded(s.model, to_string(r.model));
  copy_bounded(s.calibration_id_in_use, "cal-before");
  s.state = state;
  s.frames_wanted = r.frames;
  s.time = timestamp_now();
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::string sensor_id;
  long domain = -1;
  double attitude_hz = 20.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string arg = argv[i];
    if (arg == "--sensor-id")
      sensor_id = argv[i + 1];
    else if (arg == "--domain")
      domain = std::atol(argv[i + 1]);
    else if (arg == "--attitude-hz")
      attitude_hz = std::atof(argv[i + 1]);
  }
  if (sensor_id.empty() || !(attitude_hz > 0)) {
    std::fprintf(stderr, "usage: fake_startrackd --sensor-id ID [--domain D] [--attitude-hz R]\n");
    return 2;
  }
  std::signal(SIGTERM, on_stop);
  std::signal(SIGINT, on_stop);
  try {
    Participant p(domain >= 0 ? std::optional<dds_domainid_t>(static_cast<dds_domainid_t>(domain))
                              : std::nullopt);
    Topic<Attitude> attitude_topic(p);
    Topic<SensorHealth> health_topic(p);
    Topic<CalibrationStatus> status_topic(p);
    Topic<CalibrationRequest> request_topic(p);
    Writer<Attitude> attitude(p, attitude_topic);
    Writer<SensorHealth> health(p, health_topic);
    Writer<CalibrationStatus> status(p, status_topic);
    Reader<CalibrationRequest> requests(p, request_topic);
    CalibrationRequest idle{};
    copy_bounded(idle.sensor_id, sensor_id);
    status.write(status_of(idle, startrack_CALIBRATION_IDLE));

    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / attitude_hz));
    auto next_attitude = std::chrono::steady_clock::now();
    auto next_health = next_attitude;
    std::uint64_t seq = 0;
    while (g_stop == 0) {
      const auto now = std::chrono::steady_clock::now();
      if (now >= next_attitude) {
        attitude.write(startrack::dds::test::attitude_pattern(sensor_id, ++seq));
        next_attitude += period;
      }
      if (now >= next_health) {
        SensorHealth h{};
        copy_bounded(h.sensor_id, sensor_id);
        copy_bounded(h.source, "sim");
        h.time = timestamp_now();
        h.camera_state = startrack_CAMERA_STREAMING;
        h.frames_received = h.frames_processed = seq;
        h.frame_rate_hz = attitude_hz;
        health.write(h);
        next_health += std::chrono::seconds(1);
      }
      if (!requests.wait(std::chrono::milliseconds(10))) continue;
      for (const CalibrationRequest& r : requests.take()) {
        if (to_string(r.sensor_id) != sensor_id) continue;
        const std::string model = to_string(r.model);
        if (model == "affine6") {
          CalibrationStatus s = status_of(r, startrack_CALIBRATION_REJECTED);
          copy_bounded(s.reason, "model affine6 refused by this test daemon");
          status.write(s);
          continue;
        }
        for (std::uint32_t k = 1; k <= 10; ++k) {
          CalibrationStatus s = status_of(r, startrack_CALIBRATION_COLLECTING);
          s.frames_collected = r.frames * k / 10;
          s.progress = static_cast<float>(k) / 10.0F;
          status.write(s);
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        status.write(status_of(r, startrack_CALIBRATION_FITTING));
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        if (model == "poly14") {
          CalibrationStatus s = status_of(r, startrack_CALIBRATION_FAILED);
          copy_bounded(s.reason, "fit diverged (test daemon)");
          status.write(s);
          continue;
        }
        status.write(status_of(r, startrack_CALIBRATION_VALIDATING));
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        CalibrationStatus s = status_of(
            r, r.dry_run ? startrack_CALIBRATION_DRY_RUN_DONE : startrack_CALIBRATION_APPLIED);
        s.frames_collected = r.frames;
        s.stars_used = 25 * r.frames;
        s.rms_in_sample_rad = 1e-5;
        s.rms_out_of_sample_rad = 1.1e-5;
        s.rms_before_rad = 2e-4;
        copy_bounded(s.calibration_id_new, "cal-new-" + to_string(r.request_id).substr(4, 16));
        if (!r.dry_run) copy_bounded(s.calibration_id_in_use, to_string(s.calibration_id_new));
        status.write(s);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fake_startrackd: %s\n", e.what());
    return 3;
  }
  return 0;
}
