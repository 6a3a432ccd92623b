// Improved (fused) multi-map A* (algorithms.md §4, paper sections 2.3-2.4): one planning_path for
// the whole map set, ordered by f = E_g + h with E_g = sum_i w_i g_i (paper Formulas 4-6), with the
// corner rule, the random-obstacle replacement rule and the penalty factor gamma.
//
// The per-cell g vectors are evaluated for all hypotheses at once from the map set's per-cell
// blocked masks, so N hypotheses cost far less than N searches. FusedAStar is a reusable
// workspace (generation stamps, no allocation per node once warm); one per thread. It can be
// moved, not copied.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/stop.h"

namespace rescueplan {

struct FusedResult {
  Path planning_path;            // start .. goal; may cross random obstacles.
  double expected_g = 0;         // E_g(goal) in cell units.
  std::vector<double> g;         // g_i(goal) per hypothesis, cell units.
  std::uint64_t expansions = 0;  // Cells popped and closed.
};

class FusedAStar {
 public:
  // kNotFound when the open list empties first (algorithms.md §4.5: possible although every
  // hypothesis has a path); kInvalidArgument for gamma < 1 or not finite; stop-check statuses (an
  // empty stop check never stops).
  Result<FusedResult> Search(const MapSet& maps, CellIndex start, CellIndex goal,
                             const SearchOptions& options, double gamma,
                             const StopCheck& stop = NeverStop());

  // Bytes currently held by the workspace vectors (per-cell state, g-vector slot pool, open list,
  // scratch), counted by capacity. The slot pool grows with the number of expanded cells (plus
  // cells reached by moves legal in some hypotheses only), so this is the peak for the largest
  // search run so far on this workspace.
  std::size_t WorkspaceBytes() const;

  FusedAStar();
  ~FusedAStar();
  FusedAStar(FusedAStar&&) noexcept;
  FusedAStar& operator=(FusedAStar&&) noexcept;

 private:
  // Per-cell state, the g-vector slot pool, the open list and per-N scratch, defined in
  // fused_astar.cpp (the heap is core-private).
  struct Workspace;
  std::unique_ptr<Workspace> ws_;
};

}  // namespace rescueplan
