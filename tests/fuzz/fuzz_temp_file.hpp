#pragma once
// Fuzz-target helper: the readers that take a path (they open, read or mmap the file
// themselves) get the fuzzer's bytes through one temporary file per process, rewritten for
// every input, so the reader under test runs exactly as in production.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>

namespace startrack::fuzz {

// The file, in /dev/shm when it exists (no disk traffic), else in the temp directory; named
// after `stem` and the process id, removed at exit.
inline const std::filesystem::path& temp_input_path(const std::string& stem) {
  static const std::filesystem::path path = [&] {
    const std::filesystem::path dir = std::filesystem::is_directory("/dev/shm")
                                          ? std::filesystem::path("/dev/shm")
                                          : std::filesystem::temp_directory_path();
    return dir / ("startrack-fuzz-" + stem + "-" + std::to_string(::getpid()));
  }();
  static const bool registered = [] {
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove(path, ec);
    });
    return true;
  }();
  (void)registered;
  return path;
}

// Replaces the content of temp_input_path(stem) by `bytes`; returns its path.
inline const std::filesystem::path& write_temp_input(const std::string& stem,
                                                     std::span<const std::uint8_t> bytes) {
  const std::filesystem::path& path = temp_input_path(stem);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) {
    std::perror(path.c_str());
    std::abort();
  }
  return path;
}

}  // namespace startrack::fuzz
