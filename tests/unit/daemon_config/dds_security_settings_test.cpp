// DDS Security configuration: the daemon's dds.security / dds.security_file
// (daemon/config), the one security-file reader (adapters/config/dds_security_yaml), the
// checks of --check-config and of every secured participant (adapters/dds/security:
// files exist, the key not world-readable, each error naming the key, the file and where
// it was given), and the CLI's --security / six options / $STARTRACK_DDS_SECURITY
// (tools/startrack/dds_security_options).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "adapters/config/dds_security_yaml.hpp"
#include "adapters/dds/security.hpp"
#include "core/common/input_error.hpp"
#include "daemon/config/settings.hpp"
#include "tests/unit/daemon_config/temp_dir.hpp"
#include "tools/startrack/dds_security_options.hpp"

namespace startrack {
namespace {

namespace fs = std::filesystem;

using test::TempDir;

const char* kModelAndSource = R"(
sensor_model: {type: physical, width_px: 1024, height_px: 768, focal_px: 5000}
source: {type: sim, sim: {}}
)";

const char* kSixKeys =
    "identity_ca: ca/identity_ca.pem\nidentity_certificate: id/cert.pem\n"
    "private_key: id/key.pem\npermissions_ca: ca/permissions_ca.pem\n"
    "governance: governance.p7s\npermissions: id/permissions.p7s\n";

// The six files, with the key readable by its owner only.
void make_files(const TempDir& d) {
  for (const char* f : {"ca/identity_ca.pem", "id/cert.pem", "id/key.pem", "ca/permissions_ca.pem",
                        "governance.p7s", "id/permissions.p7s"}) {
    d.write(f, "x\n");
  }
  fs::permissions(d.path() / "id/key.pem", fs::perms::owner_read | fs::perms::owner_write);
}

daemon::Settings parse(const std::string& text, const fs::path& dir) {
  return daemon::parse_settings(YAML::Load(text), "test.yaml", dir);
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void expect_parts(const std::string& message, const std::vector<std::string>& parts) {
  EXPECT_FALSE(message.empty()) << "no error";
  for (const auto& p : parts) {
    EXPECT_NE(message.find(p), std::string::npos) << "\"" << message << "\" lacks \"" << p << "\"";
  }
}

TEST(DdsSecuritySettings, AbsentMeansUnsecured) {
  const TempDir d;
  EXPECT_FALSE(parse(kModelAndSource, d.path()).dds.security.has_value());
  EXPECT_FALSE(parse(std::string(kModelAndSource) + "dds: {security: ~}\n", d.path()).dds.security);
}

TEST(DdsSecuritySettings, InlineSixKeysResolveAgainstTheConfigFolder) {
  const TempDir d;
  std::string text = std::string(kModelAndSource) + "dds:\n  domain_id: 3\n  security:\n";
  std::string keys = kSixKeys;
  for (std::size_t at = 0; at < keys.size(); at = keys.find('\n', at) + 1) keys.insert(at, "    ");
  const daemon::Settings s = parse(text + keys, d.path());
  ASSERT_TRUE(s.dds.security.has_value());
  EXPECT_EQ(s.dds.domain_id, 3);
  EXPECT_EQ(s.dds.security->private_key, d.path() / "id/key.pem");
  EXPECT_EQ(s.dds.security->governance, d.path() / "governance.p7s");
  EXPECT_NE(s.dds.security->source.find("dds.security in test.yaml line"), std::string::npos)
      << s.dds.security->source;
}

TEST(DdsSecuritySettings, MissingOrUnknownKeyIsNamed) {
  const TempDir d;
  expect_parts(error_of([&] {
                 parse(std::string(kModelAndSource) +
                           "dds:\n  security: {identity_ca: a.pem, identity_certificate: b.pem}\n",
                       d.path());
               }),
               {"dds.security.private_key", "missing", "test.yaml"});
  expect_parts(error_of([&] {
                 parse(std::string(kModelAndSource) + "dds:\n  security: {identity_kA: a.pem}\n",
                       d.path());
               }),
               {"dds.security.identity_kA", "unknown", "identity_ca"});
}

TEST(DdsSecuritySettings, SecurityFileIsReadRelativeToItsOwnFolder) {
  const TempDir d;
  const fs::path file = d.write("pki/identities/startrackd-a/security.yaml", kSixKeys);
  const daemon::Settings s =
      parse(std::string(kModelAndSource) +
                "dds: {security_file: pki/identities/startrackd-a/security.yaml}\n",
            d.path());
  ASSERT_TRUE(s.dds.security.has_value());
  EXPECT_EQ(s.dds.security->identity_certificate, file.parent_path() / "id/cert.pem");
  EXPECT_NE(s.dds.security->source.find(file.string()), std::string::npos);

  expect_parts(error_of([&] {
                 parse(std::string(kModelAndSource) + "dds: {security_file: nowhere.yaml}\n",
                       d.path());
               }),
               {"dds.security_file", (d.path() / "nowhere.yaml").string()});
  d.write("bad.yaml", "identity_ca: a.pem\n");
  expect_parts(error_of([&] {
                 parse(std::string(kModelAndSource) + "dds: {security_file: bad.yaml}\n", d.path());
               }),
               {"dds.security_file", "bad.yaml", "identity_certificate", "missing"});
  expect_parts(error_of([&] {
                 parse(std::string(kModelAndSource) +
                           "dds: {security_file: bad.yaml, security: {identity_ca: a}}\n",
                       d.path());
               }),
               {"dds.security_file", "cannot be combined with dds.security"});
}

TEST(DdsSecurityChecks, GoodFilesPassAndEachProblemNamesTheFile) {
  const TempDir d;
  make_files(d);
  const fs::path yaml = d.write("security.yaml", kSixKeys);
  dds::SecurityFiles f = config::load_security_file(yaml);
  EXPECT_EQ(error_of([&] { dds::check_security_files(f); }), "");

  // A world-readable key: refused, the file named.
  fs::permissions(f.private_key, fs::perms::others_read, fs::perm_options::add);
  expect_parts(error_of([&] { dds::check_security_files(f); }),
               {"private_key", f.private_key.string(), "readable by every user", yaml.string()});
  fs::permissions(f.private_key, fs::perms::others_read, fs::perm_options::remove);

  // A missing governance, a directory for permissions.
  fs::remove(f.governance);
  expect_parts(error_of([&] { dds::check_security_files(f); }),
               {"governance", f.governance.string(), "does not exist", yaml.string()});
  d.write("governance.p7s", "x\n");
  f.permissions = d.path() / "id";
  expect_parts(error_of([&] { dds::check_security_files(f); }), {"permissions", "is not a file"});
}

TEST(DdsSecurityChecks, ThePluginsAreWhereTheBuildFoundThem) {
  for (const char* lib :
       {"libdds_security_auth.so", "libdds_security_ac.so", "libdds_security_crypto.so"}) {
    EXPECT_TRUE(fs::is_regular_file(dds::security_plugin_dir() / lib))
        << dds::security_plugin_dir() / lib;
  }
}

TEST(DdsSecurityCli, OneFileSixOptionsOrTheEnvironment) {
  const TempDir d;
  const fs::path yaml = d.write("engineer/security.yaml", kSixKeys);
  ::unsetenv(cli::kSecurityEnv);
  cli::SecurityArgs none;
  EXPECT_FALSE(cli::security_from(none).has_value());

  cli::SecurityArgs file;
  file.file = yaml.string();
  const auto from_file = cli::security_from(file);
  ASSERT_TRUE(from_file.has_value());
  EXPECT_EQ(from_file->permissions, yaml.parent_path() / "id/permissions.p7s");
  EXPECT_NE(from_file->source.find("--security"), std::string::npos);

  ::setenv(cli::kSecurityEnv, yaml.c_str(), 1);
  const auto from_env = cli::security_from(none);
  ::unsetenv(cli::kSecurityEnv);
  ASSERT_TRUE(from_env.has_value());
  EXPECT_NE(from_env->source.find("$STARTRACK_DDS_SECURITY"), std::string::npos);

  cli::SecurityArgs partial;
  partial.identity_certificate = "cert.pem";
  partial.private_key = "key.pem";
  expect_parts(
      error_of([&] { cli::security_from(partial); }),
      {"--identity-certificate, --private-key given", "--identity-ca", "--governance", "missing"});

  cli::SecurityArgs missing_file;
  missing_file.file = (d.path() / "nope.yaml").string();
  expect_parts(error_of([&] { cli::security_from(missing_file); }), {"nope.yaml", "--security"});
}

}  // namespace
}  // namespace startrack
