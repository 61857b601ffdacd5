#include "daemon/service/site_in_use.hpp"

#include <spdlog/spdlog.h>

#include "adapters/dds/bounded_string.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::daemon {

std::optional<astro::Site> SiteInUse::current() const {
  if (settings_.position.from_dds) {
    std::lock_guard lock(mutex_);
    if (dds_site_ &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - received_).count() <=
            settings_.position.max_age_s) {
      return dds_site_;
    }
  }
  return settings_.site;
}

void SiteInUse::offer(const dds::ShipPosition& p) {
  if (!settings_.position.from_dds || dds::to_string(p.sensor_id) != settings_.sensor_id) return;
  try {
    astro::Site site{p.lon_rad, p.lat_rad, p.height_m};
    astro::validate_site(site, "ShipPosition");
    std::lock_guard lock(mutex_);
    if (!dds_site_)
      spdlog::info("ship position from DDS: {:.6f} {:.6f} deg, {:.1f} m", rad_to_deg(p.lon_rad),
                   rad_to_deg(p.lat_rad), p.height_m);
    dds_site_ = site;
    received_ = std::chrono::steady_clock::now();
  } catch (const InputError& e) {
    spdlog::warn("ShipPosition refused: {}", e.what());
  }
}

}  // namespace startrack::daemon
