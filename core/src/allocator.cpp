#include "rescueplan/core/allocator.h"

#include <algorithm>
#include <climits>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace rescueplan {

namespace {

// The sanitizers bring their own allocator, on which mallopt has no effect.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitizerAllocator = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
constexpr bool kSanitizerAllocator = true;
#else
constexpr bool kSanitizerAllocator = false;
#endif
#else
constexpr bool kSanitizerAllocator = false;
#endif

constexpr std::int64_t kMmapThreshold = std::int64_t(32) << 20;  // glibc's maximum on 64 bits

}  // namespace

std::string AllocatorSetting::Describe() const {
  if (!applied) return "allocator: default (not glibc's malloc, or under a sanitizer)";
  return "allocator: each malloc arena keeps up to " + std::to_string(keep_bytes) +
         " freed bytes for reuse; blocks up to " + std::to_string(mmap_threshold) +
         " bytes come from the arenas";
}

AllocatorSetting KeepFreedMemory(std::int64_t keep_bytes) {
  AllocatorSetting s;
  s.keep_bytes = std::clamp<std::int64_t>(keep_bytes, std::int64_t(1) << 20, INT_MAX);
#if defined(__GLIBC__)
  if (!kSanitizerAllocator) {
    // Setting either threshold also turns off glibc's dynamic adjustment of both.
    s.applied = mallopt(M_TRIM_THRESHOLD, int(s.keep_bytes)) == 1 &&
                mallopt(M_MMAP_THRESHOLD, int(kMmapThreshold)) == 1;
    s.mmap_threshold = kMmapThreshold;
  }
#endif
  if (!s.applied) s.keep_bytes = s.mmap_threshold = 0;
  return s;
}

}  // namespace rescueplan
