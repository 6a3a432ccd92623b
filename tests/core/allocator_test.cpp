// KeepFreedMemory (core/include/rescueplan/core/allocator.h): with it, large freed blocks stay in
// the arena for the next plan instead of going back to the kernel. Each test runs in its own
// process (gtest_discover_tests), so the process-wide setting does not leak into other tests.
#include "rescueplan/core/allocator.h"

#include <gtest/gtest.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

namespace rescueplan {
namespace {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif

TEST(AllocatorTest, FreedLargeBlocksStayInTheArena) {
  const AllocatorSetting s = KeepFreedMemory(std::int64_t(512) << 20);
  if (kSanitized) {
    EXPECT_FALSE(s.applied);
    GTEST_SKIP() << "the sanitizer's allocator ignores mallopt";
  }
#if defined(__GLIBC__)
  ASSERT_TRUE(s.applied) << s.Describe();
  // Twelve 8 MiB blocks, as twelve 1024 x 1024 distance fields; without the setting glibc maps
  // the first ones and unmaps them on free, and trims what it does not keep (default 128 KiB).
  constexpr std::size_t kBlock = std::size_t(8) << 20;
  std::vector<std::unique_ptr<char[]>> blocks;
  for (int i = 0; i < 12; ++i) {
    blocks.emplace_back(new char[kBlock]);
    std::memset(blocks.back().get(), i, kBlock);
  }
  blocks.clear();
  const struct mallinfo2 info = mallinfo2();
  EXPECT_GE(info.fordblks, 64u << 20) << "free bytes kept in the main arena";
  EXPECT_EQ(info.hblkhd, 0u) << "no 8 MiB block should be mapped on its own";
#else
  EXPECT_FALSE(s.applied);
#endif
}

TEST(AllocatorTest, KeptBytesAreClampedAndDescribed) {
  const AllocatorSetting small = KeepFreedMemory(0);
  if (!small.applied) GTEST_SKIP() << small.Describe();
  EXPECT_EQ(small.keep_bytes, std::int64_t(1) << 20);
  const AllocatorSetting large = KeepFreedMemory(std::int64_t(1) << 40);
  EXPECT_EQ(large.keep_bytes, std::int64_t(INT32_MAX));
  EXPECT_EQ(large.mmap_threshold, std::int64_t(32) << 20);
  EXPECT_NE(large.Describe().find("2147483647 freed bytes"), std::string::npos) << large.Describe();
}

}  // namespace
}  // namespace rescueplan
