#include "core/ident/verification_stamp.hpp"

#include <unistd.h>

#include <cstdio>
#include <ctime>
#include <fstream>
#include <sstream>
#include <system_error>

namespace startrack::ident {
namespace {

std::filesystem::path stamp_path(const std::filesystem::path& path) {
  return path.string() + ".verified";
}

std::string identity_line(const struct stat& s, const std::string& checksum_hex) {
  std::ostringstream line;
  line << "startrack-verified 1 dev " << s.st_dev << " ino " << s.st_ino << " size " << s.st_size
       << " mtime " << s.st_mtim.tv_sec << "." << s.st_mtim.tv_nsec << " ctime " << s.st_ctim.tv_sec
       << "." << s.st_ctim.tv_nsec << " checksum " << checksum_hex;
  return line.str();
}

}  // namespace

bool stamp_matches(const std::filesystem::path& path, const struct stat& status,
                   const std::string& checksum_hex) {
  std::ifstream in(stamp_path(path));
  std::string line;
  if (!in || !std::getline(in, line)) return false;
  return line == identity_line(status, checksum_hex);
}

void write_stamp(const std::filesystem::path& path, const struct stat& status,
                 const std::string& checksum_hex) {
  struct timespec now {};
  if (::clock_gettime(CLOCK_REALTIME, &now) != 0) return;
  const double age_s = static_cast<double>(now.tv_sec - status.st_ctim.tv_sec) +
                       1e-9 * static_cast<double>(now.tv_nsec - status.st_ctim.tv_nsec);
  if (!(age_s >= kSettleSeconds)) return;
  const std::filesystem::path target = stamp_path(path);
  const std::filesystem::path temporary =
      target.string() + ".tmp" + std::to_string(static_cast<long>(::getpid()));
  {
    std::ofstream out(temporary, std::ios::trunc);
    if (!out) return;
    out << identity_line(status, checksum_hex) << "\n";
    if (!out.flush()) {
      std::error_code ignored;
      std::filesystem::remove(temporary, ignored);
      return;
    }
  }
  std::error_code error;
  std::filesystem::rename(temporary, target, error);
  if (error) std::filesystem::remove(temporary, error);
}

}  // namespace startrack::ident
