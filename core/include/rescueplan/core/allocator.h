// Process-wide allocator setting for a process that plans again and again with no memory
// budget to keep: the `rescueplan` CLI (local plans, scen, experiments). The core itself never
// calls it (it changes the whole process), and rescueplan-server does not either: there the
// memory budget must bound resident memory, and memory kept in glibc's arenas is outside it
// (docs/decisions.md, "Freed memory and the memory budget").
//
// Why: a plan on a large map set allocates and frees tens to hundreds of MB (an exact plan on
// 1024 x 1024 x 16 holds 128 MB of distance fields). glibc's defaults return that memory to the
// kernel (its dynamic trim and mmap thresholds), and the next plan faults every page in again.
// On the development VM, first-touching 128 MB costs 370-400 ms; writing it again costs about
// 5 ms (docs/performance.md, "Fresh memory").
//
// Thread-safety: call once from main() before other threads allocate.
#pragma once

#include <cstdint>
#include <string>

namespace rescueplan {

struct AllocatorSetting {
  // False where the allocator is not glibc's malloc (e.g. under a sanitizer): nothing was set.
  bool applied = false;
  // Free memory each malloc arena may keep at its top instead of returning it to the kernel.
  std::int64_t keep_bytes = 0;
  // Blocks at least this large are mapped on allocation and unmapped on free.
  std::int64_t mmap_threshold = 0;
  // One line for the log.
  std::string Describe() const;
};

// Keeps up to `keep_bytes` (clamped to [1 MiB, 2^31 - 1]) of freed memory per malloc arena for
// reuse, and serves blocks up to 32 MiB (glibc's largest mmap threshold) from the arenas instead
// of mapping each one afresh. Blocks above 32 MiB are still mapped and unmapped per use.
AllocatorSetting KeepFreedMemory(std::int64_t keep_bytes);

}  // namespace rescueplan
