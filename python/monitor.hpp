#pragma once
// startrack.Monitor: a live subscriber to startrackd's startrack/Attitude topic through
// adapters/dds (Cyclone DDS; Debian has no Python binding for it), as `startrack monitor`
// subscribes. Iterating yields one dict per attitude sample, the fields of `startrack
// monitor --json` (adapters/dds/json.hpp: deg/arcsec at this edge, names carry units).
//
// Threading: the GIL is released while waiting and taking samples, re-taken every 100 ms to
// let Ctrl-C (KeyboardInterrupt) through. Use one Monitor from one thread at a time (a
// dds::Reader's rule). The network comes from CYCLONEDDS_URI, as for every startrack process.

#include <chrono>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include <pybind11/pybind11.h>

#include "adapters/dds/topic.hpp"

namespace startrack::python {

namespace py = pybind11;

class Monitor {
 public:
  // `sensor_id` "" = every sensor. `timeout_s`: iteration ends (StopIteration) when no
  // attitude of the sensor arrives for that long; nullopt = wait forever. `domain`: the DDS
  // domain (nullopt = Cyclone's configured one). Throws InputError for a negative or
  // non-finite timeout, DdsError when DDS cannot start.
  Monitor(std::string sensor_id, std::optional<double> timeout_s,
          std::optional<dds_domainid_t> domain);

  // The next attitude as a dict; throws py::stop_iteration after timeout_s without one, or
  // when closed.
  py::dict next();
  // Deletes the DDS entities; iteration then stops.
  void close();
  bool closed() const { return !subscription_; }
  // Attitude writers matched (startrackd processes seen), 0 when closed.
  unsigned matched_writers() const;
  const std::string& sensor_id() const { return sensor_id_; }

 private:
  struct Subscription {
    explicit Subscription(std::optional<dds_domainid_t> domain)
        : participant(domain), topic(participant), reader(participant, topic) {}
    dds::Participant participant;
    dds::Topic<dds::Attitude> topic;
    dds::Reader<dds::Attitude> reader;
  };
  // Takes what the reader holds into pending_ (this sensor's only). GIL released.
  void take_pending();

  std::string sensor_id_;
  std::optional<std::chrono::nanoseconds> timeout_;
  std::unique_ptr<Subscription> subscription_;
  std::deque<dds::Attitude> pending_;
};

}  // namespace startrack::python
