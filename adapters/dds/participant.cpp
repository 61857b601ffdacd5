#include "adapters/dds/participant.hpp"

#include <string>

#include "adapters/dds/dds_error.hpp"
#include "adapters/dds/qos.hpp"
#include "adapters/dds/security.hpp"
#include "core/common/input_error.hpp"

namespace startrack::dds {

namespace {

dds_entity_t create(std::optional<dds_domainid_t> domain_id,
                    const std::optional<SecurityFiles>& security) {
  const std::string domain =
      "domain " + (domain_id ? std::to_string(*domain_id) : std::string("default"));
  const dds_domainid_t id = domain_id.value_or(DDS_DOMAIN_DEFAULT);
  if (!security) {
    return check(dds_create_participant(id, nullptr, nullptr),
                 "dds_create_participant(" + domain + "; check CYCLONEDDS_URI)");
  }
  check_security_files(*security);
  Qos qos;
  set_security_properties(qos.get(), *security);
  const dds_entity_t rc = dds_create_participant(id, qos.get(), nullptr);
  if (rc >= 0) return rc;
  throw InputError(
      "DDS Security refused the identity " + security->identity_certificate.string() + " (from " +
      security->source + ") on " + domain + ": " + dds_strretcode(rc) +
      ". The certificate must be valid now and signed by identity_ca " +
      security->identity_ca.string() + "; governance " + security->governance.string() +
      " and permissions " + security->permissions.string() + " must be signed by permissions_ca " +
      security->permissions_ca.string() +
      ", unchanged since, and the permissions granted to the certificate's subject and valid "
      "now (Cyclone's message above says which)");
}

}  // namespace

Participant::Participant(std::optional<dds_domainid_t> domain_id,
                         const std::optional<SecurityFiles>& security)
    : security_(security), entity_(create(domain_id, security)) {}

dds_domainid_t Participant::domain_id() const {
  dds_domainid_t id = 0;
  check(dds_get_domainid(handle(), &id), "dds_get_domainid");
  return id;
}

dds_return_t Participant::check_created(dds_return_t rc, std::string_view what) const {
  if (rc == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY && security_) {
    throw InputError(std::string(what) + ": not allowed by DDS Security: the permissions " +
                     security_->permissions.string() + " (from " + security_->source +
                     ") do not grant it to " + security_->identity_certificate.string());
  }
  return check(rc, what);
}

}  // namespace startrack::dds
