#include "adapters/dds/participant.hpp"

#include <string>

#include "adapters/dds/dds_error.hpp"

namespace startrack::dds {

Participant::Participant(std::optional<dds_domainid_t> domain_id)
    : entity_(
          check(dds_create_participant(domain_id.value_or(DDS_DOMAIN_DEFAULT), nullptr, nullptr),
                "dds_create_participant(domain " +
                    (domain_id ? std::to_string(*domain_id) : std::string("default")) +
                    "; check CYCLONEDDS_URI)")) {}

dds_domainid_t Participant::domain_id() const {
  dds_domainid_t id = 0;
  check(dds_get_domainid(handle(), &id), "dds_get_domainid");
  return id;
}

}  // namespace startrack::dds
