#pragma once
// The site in use: the newest ShipPosition for this sensor (position.from_dds) while it is
// fresh, else the configured one. Written by the wire thread, read by the workers.

#include <chrono>
#include <mutex>
#include <optional>

#include "adapters/dds/topic_traits.hpp"
#include "core/astro/site.hpp"
#include "daemon/config/settings.hpp"

namespace startrack::daemon {

class SiteInUse {
 public:
  explicit SiteInUse(const Settings& settings) : settings_(settings) {}

  std::optional<astro::Site> current() const;

  void offer(const dds::ShipPosition& p);

 private:
  const Settings& settings_;
  mutable std::mutex mutex_;
  std::optional<astro::Site> dds_site_;
  std::chrono::steady_clock::time_point received_;
};

}  // namespace startrack::daemon
