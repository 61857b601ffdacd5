// A participant of one DDS Security identity in a process of its own, for
// dds_security_test.cpp: Cyclone DDS shares one security context among the participants of a
// process (a second identity in the test process would reuse the first one's validated
// permissions, and an unsecured participant cannot join a process that has a secured one), so
// each identity under test runs here.
//
//   dds_security_probe --security FILE | --unsecured
//                      --endpoint request-writer | attitude-reader  --wait S
//                      [--write REQUEST_ID --sensor-id ID]
// Prints "created in X s", then "matched in X s" or "not matched in S s" (and "wrote ID").
// Exit code: 0 matched, 1 not matched, 2 refused (InputError; the message on stderr), 3 other.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <exception>
#include <optional>
#include <string>
#include <thread>

#include "adapters/config/dds_security_yaml.hpp"
#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/topic.hpp"
#include "core/common/input_error.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

template <typename Endpoint>
bool wait_match(const Endpoint& e, std::chrono::milliseconds timeout) {
  if constexpr (requires { e.wait_for_readers(1u, timeout); }) {
    return e.wait_for_readers(1, timeout);
  } else {
    return e.wait_for_writers(1, timeout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace startrack;
  std::string security, endpoint, write_id, sensor_id;
  bool unsecured = false;
  double wait_s = 10.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto next = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
    if (a == "--security")
      security = next();
    else if (a == "--unsecured")
      unsecured = true;
    else if (a == "--endpoint")
      endpoint = next();
    else if (a == "--wait")
      wait_s = std::stod(next());
    else if (a == "--write")
      write_id = next();
    else if (a == "--sensor-id")
      sensor_id = next();
    else {
      std::fprintf(stderr, "dds_security_probe: unknown argument %s\n", a.c_str());
      return 3;
    }
  }
  if (security.empty() == !unsecured ||
      (endpoint != "request-writer" && endpoint != "attitude-reader")) {
    std::fprintf(stderr, "dds_security_probe: give --security FILE or --unsecured, --endpoint\n");
    return 3;
  }
  const auto timeout = std::chrono::milliseconds(static_cast<long long>(wait_s * 1e3));
  try {
    const auto t0 = Clock::now();
    std::optional<dds::SecurityFiles> files;
    if (!unsecured) files = config::load_security_file(security);
    dds::Participant participant(std::nullopt, files);
    bool matched = false;
    if (endpoint == "request-writer") {
      dds::Topic<dds::CalibrationRequest> topic(participant);
      dds::Writer<dds::CalibrationRequest> writer(participant, topic);
      std::printf("created in %.3f s\n", since(t0));
      std::fflush(stdout);
      matched = wait_match(writer, timeout);
      if (matched) std::printf("matched in %.3f s\n", since(t0));
      if (!write_id.empty()) {
        dds::CalibrationRequest r{};
        dds::copy_bounded(r.sensor_id, sensor_id);
        dds::copy_bounded(r.request_id, write_id);
        dds::copy_bounded(r.requester, "dds_security_probe");
        r.mode = startrack_CALIBRATION_LEADING;
        dds::copy_bounded(r.model, "physical");
        r.frames = 8;
        writer.write(r);
        std::printf("wrote %s\n", write_id.c_str());
        std::fflush(stdout);
        std::this_thread::sleep_for(std::chrono::seconds(2));  // let a reliable write go out
      }
    } else {
      dds::Topic<dds::Attitude> topic(participant);
      dds::Reader<dds::Attitude> reader(participant, topic);
      std::printf("created in %.3f s\n", since(t0));
      std::fflush(stdout);
      matched = wait_match(reader, timeout);
      if (matched) std::printf("matched in %.3f s\n", since(t0));
    }
    if (!matched) std::printf("not matched in %.1f s\n", wait_s);
    return matched ? 0 : 1;
  } catch (const InputError& e) {
    std::fprintf(stderr, "dds_security_probe: refused: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dds_security_probe: %s\n", e.what());
    return 3;
  }
}
