#include "adapters/config/dds_security_yaml.hpp"

namespace startrack::config {

dds::SecurityFiles read_security_files(MapReader& r) {
  r.allow({"identity_ca", "identity_certificate", "private_key", "permissions_ca", "governance",
           "permissions"});
  const auto required = [&](const char* key) {
    const std::optional<std::filesystem::path> p = r.path(key);
    if (!p) {
      r.fail_missing(key,
                     "a DDS Security identity needs identity_ca, identity_certificate, "
                     "private_key, permissions_ca, governance and permissions "
                     "(deploy/security/make-security.sh writes them)");
    }
    return *p;
  };
  dds::SecurityFiles f;
  f.identity_ca = required("identity_ca");
  f.identity_certificate = required("identity_certificate");
  f.private_key = required("private_key");
  f.permissions_ca = required("permissions_ca");
  f.governance = required("governance");
  f.permissions = required("permissions");
  f.source = (r.key_path().empty() ? std::string() : r.key_path() + " in ") + r.where();
  return f;
}

dds::SecurityFiles load_security_file(const std::filesystem::path& file) {
  const YAML::Node root = load_yaml_file(file);
  const std::filesystem::path absolute = std::filesystem::absolute(file).lexically_normal();
  MapReader r(root, "", Origin{file.string(), absolute.parent_path()});
  return read_security_files(r);
}

}  // namespace startrack::config
