#pragma once
// The DDS Security identity of `startrack monitor` and `startrack calibrate --remote`: one
// file (--security FILE, the security.yaml that deploy/security/make-security.sh writes beside
// each identity; read by adapters/config/dds_security_yaml.hpp), or the six files one by one,
// or the file named by the environment variable STARTRACK_DDS_SECURITY. None of these:
// unsecured (a lab's domain).

#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <vector>

#include "adapters/dds/security_files.hpp"

namespace startrack::cli {

struct SecurityArgs {
  std::string file;  // --security
  std::string identity_ca, identity_certificate, private_key, permissions_ca, governance,
      permissions;
};

inline constexpr const char* kSecurityEnv = "STARTRACK_DDS_SECURITY";

// Adds --security and the six file options to `c`; returns them (e.g. for Option::needs).
std::vector<CLI::Option*> add_security_options(CLI::App& c, SecurityArgs& args);

// The identity the options give, else the one STARTRACK_DDS_SECURITY names, else nullopt.
// Throws InputError for some but not all of the six options, for --security together with
// them, or for a security file that cannot be read (naming the file and the option).
std::optional<dds::SecurityFiles> security_from(const SecurityArgs& args);

}  // namespace startrack::cli
