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

// The weight cut fused uses under a belief (mission planning): a hypothesis below 1e-3 x the
// heaviest posterior is left out of the fused search (see FusedAStar::Search).
inline constexpr double kFusedMinRelativeWeight = 1e-3;

struct FusedResult {
  Path planning_path;            // start .. goal; may cross random obstacles.
  double expected_g = 0;         // E_g(goal) in cell units.
  std::vector<double> g;         // g_i(goal) per hypothesis, cell units (NaN when cut).
  std::uint64_t expansions = 0;  // Cells popped and closed.
};

class FusedAStar {
 public:
  // kNotFound when the open list empties first (algorithms.md §4.5: possible although every
  // hypothesis has a path); kInvalidArgument for gamma < 1 or not finite, or min_relative_weight
  // outside [0, 1]; stop-check statuses (an empty stop check never stops).
  //
  // min_relative_weight: a hypothesis whose weight is below min_relative_weight x the largest
  // weight takes no part (weight 0, never vetoes a move; its g is reported as NaN) and the
  // others' weights are renormalised to sum 1; the heaviest always takes part. 0 (the default,
  // the paper's method) keeps every hypothesis, bit for bit as before. Planning under a belief
  // uses kFusedMinRelativeWeight (docs/decisions.md, "Fused search under a belief: the near-dead
  // cut"): one +inf candidate makes E infinite whatever its weight, so without a cut a hypothesis
  // the observations have all but ruled out can still forbid a move.
  Result<FusedResult> Search(const MapSet& maps, CellIndex start, CellIndex goal,
                             const SearchOptions& options, double gamma,
                             const StopCheck& stop = NeverStop(), double min_relative_weight = 0);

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
