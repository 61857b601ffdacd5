#include "daemon/service/base_attitude_in_use.hpp"

#include <spdlog/spdlog.h>

#include <chrono>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/timestamp.hpp"
#include "daemon/service/messages.hpp"

namespace startrack::daemon {

namespace {

constexpr std::int64_t kLogInterval_ns = 60'000'000'000;  // a reason's lines at most once a minute

std::size_t index_of(attitude::SampleRefusal r) {
  return static_cast<std::size_t>(r);
}
std::size_t index_of(attitude::LookupRefusal r) {
  return static_cast<std::size_t>(r);
}

}  // namespace

void set_base_attitude_counts(dds::SensorHealth& h, const BaseAttitudeInUse::Counters& c) {
  using attitude::LookupRefusal;
  using attitude::SampleRefusal;
  h.base_samples_accepted = c.accepted;
  h.base_refused_non_finite = c.refused[index_of(SampleRefusal::kNonFinite)];
  h.base_refused_not_rotation = c.refused[index_of(SampleRefusal::kNotRotation)];
  h.base_refused_bad_sigma = c.refused[index_of(SampleRefusal::kBadSigma)];
  h.base_refused_out_of_order = c.refused[index_of(SampleRefusal::kOutOfOrder)];
  h.base_refused_future = c.refused[index_of(SampleRefusal::kFuture)];
  h.base_missing_no_samples = c.missing[index_of(LookupRefusal::kNoSamples)];
  h.base_missing_stale = c.missing[index_of(LookupRefusal::kStale)];
  h.base_missing_gap = c.missing[index_of(LookupRefusal::kGap)];
  h.base_missing_beyond = c.missing[index_of(LookupRefusal::kBeyondNewest)];
  h.base_missing_before = c.missing[index_of(LookupRefusal::kBeforeOldest)];
}

attitude::BaseAttitudeLimits base_attitude_limits(const BaseAttitudeSettings& s) {
  attitude::BaseAttitudeLimits l;
  l.max_span_s = s.max_span_s;
  l.max_samples = static_cast<std::size_t>(s.max_samples);
  l.max_future_s = s.max_future_s;
  l.max_age_s = s.max_age_s;
  l.max_hold_s = s.max_hold_s;
  l.max_gap_s = s.max_gap_s;
  return l;
}

BaseAttitudeInUse::BaseAttitudeInUse(const Settings& settings, UtcClock utc_now_ns, WarnSink warn)
    : settings_(settings),
      base_id_(settings.base_attitude.base_id.empty() ? settings.sensor_id
                                                      : settings.base_attitude.base_id),
      utc_now_ns_(utc_now_ns ? std::move(utc_now_ns) : UtcClock(dds::utc_posix_ns_now)),
      warn_(warn ? std::move(warn)
                 : WarnSink([](const std::string& line) { spdlog::warn("{}", line); })),
      series_(base_attitude_limits(settings.base_attitude)) {}

void BaseAttitudeInUse::log_limited(ReasonLog& log, std::uint64_t count, const std::string& what,
                                    const std::string& reason, std::int64_t now_ns) {
  ++log.unlogged;
  if (count == 1) {
    warn_(what + ": " + escape_for_log(reason, 300) +
          "; further lines for this reason at most once a minute");
  } else if (now_ns - log.last_logged_ns >= kLogInterval_ns) {
    warn_(what + " " + std::to_string(log.unlogged) +
          " times since the last report, the latest: " + escape_for_log(reason, 300));
  } else {
    return;
  }
  log.unlogged = 0;
  log.last_logged_ns = now_ns;
}

void BaseAttitudeInUse::offer(const dds::BaseAttitude& message) {
  if (!enabled() || dds::to_string(message.base_id) != base_id_) return;
  const attitude::BaseAttitudeSample sample = base_sample_from_message(message);
  if (!settings_.base_attitude.source.empty() && sample.source != settings_.base_attitude.source)
    return;
  const std::int64_t now_ns = utc_now_ns_();
  {
    std::lock_guard lock(mutex_);
    const attitude::SampleResult r = series_.add(sample, now_ns);
    if (r.refusal != attitude::SampleRefusal::kNone) {
      const std::size_t i = index_of(r.refusal);
      log_limited(refusal_logs_[i], ++counters_.refused[i],
                  "BaseAttitude refused (" + std::string(attitude::to_string(r.refusal)) + ")",
                  r.reason, now_ns);
      return;
    }
    if (counters_.accepted++ == 0)
      spdlog::info("base attitude from DDS: base '{}', source '{}'", base_id_,
                   escape_for_log(sample.source, 64));
  }
  arrived_.notify_all();
}

BaseChoice BaseAttitudeInUse::at(std::int64_t utc_ns) {
  if (!enabled()) return {};
  const auto wait = std::chrono::duration<double>(settings_.base_attitude.wait_s);
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::nanoseconds>(wait);
  const auto max_age_ns = static_cast<std::int64_t>(settings_.base_attitude.max_age_s * 1e9);
  std::unique_lock lock(mutex_);
  // Wait while the stream is alive and has not reached the frame yet.
  arrived_.wait_until(lock, deadline, [&] {
    const std::optional<std::int64_t> newest = series_.newest_ns();
    return !newest || *newest >= utc_ns || utc_ns - *newest > max_age_ns;
  });
  attitude::LookupResult r = series_.at(utc_ns);
  BaseChoice choice;
  if (r.reference) {
    choice.reference = std::move(r.reference);
    return choice;
  }
  const std::size_t i = index_of(r.refusal);
  log_limited(missing_logs_[i], ++counters_.missing[i],
              "no base reference (" + std::string(attitude::to_string(r.refusal)) + ")", r.reason,
              utc_now_ns_());
  choice.why_none = std::move(r.reason);
  return choice;
}

std::optional<attitude::BaseReference> BaseAttitudeInUse::smoothed(std::int64_t utc_ns,
                                                                   double half_window_s) const {
  std::lock_guard lock(mutex_);
  return series_.smoothed_at(utc_ns, half_window_s).reference;
}

BaseAttitudeInUse::Counters BaseAttitudeInUse::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

}  // namespace startrack::daemon
