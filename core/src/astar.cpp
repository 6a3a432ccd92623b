#include "rescueplan/core/astar.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <string>

#include "rescueplan/core/cell_text.h"
#include "search_heap.h"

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

using detail::CellEntry;
using detail::CostKey;

}  // namespace

// Per-cell state in one 16-byte record, so a relaxation touches one cache line. `tag` holds a
// generation stamp (<< 3) and the direction (0..7, kNeighbourOffsets) of the move from the
// parent, so no parent index is stored. The record is valid only when the stamp is
// generation (open) or generation + 1 (closed); every search advances generation by 2, so
// nothing is cleared between searches. `pos` is the cell's slot in the heap while it is open:
// an improved cell is moved up in place (decrease-key) rather than pushed again.
struct AStar::Workspace {
  struct Node {
    double g;
    std::uint32_t tag;
    std::uint32_t pos;
  };
  std::vector<Node> nodes;
  std::uint32_t generation = 0;
  detail::SearchHeap<CellEntry> heap;

  void Prepare(std::size_t cells);
  template <bool kEight, bool kCut, bool kEuclid>
  Status Run(const Grid& grid, CellIndex start, CellIndex goal, const StopCheck& stop,
             std::uint64_t* expansions);
};

AStar::AStar() : ws_(std::make_unique<Workspace>()) {}
AStar::~AStar() = default;
AStar::AStar(AStar&&) noexcept = default;
AStar& AStar::operator=(AStar&&) noexcept = default;

void AStar::Workspace::Prepare(std::size_t cells) {
  if (nodes.size() != cells) {
    nodes.assign(cells, Node{0.0, 0, 0});
    generation = 0;
  }
  // Stamps 0 and 1 are never "current", so fresh records read as unreached. The stamp has 29
  // bits; before it would wrap, the records are cleared once instead of ever being misread.
  if (generation >= (1u << 29) - 3) {
    for (Node& n : nodes) n.tag = 0;
    generation = 0;
  }
  generation += 2;
  heap.Clear();
}

// The search proper, specialised on the move model so that the neighbour loop is fully unrolled
// and carries no run-time option tests. Neighbours are visited in kNeighbourOffsets order
// (N, W, E, S, NW, NE, SW, SE). Bounds are tested from the expanded cell's row and column once per
// expansion, not once per neighbour.
template <bool kEight, bool kCut, bool kEuclid>
Status AStar::Workspace::Run(const Grid& grid, CellIndex start, CellIndex goal,
                             const StopCheck& stop, std::uint64_t* expansions) {
  const int rows = grid.rows(), cols = grid.cols();
  const std::uint8_t* blocked = grid.data().data();
  Node* nodes = this->nodes.data();
  auto track = [nodes](std::uint32_t node, std::uint32_t slot) { nodes[node].pos = slot; };
  const std::uint32_t open_stamp = generation << 3, closed_stamp = (generation + 1) << 3;
  const int goal_r = goal / cols, goal_c = goal % cols;
  const int start_r = start / cols, start_c = start % cols;

  {
    Node& s = nodes[start];
    s.g = 0;
    s.tag = open_stamp;
    const double h = H<kEight, kEuclid>(start_r - goal_r, start_c - goal_c);
    heap.Push(CellEntry{CostKey(h), CostKey(h), std::uint32_t(start)}, track);
  }

  std::uint64_t expanded = 0;
  while (!heap.Empty()) {
    const CellEntry e = heap.Pop(track);
    const CellIndex u = CellIndex(e.node);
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
    auto relax = [&](CellIndex v, double step, int vr, int vc, std::uint32_t dir)
                     __attribute__((always_inline)) {
      Node& nv = nodes[v];
      const double ng = gu + step;
      const std::uint32_t st = nv.tag & ~7u;
      if (st == open_stamp) {
        if (ng < nv.g - kCostEpsilon) {
          nv.g = ng;
          nv.tag = open_stamp | dir;
          const double h = H<kEight, kEuclid>(vr - goal_r, vc - goal_c);
          heap.DecreaseKey(nv.pos, CellEntry{CostKey(ng + h), CostKey(h), std::uint32_t(v)},
                           track);
        }
      } else if (st != closed_stamp) {
        nv.g = ng;
        nv.tag = open_stamp | dir;
        const double h = H<kEight, kEuclid>(vr - goal_r, vc - goal_c);
        heap.Push(CellEntry{CostKey(ng + h), CostKey(h), std::uint32_t(v)}, track);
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
      // The diagonal's side cells (and target) are inside when both its straight directions
      // are; free_x says the side cell x is inside and free.
      if (CornerRulePasses(has_n && has_w, free_n, free_w, kCut) && !blocked[u - cols - 1])
        relax(u - cols - 1, kSqrt2, r - 1, c - 1, 4);
      if (CornerRulePasses(has_n && has_e, free_n, free_e, kCut) && !blocked[u - cols + 1])
        relax(u - cols + 1, kSqrt2, r - 1, c + 1, 5);
      if (CornerRulePasses(has_s && has_w, free_s, free_w, kCut) && !blocked[u + cols - 1])
        relax(u + cols - 1, kSqrt2, r + 1, c - 1, 6);
      if (CornerRulePasses(has_s && has_e, free_s, free_e, kCut) && !blocked[u + cols + 1])
        relax(u + cols + 1, kSqrt2, r + 1, c + 1, 7);
    }
  }
  *expansions = expanded;
  return Status::NotFound("no path from " + FormatCellIndex(start, grid.cols()) + " to " +
                          FormatCellIndex(goal, grid.cols()));
}

Result<SearchResult> AStar::Search(const Grid& grid, CellIndex start, CellIndex goal,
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

  Workspace& ws = *ws_;
  ws.Prepare(grid.size());
  const StopCheck& check = stop ? stop : kNeverStop;
  const bool eight = options.connectivity == Connectivity::kEight;
  const bool cut = options.allow_corner_cutting;
  const bool euclid = options.heuristic == Heuristic::kEuclidean;
  Status status;
  std::uint64_t expansions = 0;
  if (eight) {
    if (cut) {
      status = euclid ? ws.Run<true, true, true>(grid, start, goal, check, &expansions)
                      : ws.Run<true, true, false>(grid, start, goal, check, &expansions);
    } else {
      status = euclid ? ws.Run<true, false, true>(grid, start, goal, check, &expansions)
                      : ws.Run<true, false, false>(grid, start, goal, check, &expansions);
    }
  } else {
    status = euclid ? ws.Run<false, false, true>(grid, start, goal, check, &expansions)
                    : ws.Run<false, false, false>(grid, start, goal, check, &expansions);
  }
  if (!status.ok()) return status;

  result.expansions = expansions;
  result.length = ws.nodes[goal].g;
  const int cols = grid.cols();
  for (CellIndex v = goal;;) {
    result.path.push_back(v);
    if (v == start) break;
    const Offset o = kNeighbourOffsets[ws.nodes[v].tag & 7u];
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
Status RunDijkstra(const Grid& grid, CellIndex goal, const StopCheck& stop, double* dist) {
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
      const CellIndex u = CellIndex(bucket[i]);
      if (settled[u]) continue;
      settled[u] = 1;
      ++expanded;
      if (expanded % kStopPollInterval == 0) {
        if (Status s = stop(); !s.ok()) return s;
      }
      const double gu = dist[u];
      const int r = u / cols, c = u - (u / cols) * cols;
      auto relax = [&](CellIndex v, double step) __attribute__((always_inline)) {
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
        // As in A*: the corner rule on the side cells, then the target.
        if (CornerRulePasses(has_n && has_w, free_n, free_w, kCut) && !blocked[u - cols - 1])
          relax(u - cols - 1, kSqrt2);
        if (CornerRulePasses(has_n && has_e, free_n, free_e, kCut) && !blocked[u - cols + 1])
          relax(u - cols + 1, kSqrt2);
        if (CornerRulePasses(has_s && has_w, free_s, free_w, kCut) && !blocked[u + cols - 1])
          relax(u + cols - 1, kSqrt2);
        if (CornerRulePasses(has_s && has_e, free_s, free_e, kCut) && !blocked[u + cols + 1])
          relax(u + cols + 1, kSqrt2);
      }
    }
    pending -= bucket.size();
    bucket.clear();
  }
  return Status::Ok();
}

}  // namespace

Result<std::vector<double>> DistanceField(const Grid& grid, CellIndex goal,
                                          const SearchOptions& options, const StopCheck& stop) {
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
