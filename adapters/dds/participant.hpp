#pragma once
// Participant: membership of one DDS domain (RAII; deleted with everything created on it).
//
// The network configuration comes from Cyclone's CYCLONEDDS_URI environment variable; every
// test, demo and benchmark sets it to config/cyclonedds-loopback.xml (loopback only).
// With SecurityFiles, the participant is secured by DDS Security (adapters/dds/security.hpp):
// its identity and permissions are its own, given in its QoS, whatever CYCLONEDDS_URI says.

#include <dds/dds.h>

#include <optional>
#include <string_view>

#include "adapters/dds/entity.hpp"
#include "adapters/dds/security_files.hpp"

namespace startrack::dds {

class Participant {
 public:
  // `domain_id`: the DDS domain; nullopt = Cyclone's default (the configuration's, else 0).
  // `security`: the identity (nullopt = unsecured). Throws InputError when a security file is
  // missing, unreadable or a world-readable key (check_security_files), or when the plugins
  // refuse the identity (an expired or foreign certificate, permissions or governance whose
  // signature does not verify: Cyclone's log on stderr says which); DdsError when the
  // participant cannot be created otherwise (bad configuration, no interface).
  explicit Participant(std::optional<dds_domainid_t> domain_id = std::nullopt,
                       const std::optional<SecurityFiles>& security = std::nullopt);

  dds_entity_t handle() const { return entity_.handle(); }
  dds_domainid_t domain_id() const;
  // The identity it runs with (nullopt = unsecured).
  const std::optional<SecurityFiles>& security() const { return security_; }

  // Checks the result `rc` of creating a topic, writer or reader (`what`, e.g.
  // "dds_create_writer(startrack/CalibrationRequest)") on this participant: returns it when
  // >= 0; a refusal by access control (DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) throws InputError
  // naming the permissions file; any other error throws DdsError.
  dds_return_t check_created(dds_return_t rc, std::string_view what) const;

 private:
  std::optional<SecurityFiles> security_;
  Entity entity_;
};

}  // namespace startrack::dds
