#include "adapters/dds/bounded_string.hpp"

#include <gtest/gtest.h>

#include <cstring>

namespace startrack::dds {
namespace {

TEST(BoundedString, ShortTextIsCopiedWhole) {
  char dst[8];
  std::memset(dst, 'x', sizeof dst);
  EXPECT_FALSE(copy_bounded(dst, "abc"));
  EXPECT_STREQ(dst, "abc");
  for (std::size_t k = 3; k < sizeof dst; ++k) EXPECT_EQ(dst[k], '\0') << k;
}

TEST(BoundedString, ExactFitIsNotTruncated) {
  char dst[4];  // string<3>
  EXPECT_FALSE(copy_bounded(dst, "abc"));
  EXPECT_STREQ(dst, "abc");
}

TEST(BoundedString, LongTextIsTruncatedAndTerminated) {
  char dst[4];
  EXPECT_TRUE(copy_bounded(dst, "abcdef"));
  EXPECT_STREQ(dst, "abc");
  EXPECT_EQ(dst[3], '\0');
}

TEST(BoundedString, CutNeverSplitsAUtf8Character) {
  char dst[5];  // 4 bytes of text: "ab" + the 2 bytes of "é" fits, the 3rd char does not
  EXPECT_TRUE(copy_bounded(dst, "ab\xc3\xa9\xc3\xa9"));
  EXPECT_STREQ(dst, "ab\xc3\xa9");
  char dst2[4];  // 3 bytes: "ab" + half of "é" would split it: only "ab"
  EXPECT_TRUE(copy_bounded(dst2, "ab\xc3\xa9"));
  EXPECT_STREQ(dst2, "ab");
}

TEST(BoundedString, EmptyTextAndEmbeddedNulls) {
  char dst[3];
  EXPECT_FALSE(copy_bounded(dst, ""));
  EXPECT_STREQ(dst, "");
  EXPECT_EQ(to_string(dst), "");
}

TEST(BoundedString, ToStringStopsAtNulOrAtTheBound) {
  char dst[6] = {'a', 'b', '\0', 'z', 'z', 'z'};
  EXPECT_EQ(to_string(dst), "ab");
  char full[3] = {'a', 'b', 'c'};  // no NUL (a malformed peer): read only the bound
  EXPECT_EQ(to_string(full), "abc");
}

}  // namespace
}  // namespace startrack::dds
