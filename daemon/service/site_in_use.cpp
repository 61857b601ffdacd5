#include "daemon/service/site_in_use.hpp"

#include <spdlog/spdlog.h>

#include <cstdio>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/timestamp.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::daemon {

namespace {

constexpr std::int64_t kLogInterval_ns = 60'000'000'000;  // a cause's lines at most once a minute
constexpr const char* kCauseNames[] = {"invalid", "stale", "in the future", "out of order"};

std::string seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f", s);
  return text;
}

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

}  // namespace

SiteInUse::SiteInUse(const Settings& settings, UtcClock utc_now_ns, WarnSink warn)
    : settings_(settings),
      utc_now_ns_(utc_now_ns ? std::move(utc_now_ns) : UtcClock(dds::utc_posix_ns_now)),
      warn_(warn ? std::move(warn)
                 : WarnSink([](const std::string& line) { spdlog::warn("{}", line); })) {}

SiteChoice SiteInUse::current() const {
  if (!settings_.position.from_dds) return {settings_.site, ""};
  std::string why;
  {
    std::lock_guard lock(mutex_);
    if (dds_site_) {
      const double age_s = 1e-9 * static_cast<double>(utc_now_ns_() - dds_time_ns_);
      if (age_s <= settings_.position.max_age_s && -age_s <= settings_.position.max_future_s) {
        was_usable_ = true;
        return {dds_site_, ""};
      }
      why = "ShipPosition " + seconds(age_s) + " s old (position.max_age_s " +
            number(settings_.position.max_age_s) + ")";
      if (was_usable_) {
        was_usable_ = false;
        warn_("ship position lost: the last " + why + "; " +
              (settings_.site ? "the static site serves" : "no local level") +
              " until a fresh one comes");
      }
    } else {
      why = last_refusal_.empty() ? "no ShipPosition yet" : last_refusal_;
    }
  }
  if (settings_.site) return {settings_.site, ""};
  return {std::nullopt, why};
}

void SiteInUse::refuse(Cause cause, const std::string& what, std::int64_t now_ns) {
  CauseLog& c = causes_[cause];
  ++c.count;
  ++c.unlogged;
  if (!dds_site_) {
    last_refusal_ =
        std::string(cause == kInvalid ? "ShipPosition invalid: " : "ShipPosition ") + what;
  }
  if (c.count == 1) {
    warn_("ShipPosition refused (" + std::string(kCauseNames[cause]) + "): " + what +
          "; further refusals for this cause are logged at most once a minute");
  } else if (now_ns - c.last_logged_ns >= kLogInterval_ns) {
    warn_("ShipPosition refused (" + std::string(kCauseNames[cause]) + ") " +
          std::to_string(c.unlogged) + " times since the last report, the latest: " + what);
  } else {
    return;
  }
  c.unlogged = 0;
  c.last_logged_ns = now_ns;
}

void SiteInUse::offer(const dds::ShipPosition& p) {
  if (!settings_.position.from_dds || dds::to_string(p.sensor_id) != settings_.sensor_id) return;
  const std::int64_t now_ns = utc_now_ns_();
  const astro::Site site{p.lon_rad, p.lat_rad, p.height_m};
  std::lock_guard lock(mutex_);
  try {
    astro::validate_site(site, "ShipPosition");
  } catch (const InputError& e) {
    refuse(kInvalid, e.what(), now_ns);
    return;
  }
  const double age_s = 1e-9 * static_cast<double>(now_ns - p.time.utc_posix_ns);
  if (age_s > settings_.position.max_age_s) {
    refuse(kStale,
           "stamped " + seconds(age_s) + " s ago (position.max_age_s " +
               number(settings_.position.max_age_s) + ")",
           now_ns);
    return;
  }
  if (-age_s > settings_.position.max_future_s) {
    refuse(kFuture,
           "stamped " + seconds(-age_s) + " s ahead of the clock (position.max_future_s " +
               number(settings_.position.max_future_s) + ")",
           now_ns);
    return;
  }
  if (dds_site_ && p.time.utc_posix_ns < dds_time_ns_) {
    refuse(kOlder,
           "stamped " + seconds(1e-9 * static_cast<double>(dds_time_ns_ - p.time.utc_posix_ns)) +
               " s before the position in use",
           now_ns);
    return;
  }
  if (!dds_site_) {
    spdlog::info("ship position from DDS: {:.6f} {:.6f} deg, {:.1f} m, {:.1f} s old",
                 rad_to_deg(p.lon_rad), rad_to_deg(p.lat_rad), p.height_m, age_s);
  }
  dds_site_ = site;
  dds_time_ns_ = p.time.utc_posix_ns;
}

SiteInUse::Refusals SiteInUse::refusals() const {
  std::lock_guard lock(mutex_);
  return {causes_[kInvalid].count, causes_[kStale].count, causes_[kFuture].count,
          causes_[kOlder].count};
}

}  // namespace startrack::daemon
