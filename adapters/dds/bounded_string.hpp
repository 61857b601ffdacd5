#pragma once
// The IDL's bounded strings (string<N>) are char[N + 1] in the C mapping. copy_bounded()
// fills one safely; to_string() reads one back.

#include <cstddef>
#include <cstring>
#include <string>
#include <string_view>

namespace startrack::dds {

// Copies `text` into `dst` (a char[N] of a generated struct, N = bound + 1): at most N - 1
// bytes, always NUL-terminated, the rest of `dst` zeroed. A cut never splits a UTF-8
// multi-byte character. Returns true when `text` was truncated.
template <std::size_t N>
bool copy_bounded(char (&dst)[N], std::string_view text) {
  static_assert(N >= 1);
  std::size_t n = text.size();
  const bool truncated = n > N - 1;
  if (truncated) {
    n = N - 1;
    // Back up over UTF-8 continuation bytes (10xxxxxx) so the cut is at a character start.
    while (n > 0 && (static_cast<unsigned char>(text[n]) & 0xC0U) == 0x80U) --n;
  }
  std::memcpy(dst, text.data(), n);
  std::memset(dst + n, 0, N - n);
  return truncated;
}

// The text held by a bounded string (up to its first NUL, or all N bytes if none).
template <std::size_t N>
std::string to_string(const char (&src)[N]) {
  return std::string(src, strnlen(src, N));
}

}  // namespace startrack::dds
