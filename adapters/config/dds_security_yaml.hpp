#pragma once
// The one reader of a DDS Security identity (adapters/dds/security_files.hpp) from YAML: the
// daemon's `dds.security` section, the file its `dds.security_file` names, and the file
// `startrack monitor` / `calibrate --remote` take with --security (the security.yaml that
// deploy/security/make-security.sh writes beside each identity):
//
//   identity_ca: ../../ca/identity_ca.pem
//   identity_certificate: cert.pem
//   private_key: key.pem
//   permissions_ca: ../../ca/permissions_ca.pem
//   governance: ../../governance.p7s
//   permissions: permissions.p7s
//
// All six keys are required; relative paths resolve against the document's folder. Whether
// the files exist and may be used is adapters/dds/security.hpp's check_security_files.

#include <filesystem>

#include "adapters/config/yaml_reader.hpp"
#include "adapters/dds/security_files.hpp"

namespace startrack::config {

// The six keys of map `r` (no other key allowed). Throws InputError naming the missing or
// unknown key, the file and line.
dds::SecurityFiles read_security_files(MapReader& r);

// The same from a file of its own. Throws InputError naming the file (unreadable, not YAML,
// a missing or unknown key).
dds::SecurityFiles load_security_file(const std::filesystem::path& file);

}  // namespace startrack::config
