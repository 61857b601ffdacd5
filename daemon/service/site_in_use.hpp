#pragma once
// The site in use: the newest ShipPosition for this sensor (position.from_dds) while it is
// fresh, else the configured one. Written by the wire thread (offer), read by the workers
// (current), once per frame.
//
// A position is aged by its OWN time stamp (ShipPosition.time), against the daemon's UTC
// clock, never by its arrival: a replayed old position is not the ship's position now.
// Refused on arrival: a site validate_site refuses (non-finite, out of range), a time stamp
// older than position.max_age_s, or later than the clock by more than position.max_future_s
// (the navigation's clock and ours disagree, or the sample is forged), or older than the
// position already held. Each cause is logged when it first happens and then at most once a
// minute with the count since (a flood of bad samples does not flood the log). The kept
// position is used while its age is at most position.max_age_s; then the static `site`
// serves, if any, else the frame has no site and current() says why (the attitude's reason).

#include <array>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

#include "adapters/dds/topic_traits.hpp"
#include "core/astro/site.hpp"
#include "daemon/config/settings.hpp"

namespace startrack::daemon {

// The site for one frame, or why the ship's position gave none.
struct SiteChoice {
  std::optional<astro::Site> site;
  // With position.from_dds and no site: why (e.g. "ShipPosition 12.0 s old (position.max_age_s
  // 5)"). Empty when a site is given, or when no position is expected.
  std::string why_none;
};

class SiteInUse {
 public:
  using UtcClock = std::function<std::int64_t()>;            // UTC now, POSIX ns
  using WarnSink = std::function<void(const std::string&)>;  // one log line (a warning)

  // Keeps a reference to `settings`. `utc_now_ns` defaults to the system clock, `warn` to
  // the daemon's log (spdlog); tests give their own.
  explicit SiteInUse(const Settings& settings, UtcClock utc_now_ns = {}, WarnSink warn = {});

  // The site for a frame processed now (any thread).
  SiteChoice current() const;

  // One ShipPosition from the wire (the wire thread). Another sensor's is ignored.
  void offer(const dds::ShipPosition& p);

  // Refused positions by cause, since start.
  struct Refusals {
    std::uint64_t invalid = 0;  // validate_site refused it (non-finite or out of range)
    std::uint64_t stale = 0;    // older than position.max_age_s on arrival
    std::uint64_t future = 0;   // later than the clock by more than position.max_future_s
    std::uint64_t older = 0;    // older than the position held
  };
  Refusals refusals() const;

 private:
  enum Cause { kInvalid, kStale, kFuture, kOlder, kCauses };
  void refuse(Cause cause, const std::string& what, std::int64_t now_ns);  // mutex held

  const Settings& settings_;
  UtcClock utc_now_ns_;
  WarnSink warn_;
  mutable std::mutex mutex_;
  std::optional<astro::Site> dds_site_;
  std::int64_t dds_time_ns_ = 0;  // the held position's own time stamp
  std::string last_refusal_;      // for why_none before any position was accepted
  struct CauseLog {
    std::uint64_t count = 0;
    std::uint64_t unlogged = 0;       // refused since the last line about this cause
    std::int64_t last_logged_ns = 0;  // clock of the last line
  };
  std::array<CauseLog, kCauses> causes_{};
  mutable bool was_usable_ = false;  // for the one line when the position goes stale
};

}  // namespace startrack::daemon
