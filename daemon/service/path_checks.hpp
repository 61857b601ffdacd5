#pragma once
// What `startrackd --check-config` asks of the directories the configuration names beyond
// their syntax: that the daemon will be able to write in them (daemon/service
// check_service_config). Real probes, not permission bits: root passes access(W_OK) on /proc
// and on a read-only mount's directories alike, yet cannot create a file there.

#include <filesystem>
#include <string>

namespace startrack::daemon {

// Throws InputError unless a file can be created in `dir` (created and removed at once), or
// `dir` does not exist yet and one can be created in its nearest existing ancestor (the
// daemon creates it when first needed). `key` names the setting (e.g. "state_dir"), `what`
// what it is for ("the state directory"), `source` the configuration file.
void check_writable_directory(const std::filesystem::path& dir, const std::string& key,
                              const std::string& what, const std::string& source);

}  // namespace startrack::daemon
