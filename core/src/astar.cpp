#include "rescueplan/core/astar.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <string>

#include "rescueplan/core/cell_text.h"

namespace rescueplan {

namespace {

// h(n) exactly as HeuristicDistance computes it, so that every strategy of a report sees
// bit-identical f values and breaks ties the same way (SPEC 3).
template <bool kEight, bool kEuclid>
inline double H(int dr, int dc) {
  if constexpr (kEuclid) {
    return std::sqrt(double(dr) * dr + double(dc) * dc);
  } else {
    return MoveDistance(dr, dc, kEight ? Connectivity::kEight : Connectivity::kFour);
  }
}

// An empty StopCheck means "never stop"; binding to this avoids copying a std::function.
const StopCheck kNeverStop = [] { return Status::Ok(); };

// A*'s open list is a 4-ary heap. The order is OpenList::Before's (f, then smaller h, then lower
// index), written without short-circuit operators so the compiler emits flag arithmetic instead
// of branches: the child comparisons in a sift are unpredictable, and a mispredict costs more
// than the compares. Four children per node: half the depth of a binary heap, and the four 24-byte children of a
// node span two cache lines. Measured on the MovingAI maps against 2: 0-10 % faster.
constexpr std::size_t kArity = 4;

// Keys are the bit patterns of non-negative doubles (costs, never NaN, never -0): as unsigned
// integers they order exactly as the doubles do, and integer compares are cheaper (no parity
// test for NaN) and combine into one 128-bit compare. Measured 10-20 % faster on the heap.
inline std::uint64_t Key(double v) { return std::bit_cast<std::uint64_t>(v); }

template <typename E>
inline bool Less(const E& a, const E& b) {
  __extension__ typedef unsigned __int128 U;  // GCC/Clang; compiles to cmp + sbb
  const U ka = (U(a.f) << 64) | a.h, kb = (U(b.f) << 64) | b.h;
  return (ka < kb) | ((ka == kb) & (a.node < b.node));
}

// Each entry's slot is recorded in its node (`nodes[entry.node].pos`), for decrease-key: an
// improved open cell is sifted up from where it is instead of pushed again. The pop is Floyd's
// bottom-up one: walk the hole from the root to a leaf along the least children, then sift the
// former last entry up from there (it usually belongs near the bottom, so this saves comparing
// against it at every level).
template <typename E, typename N>
inline void SiftUpPos(E* h, N* nodes, std::size_t i, const E& e) {
  while (i > 0) {
    const std::size_t parent = (i - 1) / kArity;
    if (!Less(e, h[parent])) break;
    h[i] = h[parent];
    nodes[h[i].node].pos = std::uint32_t(i);
    i = parent;
  }
  h[i] = e;
  nodes[e.node].pos = std::uint32_t(i);
}
template <typename E, typename N>
inline void PushPos(std::vector<E>& heap, N* nodes, const E& e) {
  const std::size_t i = heap.size();
  heap.push_back(e);
  SiftUpPos(heap.data(), nodes, i, e);
}
template <typename E, typename N>
inline E PopPos(std::vector<E>& heap, N* nodes) {
  E* h = heap.data();
  const E top = h[0];
  const E last = heap.back();
  heap.pop_back();
  const std::size_t n = heap.size();
  if (n == 0) return top;
  std::size_t i = 0;
  for (;;) {
    const std::size_t c = kArity * i + 1;
    if (c + kArity <= n) {
      static_assert(kArity == 4);
      const std::size_t a = c + std::size_t(Less(h[c + 1], h[c]));
      const std::size_t b = c + 2 + std::size_t(Less(h[c + 3], h[c + 2]));
      const std::size_t m = Less(h[b], h[a]) ? b : a;
      h[i] = h[m];
      nodes[h[i].node].pos = std::uint32_t(i);
      i = m;
    } else {
      if (c < n) {
        std::size_t m = c;
        for (std::size_t k = c + 1; k < n; ++k) m = Less(h[k], h[m]) ? k : m;
        h[i] = h[m];
        nodes[h[i].node].pos = std::uint32_t(i);
        i = m;
      }
      break;
    }
  }
  SiftUpPos(h, nodes, i, last);
  return top;
}

}  // namespace

void AStar::Prepare(std::size_t cells) {
  if (nodes_.size() != cells) {
    nodes_.assign(cells, Node{0.0, 0, 0});
    generation_ = 0;
  }
  // Stamps 0 and 1 are never "current", so fresh records read as unreached. The stamp has 29
  // bits; before it would wrap, the records are cleared once instead of ever being misread.
  if (generation_ >= (1u << 29) - 3) {
    for (Node& n : nodes_) n.tag = 0;
    generation_ = 0;
  }
  generation_ += 2;
  heap_.clear();
}

// The search proper, specialised on the move model so that the neighbour loop is fully unrolled
// and carries no run-time option tests. Neighbours are visited in kNeighbourOffsets order
// (N, W, E, S, NW, NE, SW, SE). Bounds are tested from the expanded cell's row and column once per
// expansion, not once per neighbour.
template <bool kEight, bool kCut, bool kEuclid>
Status AStar::Run(const Grid& grid, int start, int goal, const StopCheck& stop,
                  std::uint64_t* expansions) {
  const int rows = grid.rows(), cols = grid.cols();
  const std::uint8_t* blocked = grid.data().data();
  Node* nodes = nodes_.data();
  const std::uint32_t open_stamp = generation_ << 3, closed_stamp = (generation_ + 1) << 3;
  const int goal_r = goal / cols, goal_c = goal % cols;
  const int start_r = start / cols, start_c = start % cols;

  {
    Node& s = nodes[start];
    s.g = 0;
    s.tag = open_stamp;
    const double h = H<kEight, kEuclid>(start_r - goal_r, start_c - goal_c);
    PushPos(heap_, nodes, HeapEntry{Key(h), Key(h), std::uint32_t(start)});
  }

  std::uint64_t expanded = 0;
  while (!heap_.empty()) {
    const HeapEntry e = PopPos(heap_, nodes);
    const int u = int(e.node);
    Node& nu = nodes[u];
    nu.tag = closed_stamp | (nu.tag & 7u);  // keep the parent direction
    ++expanded;
    if (u == goal) {
      *expansions = expanded;
      return Status::Ok();
    }
    if (expanded % kStopPollInterval == 0) {
      if (Status s = stop(); !s.ok()) {
        *expansions = expanded;
        return s;
      }
    }
    const double gu = nu.g;
    const int r = u / cols, c = u - (u / cols) * cols;

    // Relax v, reached from u by a step of cost `step`; (vr, vc) is v's cell.
    // Forced inline: it is called up to 8 times per expansion, and GCC 12 otherwise outlines it
    // (measured: 45 % of the time was the call and its captured-state loads).
    auto relax = [&](int v, double step, int vr, int vc, std::uint32_t dir)
                     __attribute__((always_inline)) {
      Node& nv = nodes[v];
      const double ng = gu + step;
      const std::uint32_t st = nv.tag & ~7u;
      if (st == open_stamp) {
        if (ng < nv.g - kCostEpsilon) {
          nv.g = ng;
          nv.tag = open_stamp | dir;
          const double h = H<kEight, kEuclid>(vr - goal_r, vc - goal_c);
          SiftUpPos(heap_.data(), nodes, nv.pos,
                    HeapEntry{Key(ng + h), Key(h), std::uint32_t(v)});
        }
      } else if (st != closed_stamp) {
        nv.g = ng;
        nv.tag = open_stamp | dir;
        const double h = H<kEight, kEuclid>(vr - goal_r, vc - goal_c);
        PushPos(heap_, nodes, HeapEntry{Key(ng + h), Key(h), std::uint32_t(v)});
      }
    };

    const bool has_n = r > 0, has_s = r < rows - 1, has_w = c > 0, has_e = c < cols - 1;
    const bool free_n = has_n && !blocked[u - cols];
    const bool free_w = has_w && !blocked[u - 1];
    const bool free_e = has_e && !blocked[u + 1];
    const bool free_s = has_s && !blocked[u + cols];
    if (free_n) relax(u - cols, 1.0, r - 1, c, 0);
    if (free_w) relax(u - 1, 1.0, r, c - 1, 1);
    if (free_e) relax(u + 1, 1.0, r, c + 1, 2);
    if (free_s) relax(u + cols, 1.0, r + 1, c, 3);
    if constexpr (kEight) {
      // Without corner cutting both side cells must be free, which also proves the diagonal
      // target is inside; with it, the target's own bounds are tested.
      if ((kCut ? (has_n && has_w) : (free_n && free_w)) && !blocked[u - cols - 1])
        relax(u - cols - 1, kSqrt2, r - 1, c - 1, 4);
      if ((kCut ? (has_n && has_e) : (free_n && free_e)) && !blocked[u - cols + 1])
        relax(u - cols + 1, kSqrt2, r - 1, c + 1, 5);
      if ((kCut ? (has_s && has_w) : (free_s && free_w)) && !blocked[u + cols - 1])
        relax(u + cols - 1, kSqrt2, r + 1, c - 1, 6);
      if ((kCut ? (has_s && has_e) : (free_s && free_e)) && !blocked[u + cols + 1])
        relax(u + cols + 1, kSqrt2, r + 1, c + 1, 7);
    }
  }
  *expansions = expanded;
  return Status::NotFound("no path from " + FormatCellIndex(start, grid.cols()) + " to " +
                          FormatCellIndex(goal, grid.cols()));
}

Result<SearchResult> AStar::Search(const Grid& grid, int start, int goal,
                                   const SearchOptions& options, const StopCheck& stop) {
  const int n = int(grid.size());
  if (start < 0 || start >= n)
    return Status::InvalidArgument("A* start index " + std::to_string(start) + " is outside the " +
                                   std::to_string(grid.rows()) + " x " +
                                   std::to_string(grid.cols()) + " grid");
  if (goal < 0 || goal >= n)
    return Status::InvalidArgument("A* goal index " + std::to_string(goal) + " is outside the " +
                                   std::to_string(grid.rows()) + " x " +
                                   std::to_string(grid.cols()) + " grid");
  if (stop) {
    if (Status s = stop(); !s.ok()) return s;
  }
  SearchResult result;
  if (start == goal) {
    // Nothing to search: the robot is already there (even on a blocked cell: no move is made).
    result.path = {start};
    return result;
  }
  if (grid.Blocked(goal))
    return Status::NotFound("no path from " + FormatCellIndex(start, grid.cols()) + " to " +
                            FormatCellIndex(goal, grid.cols()) + ": the goal is blocked");

  Prepare(grid.size());
  const StopCheck& check = stop ? stop : kNeverStop;
  const bool eight = options.connectivity == Connectivity::kEight;
  const bool cut = options.allow_corner_cutting;
  const bool euclid = options.heuristic == Heuristic::kEuclidean;
  Status status;
  std::uint64_t expansions = 0;
  if (eight) {
    if (cut) {
      status = euclid ? Run<true, true, true>(grid, start, goal, check, &expansions)
                      : Run<true, true, false>(grid, start, goal, check, &expansions);
    } else {
      status = euclid ? Run<true, false, true>(grid, start, goal, check, &expansions)
                      : Run<true, false, false>(grid, start, goal, check, &expansions);
    }
  } else {
    status = euclid ? Run<false, false, true>(grid, start, goal, check, &expansions)
                    : Run<false, false, false>(grid, start, goal, check, &expansions);
  }
  if (!status.ok()) return status;

  result.expansions = expansions;
  result.length = nodes_[goal].g;
  const int cols = grid.cols();
  for (int v = goal;; ) {
    result.path.push_back(v);
    if (v == start) break;
    const Offset o = kNeighbourOffsets[nodes_[v].tag & 7u];
    v -= o.dr * cols + o.dc;
  }
  std::reverse(result.path.begin(), result.path.end());
  return result;
}

namespace {

// Dijkstra from the goal over free cells, as a bucket queue (Dial's algorithm) instead of a heap.
// Moves are symmetric between free cells (the side cells of a diagonal are the same two cells in
// both directions), so expanding u -> v with the forward rule gives the distance from v to the
// goal.
//
// Why buckets are exact here: bucket k holds cells whose tentative distance lies in [k, k+1).
// Every step costs at least 1, so relaxing from a cell of bucket k gives a distance >= k+1
// (in floating point too: d >= k implies fl(d + 1) >= k + 1), i.e. always a later bucket. Hence
// when bucket k is reached no cell in it can still be improved: its distances are final, in any
// order of processing, exactly as in a heap-ordered Dijkstra. Steps cost at most sqrt(2) < 2, so
// only buckets k+1 and k+2 receive entries and a ring of three suffices. A cell improved again
// leaves a stale entry behind, which `settled` skips. Measured 2.5-3x faster than the binary
// heap it replaced (docs/performance.md).
template <bool kEight, bool kCut>
Status RunDijkstra(const Grid& grid, int goal, const StopCheck& stop, double* dist) {
  // Reused on this thread, so repeated fields allocate nothing once warm.
  thread_local std::vector<std::uint32_t> ring[3];
  thread_local std::vector<std::uint8_t> settled;
  for (auto& b : ring) b.clear();
  settled.assign(grid.size(), 0);
  const int rows = grid.rows(), cols = grid.cols();
  const std::uint8_t* blocked = grid.data().data();
  dist[goal] = 0;
  ring[0].push_back(std::uint32_t(goal));
  std::size_t pending = 1;
  std::uint64_t expanded = 0;
  for (std::size_t k = 0; pending > 0; ++k) {
    std::vector<std::uint32_t>& bucket = ring[k % 3];
    // Relaxations only append to the other two buckets, so this one is stable while scanned.
    for (std::size_t i = 0; i < bucket.size(); ++i) {
      const int u = int(bucket[i]);
      if (settled[u]) continue;
      settled[u] = 1;
      ++expanded;
      if (expanded % kStopPollInterval == 0) {
        if (Status s = stop(); !s.ok()) return s;
      }
      const double gu = dist[u];
      const int r = u / cols, c = u - (u / cols) * cols;
      auto relax = [&](int v, double step) __attribute__((always_inline)) {
        const double ng = gu + step;
        if (ng < dist[v] - kCostEpsilon) {
          dist[v] = ng;
          ring[std::size_t(ng) % 3].push_back(std::uint32_t(v));
          ++pending;
        }
      };
      const bool has_n = r > 0, has_s = r < rows - 1, has_w = c > 0, has_e = c < cols - 1;
      const bool free_n = has_n && !blocked[u - cols];
      const bool free_w = has_w && !blocked[u - 1];
      const bool free_e = has_e && !blocked[u + 1];
      const bool free_s = has_s && !blocked[u + cols];
      if (free_n) relax(u - cols, 1.0);
      if (free_w) relax(u - 1, 1.0);
      if (free_e) relax(u + 1, 1.0);
      if (free_s) relax(u + cols, 1.0);
      if constexpr (kEight) {
        if ((kCut ? (has_n && has_w) : (free_n && free_w)) && !blocked[u - cols - 1])
          relax(u - cols - 1, kSqrt2);
        if ((kCut ? (has_n && has_e) : (free_n && free_e)) && !blocked[u - cols + 1])
          relax(u - cols + 1, kSqrt2);
        if ((kCut ? (has_s && has_w) : (free_s && free_w)) && !blocked[u + cols - 1])
          relax(u + cols - 1, kSqrt2);
        if ((kCut ? (has_s && has_e) : (free_s && free_e)) && !blocked[u + cols + 1])
          relax(u + cols + 1, kSqrt2);
      }
    }
    pending -= bucket.size();
    bucket.clear();
  }
  return Status::Ok();
}

}  // namespace

Result<std::vector<double>> DistanceField(const Grid& grid, int goal, const SearchOptions& options,
                                          const StopCheck& stop) {
  const int n = int(grid.size());
  if (goal < 0 || goal >= n)
    return Status::InvalidArgument("distance field goal index " + std::to_string(goal) +
                                   " is outside the " + std::to_string(grid.rows()) + " x " +
                                   std::to_string(grid.cols()) + " grid");
  if (stop) {
    if (Status s = stop(); !s.ok()) return s;
  }
  std::vector<double> dist(grid.size(), std::numeric_limits<double>::infinity());
  // A blocked goal cannot be entered, so nothing reaches it: every distance stays +inf.
  if (grid.Blocked(goal)) return dist;
  const StopCheck& check = stop ? stop : kNeverStop;
  Status status;
  if (options.connectivity == Connectivity::kEight) {
    status = options.allow_corner_cutting ? RunDijkstra<true, true>(grid, goal, check, dist.data())
                                          : RunDijkstra<true, false>(grid, goal, check, dist.data());
  } else {
    status = RunDijkstra<false, false>(grid, goal, check, dist.data());
  }
  if (!status.ok()) return status;
  return dist;
}

}  // namespace rescueplan
