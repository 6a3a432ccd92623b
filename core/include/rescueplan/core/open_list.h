// OpenList: the binary-heap priority queue shared by every search of the core (A*, Dijkstra,
// fused A*, exact). Entries are ordered by f, then by smaller h, then by lower key (the row-major
// cell index, or for the exact search cell index then alive mask): SPEC 3's tie rule. Stale
// entries are allowed (lazy deletion): a search skips popped entries whose node is closed.
//
// Thread-safety: none; one per search workspace. Clear() keeps the capacity, so reuse allocates
// nothing once warm.
#pragma once

#include <cstdint>
#include <vector>

namespace rescueplan {

struct OpenEntry {
  double f;
  double h;
  std::uint64_t key;   // tie-break key: lower first (cell index, or cell/mask composite)
  std::uint32_t node;  // caller's node id (cell index or state slot)
};

class OpenList {
 public:
  void Clear() { heap_.clear(); }
  bool Empty() const { return heap_.empty(); }
  std::size_t Size() const { return heap_.size(); }
  void Push(const OpenEntry& e);
  OpenEntry Pop();  // Precondition: !Empty().
  void Reserve(std::size_t n) { heap_.reserve(n); }

  // True when a should pop before b.
  static bool Before(const OpenEntry& a, const OpenEntry& b) {
    if (a.f != b.f) return a.f < b.f;
    if (a.h != b.h) return a.h < b.h;
    return a.key < b.key;
  }

 private:
  std::vector<OpenEntry> heap_;
};

}  // namespace rescueplan
