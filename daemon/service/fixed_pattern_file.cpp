#include "daemon/service/fixed_pattern_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#define XXH_INLINE_ALL
#include <xxhash.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "core/common/input_error.hpp"

namespace startrack::daemon {

namespace {

constexpr char kMagic[8] = {'S', 'T', 'F', 'P', 'M', '1', '\n', '\0'};
constexpr std::size_t kHeaderBytes = 8 + 4 + 4 + 8;
constexpr std::size_t kChecksumBytes = 8;

template <typename T>
void put(std::vector<unsigned char>& out, T value) {
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    out.push_back(
        static_cast<unsigned char>((static_cast<std::uint64_t>(value) >> (8 * i)) & 0xFF));
  }
}

template <typename T>
T get(const unsigned char* p) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return static_cast<T>(v);
}

[[noreturn]] void bad(const std::filesystem::path& file, const std::string& what) {
  throw InputError("fixed-pattern map " + file.string() + ": " + what);
}

[[noreturn]] void io_error(const std::filesystem::path& file, const std::string& what) {
  bad(file, what + ": " + std::strerror(errno));
}

}  // namespace

std::optional<image::FixedPatternMap> read_fixed_pattern_file(
    const std::filesystem::path& file, const image::FixedPatternOptions& options) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) return std::nullopt;
  std::ifstream in(file, std::ios::binary);
  if (!in) bad(file, "cannot be opened");
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                         std::istreambuf_iterator<char>());
  if (bytes.size() < kHeaderBytes + kChecksumBytes) {
    bad(file, std::to_string(bytes.size()) + " bytes: truncated (a map has at least " +
                  std::to_string(kHeaderBytes + kChecksumBytes) + ")");
  }
  if (std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) {
    bad(file, "not a fixed-pattern map (no STFPM1 signature)");
  }
  const auto width_px = get<std::uint32_t>(bytes.data() + 8);
  const auto height_px = get<std::uint32_t>(bytes.data() + 12);
  const auto frames_fed = get<std::uint64_t>(bytes.data() + 16);
  const std::uint64_t pixels = static_cast<std::uint64_t>(width_px) * height_px;
  if (width_px < 3 || height_px < 3 || width_px > 65536 || height_px > 65536) {
    bad(file, "size " + std::to_string(width_px) + " x " + std::to_string(height_px) +
                  " px is not a frame's");
  }
  const std::uint64_t expected = kHeaderBytes + 2 * pixels + kChecksumBytes;
  if (bytes.size() != expected) {
    bad(file, std::to_string(bytes.size()) + " bytes, a " + std::to_string(width_px) + " x " +
                  std::to_string(height_px) + " px map has " + std::to_string(expected) +
                  " (truncated or damaged)");
  }
  const std::size_t body = bytes.size() - kChecksumBytes;
  const std::uint64_t stored = get<std::uint64_t>(bytes.data() + body);
  const std::uint64_t actual = XXH3_64bits(bytes.data(), body);
  if (stored != actual)
    bad(file, "checksum does not match: the file was damaged after it was written");
  std::vector<std::uint16_t> scores(pixels);
  for (std::uint64_t i = 0; i < pixels; ++i) {
    scores[i] = get<std::uint16_t>(bytes.data() + kHeaderBytes + 2 * i);
  }
  return image::FixedPatternMap::from_scores(static_cast<int>(width_px),
                                             static_cast<int>(height_px), frames_fed,
                                             std::move(scores), options);
}

void write_fixed_pattern_file(const std::filesystem::path& file,
                              const image::FixedPatternMap& map) {
  std::vector<unsigned char> bytes(kMagic, kMagic + sizeof kMagic);
  bytes.reserve(kHeaderBytes + 2 * map.scores().size() + kChecksumBytes);
  put<std::uint32_t>(bytes, static_cast<std::uint32_t>(map.width_px()));
  put<std::uint32_t>(bytes, static_cast<std::uint32_t>(map.height_px()));
  put<std::uint64_t>(bytes, map.frames_fed());
  for (const std::uint16_t s : map.scores()) put<std::uint16_t>(bytes, s);
  put<std::uint64_t>(bytes, XXH3_64bits(bytes.data(), bytes.size()));

  const std::filesystem::path dir =
      file.parent_path().empty() ? std::filesystem::path(".") : file.parent_path();
  const std::filesystem::path tmp = file.string() + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) io_error(file, "cannot create " + tmp.string());
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      const int saved = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      errno = saved;
      io_error(file, "write of " + tmp.string() + " failed");
    }
    done += static_cast<std::size_t>(w);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int saved = errno;
    ::unlink(tmp.c_str());
    errno = saved;
    io_error(file, "fsync or close of " + tmp.string() + " failed");
  }
  if (::rename(tmp.c_str(), file.c_str()) != 0) {
    const int saved = errno;
    ::unlink(tmp.c_str());
    errno = saved;
    io_error(file, "rename of " + tmp.string() + " failed");
  }
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) io_error(file, "cannot open its folder " + dir.string() + " for fsync");
  const int rc = ::fsync(dfd);
  const int saved = errno;
  ::close(dfd);
  errno = saved;
  if (rc != 0) io_error(file, "fsync of its folder " + dir.string() + " failed");
}

}  // namespace startrack::daemon
