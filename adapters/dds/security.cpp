#include "adapters/dds/security.hpp"

#include <unistd.h>

#include <string>
#include <system_error>

#include "core/common/input_error.hpp"

namespace startrack::dds {

std::filesystem::path security_plugin_dir() {
  return STARTRACK_DDS_SECURITY_PLUGIN_DIR;
}

namespace {

struct Plugin {
  const char* prefix;  // "dds.sec.auth" ...
  const char* library;
  const char* init;
  const char* finalize;
};

constexpr Plugin kPlugins[] = {
    {"dds.sec.auth", "libdds_security_auth.so", "init_authentication", "finalize_authentication"},
    {"dds.sec.access", "libdds_security_ac.so", "init_access_control", "finalize_access_control"},
    {"dds.sec.crypto", "libdds_security_crypto.so", "init_crypto", "finalize_crypto"},
};

void check_file(const std::filesystem::path& file, const char* key, const std::string& source) {
  const std::string where = std::string(key) + " " + file.string() +
                            (source.empty() ? std::string() : " (from " + source + ")");
  if (file.empty()) throw InputError(std::string(key) + " is not given (from " + source + ")");
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::status(file, error);
  if (!std::filesystem::exists(status)) throw InputError(where + " does not exist");
  if (!std::filesystem::is_regular_file(status)) throw InputError(where + " is not a file");
  if (::access(file.c_str(), R_OK) != 0) {
    throw InputError(where + " is not readable by this process (user id " +
                     std::to_string(::geteuid()) + ")");
  }
}

std::string file_uri(const std::filesystem::path& file) {
  return "file:" + std::filesystem::absolute(file).lexically_normal().string();
}

}  // namespace

void check_security_files(const SecurityFiles& f) {
  check_file(f.identity_ca, "identity_ca", f.source);
  check_file(f.identity_certificate, "identity_certificate", f.source);
  check_file(f.private_key, "private_key", f.source);
  check_file(f.permissions_ca, "permissions_ca", f.source);
  check_file(f.governance, "governance", f.source);
  check_file(f.permissions, "permissions", f.source);
  std::error_code error;
  const std::filesystem::perms mode = std::filesystem::status(f.private_key, error).permissions();
  if ((mode & std::filesystem::perms::others_read) != std::filesystem::perms::none) {
    throw InputError("private_key " + f.private_key.string() + " (from " + f.source +
                     ") is readable by every user: make it readable by its owner only (chmod "
                     "0600, or 0640 with the service's group)");
  }
  for (const Plugin& p : kPlugins) {
    const std::filesystem::path library = security_plugin_dir() / p.library;
    if (!std::filesystem::is_regular_file(library, error)) {
      throw InputError("the DDS Security plugin " + library.string() +
                       " does not exist (Cyclone DDS's plugins; Debian package libddsc0debian)");
    }
  }
}

void set_security_properties(dds_qos_t* qos, const SecurityFiles& f) {
  for (const Plugin& p : kPlugins) {
    const std::string prefix = p.prefix;
    dds_qset_prop(qos, (prefix + ".library.path").c_str(),
                  (security_plugin_dir() / p.library).c_str());
    dds_qset_prop(qos, (prefix + ".library.init").c_str(), p.init);
    dds_qset_prop(qos, (prefix + ".library.finalize").c_str(), p.finalize);
  }
  dds_qset_prop(qos, "dds.sec.auth.identity_ca", file_uri(f.identity_ca).c_str());
  dds_qset_prop(qos, "dds.sec.auth.identity_certificate", file_uri(f.identity_certificate).c_str());
  dds_qset_prop(qos, "dds.sec.auth.private_key", file_uri(f.private_key).c_str());
  dds_qset_prop(qos, "dds.sec.access.permissions_ca", file_uri(f.permissions_ca).c_str());
  dds_qset_prop(qos, "dds.sec.access.governance", file_uri(f.governance).c_str());
  dds_qset_prop(qos, "dds.sec.access.permissions", file_uri(f.permissions).c_str());
}

}  // namespace startrack::dds
