#include "python/monitor.hpp"

#include <cmath>
#include <utility>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/json.hpp"
#include "core/common/input_error.hpp"

namespace startrack::python {

namespace {

// The JSON of adapters/dds/json.hpp as Python objects (the json module's own mapping:
// null -> None, arrays -> lists).
py::dict dict_of(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump()).cast<py::dict>();
}

}  // namespace

Monitor::Monitor(std::string sensor_id, std::optional<double> timeout_s,
                 std::optional<dds_domainid_t> domain)
    : sensor_id_(std::move(sensor_id)) {
  if (timeout_s) {
    if (!std::isfinite(*timeout_s) || *timeout_s < 0.0) {
      throw_bad_value("timeout", *timeout_s, "timeout_s=", "is not a finite number >= 0 s");
    }
    timeout_ = std::chrono::duration_cast<std::chrono::nanoseconds>(
        std::chrono::duration<double>(*timeout_s));
  }
  py::gil_scoped_release release;  // DDS discovery threads start here
  subscription_ = std::make_unique<Subscription>(domain);
}

void Monitor::take_pending() {
  for (dds::Attitude& a : subscription_->reader.take()) {
    if (sensor_id_.empty() || dds::to_string(a.sensor_id) == sensor_id_) {
      pending_.push_back(std::move(a));
    }
  }
}

py::dict Monitor::next() {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  while (pending_.empty()) {
    if (!subscription_) throw py::stop_iteration();
    const auto waited = Clock::now() - start;
    if (timeout_ && waited >= *timeout_) throw py::stop_iteration();
    std::chrono::nanoseconds slice = std::chrono::milliseconds(100);
    if (timeout_) slice = std::min(slice, *timeout_ - waited);
    {
      py::gil_scoped_release release;
      take_pending();
      if (pending_.empty() && subscription_->reader.wait(slice)) take_pending();
    }
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
  }
  const dds::Attitude a = pending_.front();
  pending_.pop_front();
  return dict_of(dds::attitude_to_json(a));
}

void Monitor::close() {
  pending_.clear();
  py::gil_scoped_release release;
  subscription_.reset();
}

unsigned Monitor::matched_writers() const {
  return subscription_ ? subscription_->reader.matched_writers() : 0;
}

}  // namespace startrack::python
