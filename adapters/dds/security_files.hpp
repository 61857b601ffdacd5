#pragma once
// The DDS Security identity of one participant: the six files of OMG DDS Security 1.1's
// builtin plugins (Cyclone DDS's libdds_security_auth / _ac / _crypto), as made by
// deploy/security/make-security.sh (docs/operations.md "DDS Security").
//
// A plain description (no Cyclone types), so that configuration readers (daemon/config,
// adapters/config/dds_security_yaml.hpp, the CLI's options) can fill it without DDS;
// adapters/dds/security.hpp checks the files and hands them to a Participant.

#include <filesystem>
#include <string>

namespace startrack::dds {

struct SecurityFiles {
  std::filesystem::path identity_ca;           // PEM: the CA that signs every identity
  std::filesystem::path identity_certificate;  // PEM: this participant's X.509 certificate
  std::filesystem::path private_key;           // PEM: its private key (not world-readable)
  std::filesystem::path permissions_ca;        // PEM: the CA that signs governance, permissions
  std::filesystem::path governance;            // S/MIME signed governance document (.p7s)
  std::filesystem::path permissions;           // S/MIME signed permissions of this identity
  // Where the paths came from, for messages: e.g. "dds.security in /etc/startrack/
  // startrackd.yaml", "--security engineer/security.yaml".
  std::string source;
};

}  // namespace startrack::dds
