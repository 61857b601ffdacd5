#pragma once
// DDS Security with Cyclone DDS's own plugins: authentication (X.509 identities), access
// control (signed governance and permissions), cryptography. The plugins and the identity are
// given to each participant through its QoS properties (`dds.sec.*`, dds_qset_prop), not
// through the <Security> section of the CYCLONEDDS_URI file: the network configuration stays
// one file for every process, and each process takes its own identity.
//
// The plugin libraries are opened by full path (Debian installs them outside the loader's
// search path, in /usr/lib/<arch>/libddsc0debian/): security_plugin_dir() is the folder
// found at build time (CMake STARTRACK_DDS_SECURITY_PLUGIN_DIR).

#include <dds/dds.h>

#include <filesystem>

#include "adapters/dds/security_files.hpp"

namespace startrack::dds {

// The folder of libdds_security_{auth,ac,crypto}.so.
std::filesystem::path security_plugin_dir();

// Checks what Cyclone cannot explain well: each of the six files exists, is a regular file
// and readable by this process, and the private key is not readable by others (mode o-r).
// Also that the three plugin libraries exist. Throws InputError naming the file, the key it
// was given as (e.g. "private_key") and `files.source`.
void check_security_files(const SecurityFiles& files);

// Sets the dds.sec.* properties of the three plugins and the six files (as file: URIs of
// absolute paths) on `qos`.
void set_security_properties(dds_qos_t* qos, const SecurityFiles& files);

}  // namespace startrack::dds
