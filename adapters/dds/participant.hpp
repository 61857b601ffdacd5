#pragma once
// Participant: membership of one DDS domain (RAII; deleted with everything created on it).
//
// The network configuration comes from Cyclone's CYCLONEDDS_URI environment variable; every
// test, demo and benchmark sets it to config/cyclonedds-loopback.xml (loopback only).

#include <dds/dds.h>

#include <optional>

#include "adapters/dds/entity.hpp"

namespace startrack::dds {

class Participant {
 public:
  // `domain_id`: the DDS domain; nullopt = Cyclone's default (the configuration's, else 0).
  // Throws DdsError when the participant cannot be created (bad configuration, no interface).
  explicit Participant(std::optional<dds_domainid_t> domain_id = std::nullopt);

  dds_entity_t handle() const { return entity_.handle(); }
  dds_domainid_t domain_id() const;

 private:
  Entity entity_;
};

}  // namespace startrack::dds
