#pragma once
// "This file was checked in full and has not changed since": a stamp file PATH.verified next
// to a large read-only file (the pattern database), so the whole-file checksum is computed
// once per file rather than once per process.
//
// The stamp records the file's identity: device, inode, size, modification and status-change
// times (nanoseconds), and the checksum its header claims. Why a matching identity means the
// same bytes:
// - Replacing the file (`startrack db build`, cp, rsync: a new file renamed over the old one)
//   gives a new inode.
// - Writing into it in place (write, truncate, a shared mapping) updates its ctime, which
//   user space cannot set back (utimensat sets mtime and atime only).
// - The kernel stamps ctime from a coarse clock (a few ms per tick), so a write in the same
//   tick as the check could leave ctime unchanged (git's "racy index" problem): a stamp is only
//   written when the file's ctime is at least kSettleSeconds older than the check, so any later
//   write must move it.
// What it does not catch: the storage itself flipping bits after the check (no write through
// the kernel). `startrack db info` and PatternDatabase::Check::kFull still check everything.
// A stamp that cannot be written (read-only folder) just means a full check on every open.

#include <sys/stat.h>

#include <filesystem>
#include <string>

namespace startrack::ident {

inline constexpr double kSettleSeconds = 2.0;

// True when PATH.verified records exactly `status` (of the open file) and `checksum_hex`.
bool stamp_matches(const std::filesystem::path& path, const struct stat& status,
                   const std::string& checksum_hex);

// Records `status` and `checksum_hex` in PATH.verified (temporary file + rename) when the
// file's ctime is kSettleSeconds or more in the past; does nothing otherwise or when the
// folder is not writable.
void write_stamp(const std::filesystem::path& path, const struct stat& status,
                 const std::string& checksum_hex);

}  // namespace startrack::ident
