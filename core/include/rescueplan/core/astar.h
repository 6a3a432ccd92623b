// Traditional A* on one grid (algorithms.md §3) and the Dijkstra distance field used by the replan
// repair and the exact strategy.
//
// Tie rule (algorithms.md §3, shared with the fused and exact searches): the open list orders by f,
// then by smaller h, then by lower row-major cell index; neighbours are generated in the order of
// kNeighbourOffsets; a cell's cost is replaced only when the new one is smaller. Both searches
// here compare costs exactly, as counts of straight and diagonal steps (a + b sqrt(2) ordered
// without rounding), so the rule, not rounding, decides every tie; with the Euclidean heuristic
// f is compared in floating point (docs/decisions.md, "Single-map search").
//
// AStar is a reusable workspace: its per-cell arrays are sized once per grid size and reset with
// generation stamps, so repeated searches allocate nothing per node. One AStar must not be used
// by two threads at once; use one per thread. It can be moved, not copied.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "rescueplan/core/grid.h"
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
  // Shortest path from `start` to `goal` on `grid` (both must be inside; start may be blocked:
  // the repair starts from cells the robot stands on). kNotFound when no path exists;
  // kDeadlineExceeded / kCancelled from the stop check (an empty one never stops).
  Result<SearchResult> Search(const Grid& grid, CellIndex start, CellIndex goal,
                              const SearchOptions& options, const StopCheck& stop = NeverStop());

  AStar();
  ~AStar();
  AStar(AStar&&) noexcept;
  AStar& operator=(AStar&&) noexcept;

 private:
  // Per-cell records and the open list, defined in astar.cpp (the heap is core-private).
  struct Workspace;
  std::unique_ptr<Workspace> ws_;
};

// Distance to `goal` from every cell of `grid` (Dijkstra from the goal; moves are symmetric), in
// cell units, +infinity where unreachable. Blocked cells get +infinity too, except that the
// distance is defined from the cell a robot stands on, so a caller needing d(s) for a blocked s
// must not ask (the repair never does). kDeadlineExceeded / kCancelled from the stop check (an
// empty one never stops).
// Values are exact step counts rounded once, a + b * kSqrt2 (as GoalField's, bit for bit).
// Defined in core/src/distance_field.cpp, as is DistanceFields.
Result<std::vector<double>> DistanceField(const Grid& grid, CellIndex goal,
                                          const SearchOptions& options,
                                          const StopCheck& stop = NeverStop());

// The distance fields of several grids of one size (the hypotheses of a map set) to one goal:
// entry i equals DistanceField(*grids[i], goal, options) bit for bit. Computed together, with
// one set of scratch buffers. kInvalidArgument when the grids differ in size or the goal is
// outside; stop-check statuses as DistanceField.
Result<std::vector<std::vector<double>>> DistanceFields(const std::vector<const Grid*>& grids,
                                                        CellIndex goal,
                                                        const SearchOptions& options,
                                                        const StopCheck& stop = NeverStop());

}  // namespace rescueplan
