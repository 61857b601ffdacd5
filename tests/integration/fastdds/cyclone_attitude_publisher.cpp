// cyclone_attitude_publisher: publishes the known Attitude pattern (attitude_pattern.hpp) on
// startrack/Attitude with startrack's Cyclone DDS wrappers, for the interoperability test.
//
//   cyclone_attitude_publisher --sensor-id ID [--count N] [--rate-hz R] [--domain D]
//                              [--wait-readers S]
//
// Waits up to S seconds for a matched reader (exit 1 if none), then sends sequences 1..N at
// R Hz. The network comes from CYCLONEDDS_URI (config/cyclonedds-loopback.xml in tests).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "adapters/dds/topic.hpp"
#include "tests/integration/fastdds/attitude_pattern.hpp"

namespace {

[[noreturn]] void usage(const std::string& message) {
  std::fprintf(stderr,
               "cyclone_attitude_publisher: %s\nusage: cyclone_attitude_publisher --sensor-id ID "
               "[--count N] [--rate-hz R] [--domain D] [--wait-readers S]\n",
               message.c_str());
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::string sensor_id;
  long count = 100, domain = -1;
  double rate_hz = 50.0, wait_readers_s = 20.0;
  for (int i = 1; i < argc; i += 2) {
    const std::string arg = argv[i];
    if (i + 1 >= argc) usage("missing value after " + arg);
    const std::string value = argv[i + 1];
    try {
      if (arg == "--sensor-id")
        sensor_id = value;
      else if (arg == "--count")
        count = std::stol(value);
      else if (arg == "--rate-hz")
        rate_hz = std::stod(value);
      else if (arg == "--domain")
        domain = std::stol(value);
      else if (arg == "--wait-readers")
        wait_readers_s = std::stod(value);
      else
        usage("unknown option " + arg);
    } catch (const std::logic_error&) {
      usage("bad value " + value + " for " + arg);
    }
  }
  if (sensor_id.empty() || count < 1 || !(rate_hz > 0)) usage("need --sensor-id, N >= 1, R > 0");
  try {
    using namespace startrack::dds;
    Participant participant(domain >= 0
                                ? std::optional<dds_domainid_t>(static_cast<dds_domainid_t>(domain))
                                : std::nullopt);
    Topic<Attitude> topic(participant);
    Writer<Attitude> writer(participant, topic);
    if (!writer.wait_for_readers(
            1, std::chrono::milliseconds(static_cast<long long>(wait_readers_s * 1e3)))) {
      std::fprintf(stderr, "cyclone_attitude_publisher: no reader matched in %.1f s\n",
                   wait_readers_s);
      return 1;
    }
    // Matching is seen by each side on its own: give the reader's side time to match too
    // (best effort: a sample sent before that is lost).
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / rate_hz));
    auto next = std::chrono::steady_clock::now();
    for (long k = 1; k <= count; ++k) {
      writer.write(
          startrack::dds::test::attitude_pattern(sensor_id, static_cast<std::uint64_t>(k)));
      next += period;
      std::this_thread::sleep_until(next);
    }
    std::fprintf(stderr, "cyclone_attitude_publisher: %ld samples sent, %u readers matched\n",
                 count, writer.matched_readers());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cyclone_attitude_publisher: %s\n", e.what());
    return 3;
  }
  return 0;
}
