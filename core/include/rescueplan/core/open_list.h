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
  // Defined inline below: these sit in the inner loop of every search.
  inline void Push(const OpenEntry& e);
  inline OpenEntry Pop();  // Precondition: !Empty().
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

// Binary heap with hole-based sifting (one write per level instead of a swap).
inline void OpenList::Push(const OpenEntry& e) {
  std::size_t i = heap_.size();
  heap_.push_back(e);
  OpenEntry* h = heap_.data();
  while (i > 0) {
    const std::size_t parent = (i - 1) >> 1;
    if (!Before(e, h[parent])) break;
    h[i] = h[parent];
    i = parent;
  }
  h[i] = e;
}

inline OpenEntry OpenList::Pop() {
  OpenEntry* h = heap_.data();
  const OpenEntry top = h[0];
  const OpenEntry last = h[heap_.size() - 1];
  heap_.pop_back();
  const std::size_t n = heap_.size();
  if (n == 0) return top;
  std::size_t i = 0;
  for (;;) {
    std::size_t child = 2 * i + 1;
    if (child >= n) break;
    if (child + 1 < n && Before(h[child + 1], h[child])) ++child;
    if (!Before(h[child], last)) break;
    h[i] = h[child];
    i = child;
  }
  h[i] = last;
  return top;
}

}  // namespace rescueplan
