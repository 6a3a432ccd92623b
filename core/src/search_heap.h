// SearchHeap: the one open list of the core's searches (A*, fused A*, exact), private to core/src.
// algorithms.md §3's tie rule is the entry type's Before: f, then smaller h, then the lower tie key
// (the row-major cell index; for the exact search the cell index and then the alive mask).
//
// A 4-ary heap: half the depth of a binary one, and a node's four 24-byte children span two
// cache lines (measured on the MovingAI maps against 2: 0-10 % faster). The pop is Floyd's
// bottom-up one: the hole walks from the root to a leaf along the least children, then the former
// last entry is sifted up from there (it usually belongs near the bottom, so this saves comparing
// against it at every level). Comparisons are written without short-circuit operators, so the
// compiler emits flag arithmetic instead of branches: the child comparisons of a sift are
// unpredictable, and a mispredict costs more than the compares.
//
// Decrease-key or lazy deletion, chosen per call: every mutating call takes a `track(node, slot)`
// callable that is told each entry's new slot. A search that records slots in its per-node state
// can move an improved entry up in place (DecreaseKey), which keeps the heap free of stale entries
// (measured 20-40 % faster for A* than lazy deletion); one that passes NoSlots pushes again and
// skips stale entries when it pops them.
//
// Thread-safety: none; one per search workspace. Clear() keeps the capacity, so reuse allocates
// nothing once warm.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace rescueplan::detail {

// Costs are non-negative, never NaN and never -0, so their IEEE-754 bit patterns, read as
// unsigned integers, order exactly as the doubles do; integer compares need no NaN (parity) test
// and two of them combine into one 128-bit compare (measured 10-20 % faster on the heap).
inline std::uint64_t CostKey(double cost) { return std::bit_cast<std::uint64_t>(cost); }

__extension__ typedef unsigned __int128 HeapU128;  // GCC/Clang; a compare is cmp + sbb

// Entry of a search whose nodes are cells (A*, fused A*): the cell index is the tie key.
struct CellEntry {
  std::uint64_t f;     // CostKey(f)
  std::uint64_t h;     // CostKey(h)
  std::uint32_t node;  // cell index
  static bool Before(const CellEntry& a, const CellEntry& b) {
    const HeapU128 ka = (HeapU128(a.f) << 64) | a.h, kb = (HeapU128(b.f) << 64) | b.h;
    return (ka < kb) | ((ka == kb) & (a.node < b.node));
  }
};

// Entry with a separate 64-bit tie key (the exact search: cell index, then alive mask).
struct KeyedEntry {
  std::uint64_t f;     // CostKey(f)
  std::uint64_t h;     // CostKey(h)
  std::uint64_t key;   // tie key: lower first
  std::uint32_t node;  // the caller's node id (state slot)
  static bool Before(const KeyedEntry& a, const KeyedEntry& b) {
    const HeapU128 ka = (HeapU128(a.f) << 64) | a.h, kb = (HeapU128(b.f) << 64) | b.h;
    return (ka < kb) | ((ka == kb) & (a.key < b.key));
  }
};

// Entry of a cell search whose whole order fits one 128-bit integer (A* on grids of up to about
// 4096 x 4096 cells, astar.cpp): f, then h, then the cell index in the low 32 bits, so the tie
// rule is a single compare and an entry is 16 bytes instead of 24.
struct PackedCellEntry {
  HeapU128 key;
  static bool Before(const PackedCellEntry& a, const PackedCellEntry& b) { return a.key < b.key; }
};

// The node an entry stands for, for `track`.
inline std::uint32_t NodeOf(const CellEntry& e) { return e.node; }
inline std::uint32_t NodeOf(const KeyedEntry& e) { return e.node; }
inline std::uint32_t NodeOf(const PackedCellEntry& e) { return std::uint32_t(e.key); }

// The `track` of a lazy-deletion search: slots are not recorded.
struct NoSlots {
  void operator()(std::uint32_t /*node*/, std::uint32_t /*slot*/) const {}
};

template <typename Entry>
class SearchHeap {
 public:
  static constexpr std::size_t kArity = 4;

  void Clear() { heap_.clear(); }
  bool Empty() const { return heap_.empty(); }
  std::size_t CapacityBytes() const { return heap_.capacity() * sizeof(Entry); }
  void Release() { std::vector<Entry>().swap(heap_); }

  template <typename Track = NoSlots>
  void Push(const Entry& e, Track track = {}) {
    const std::size_t i = heap_.size();
    heap_.push_back(e);
    SiftUp(heap_.data(), i, e, track);
  }

  // `e` replaces the entry at `slot` and orders no later than it (its f only went down).
  template <typename Track>
  __attribute__((always_inline)) void DecreaseKey(std::size_t slot, const Entry& e, Track track) {
    SiftUp(heap_.data(), slot, e, track);
  }

  // Precondition: !Empty().
  template <typename Track = NoSlots>
  Entry Pop(Track track = {}) {
    Entry* h = heap_.data();
    const Entry top = h[0];
    const Entry last = heap_.back();
    heap_.pop_back();
    const std::size_t n = heap_.size();
    if (n == 0) return top;
    std::size_t i = 0;
    for (;;) {
      const std::size_t c = kArity * i + 1;
      std::size_t m;
      if (c + kArity <= n) {
        static_assert(kArity == 4);
        const std::size_t a = c + std::size_t(Entry::Before(h[c + 1], h[c]));
        const std::size_t b = c + 2 + std::size_t(Entry::Before(h[c + 3], h[c + 2]));
        m = Entry::Before(h[b], h[a]) ? b : a;
      } else if (c < n) {
        m = c;
        for (std::size_t k = c + 1; k < n; ++k) m = Entry::Before(h[k], h[m]) ? k : m;
      } else {
        break;
      }
      h[i] = h[m];
      track(NodeOf(h[i]), std::uint32_t(i));
      i = m;
    }
    SiftUp(h, i, last, track);
    return top;
  }

 private:
  // Forced inline: GCC 12 otherwise calls it out of line from Push, a call per push. `entry` is
  // copied first: through the reference the compiler must assume the stores into the heap may
  // change it, and reloads it at every level.
  template <typename Track>
  __attribute__((always_inline)) static void SiftUp(Entry* h, std::size_t i, const Entry& entry,
                                                    Track& track) {
    const Entry e = entry;
    while (i > 0) {
      const std::size_t parent = (i - 1) / kArity;
      if (!Entry::Before(e, h[parent])) break;
      h[i] = h[parent];
      track(NodeOf(h[i]), std::uint32_t(i));
      i = parent;
    }
    h[i] = e;
    track(NodeOf(e), std::uint32_t(i));
  }

  std::vector<Entry> heap_;
};

}  // namespace rescueplan::detail
