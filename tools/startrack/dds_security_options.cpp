#include "tools/startrack/dds_security_options.hpp"

#include <cstdlib>
#include <utility>

#include "adapters/config/dds_security_yaml.hpp"
#include "core/common/input_error.hpp"

namespace startrack::cli {

std::vector<CLI::Option*> add_security_options(CLI::App& c, SecurityArgs& a) {
  std::vector<CLI::Option*> options;
  options.push_back(c.add_option(
      "--security", a.file,
      std::string("DDS Security: this identity's security.yaml (the six files below; "
                  "deploy/security/make-security.sh writes one per identity). Default: $") +
          kSecurityEnv + "; none = unsecured"));
  const std::pair<const char*, std::string*> files[] = {
      {"--identity-ca", &a.identity_ca}, {"--identity-certificate", &a.identity_certificate},
      {"--private-key", &a.private_key}, {"--permissions-ca", &a.permissions_ca},
      {"--governance", &a.governance},   {"--permissions", &a.permissions}};
  for (const auto& [name, value] : files) {
    CLI::Option* o = c.add_option(name, *value,
                                  "DDS Security, instead of --security: give all six of "
                                  "--identity-ca, --identity-certificate, --private-key, "
                                  "--permissions-ca, --governance, --permissions");
    o->excludes(options.front());
    options.push_back(o);
  }
  return options;
}

std::optional<dds::SecurityFiles> security_from(const SecurityArgs& a) {
  const std::pair<const char*, const std::string*> files[] = {
      {"--identity-ca", &a.identity_ca}, {"--identity-certificate", &a.identity_certificate},
      {"--private-key", &a.private_key}, {"--permissions-ca", &a.permissions_ca},
      {"--governance", &a.governance},   {"--permissions", &a.permissions}};
  std::string given, missing;
  for (const auto& [name, value] : files) {
    std::string& list = value->empty() ? missing : given;
    list += (list.empty() ? "" : ", ") + std::string(name);
  }
  if (!given.empty()) {
    if (!a.file.empty()) throw InputError("--security cannot be combined with " + given);
    if (!missing.empty()) {
      throw InputError("DDS Security from options: " + given + " given, " + missing +
                       " missing (give all six, or --security FILE)");
    }
    dds::SecurityFiles f;
    f.identity_ca = a.identity_ca;
    f.identity_certificate = a.identity_certificate;
    f.private_key = a.private_key;
    f.permissions_ca = a.permissions_ca;
    f.governance = a.governance;
    f.permissions = a.permissions;
    f.source = "the command line";
    return f;
  }
  std::string file = a.file;
  std::string origin = "--security";
  if (file.empty()) {
    const char* env = std::getenv(kSecurityEnv);
    if (env == nullptr || *env == '\0') return std::nullopt;
    file = env;
    origin = std::string("$") + kSecurityEnv;
  }
  try {
    dds::SecurityFiles f = config::load_security_file(file);
    f.source = origin + " " + f.source;
    return f;
  } catch (const InputError& e) {
    throw InputError("the DDS Security file " + file + " (from " + origin +
                     ") cannot be used: " + e.what());
  }
}

}  // namespace startrack::cli
