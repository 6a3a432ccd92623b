// Traditional A* on one grid (SPEC 3) and the Dijkstra distance field used by the replan repair
// and the exact strategy.
//
// Tie rule (SPEC 3, shared with the fused and exact searches): the open list orders by f, then
// by smaller h, then by lower row-major cell index; neighbours are generated in the order of
// kNeighbourOffsets; a cell's cost is replaced only when the new one is smaller by more than
// kCostEpsilon.
//
// AStar is a reusable workspace: its per-cell arrays are sized once per grid size and reset with
// generation stamps, so repeated searches allocate nothing per node. One AStar must not be used
// by two threads at once; use one per thread.
#pragma once

#include <cstdint>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/open_list.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/stop.h"

namespace rescueplan {

struct SearchResult {
  Path path;                     // start .. goal, cell indices.
  double length = 0;             // L(path) in cell units.
  std::uint64_t expansions = 0;  // Nodes popped and closed.
};

class AStar {
 public:
  AStar() = default;

  // Shortest path from `start` to `goal` on `grid` (both must be inside; start may be blocked:
  // the repair starts from cells the robot stands on). kNotFound when no path exists;
  // kDeadlineExceeded / kCancelled from the stop check.
  Result<SearchResult> Search(const Grid& grid, int start, int goal, const SearchOptions& options,
                              const StopCheck& stop = NeverStop());

 private:
  // Per-cell state in one 16-byte record, so a relaxation touches one cache line. `tag` holds a
  // generation stamp (<< 3) and the direction (0..7, kNeighbourOffsets) of the move from the
  // parent, so no parent index is stored. The record is valid only when the stamp is
  // generation_ (open) or generation_ + 1 (closed); every search advances generation_ by 2, so
  // nothing is cleared between searches. `pos` is the cell's slot in heap_ while it is open:
  // an improved cell is moved up in place (decrease-key) rather than pushed again, which keeps
  // the heap free of stale entries (measured 20-40 % faster than lazy deletion on MovingAI maps).
  struct Node {
    double g;
    std::uint32_t tag;
    std::uint32_t pos;
  };
  std::vector<Node> nodes_;
  std::uint32_t generation_ = 0;
  // The open list: a 4-ary heap of 24-byte entries ordered by OpenList::Before's rule (f, then
  // smaller h, then lower cell index), kept private because A* needs no separate tie key and
  // tracks each entry's slot.
  struct HeapEntry {
    std::uint64_t f;  // bit patterns of the non-negative doubles f and h: integer order equals
    std::uint64_t h;  // their order, and integer compares need no NaN (parity) handling
    std::uint32_t node;
  };
  std::vector<HeapEntry> heap_;
  void Prepare(std::size_t cells);
  template <bool kEight, bool kCut, bool kEuclid>
  Status Run(const Grid& grid, int start, int goal, const StopCheck& stop,
             std::uint64_t* expansions);
};

// Distance to `goal` from every cell of `grid` (Dijkstra from the goal; moves are symmetric), in
// cell units, +infinity where unreachable. Blocked cells get +infinity too, except that the
// distance is defined from the cell a robot stands on, so a caller needing d(s) for a blocked s
// must not ask (the repair never does). kDeadlineExceeded / kCancelled from the stop check.
Result<std::vector<double>> DistanceField(const Grid& grid, int goal, const SearchOptions& options,
                                          const StopCheck& stop = NeverStop());

}  // namespace rescueplan
