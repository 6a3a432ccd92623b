// Improved (fused) multi-map A* (SPEC 4, paper sections 2.3-2.4): one planning_path for the whole
// map set, ordered by f = E_g + h with E_g = sum_i w_i g_i (paper Formulas 4-6), with the
// corner rule, the random-obstacle replacement rule and the penalty factor gamma.
//
// The per-cell g vectors are evaluated for all hypotheses at once from the map set's per-cell
// blocked masks, so N hypotheses cost far less than N searches. FusedAStar is a reusable
// workspace (generation stamps, no allocation per node once warm); one per thread.
#pragma once

#include <cstdint>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/open_list.h"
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
  // kNotFound when the open list empties first (SPEC 4.5: possible although every hypothesis has
  // a path); kInvalidArgument for gamma < 1 or not finite; stop-check statuses.
  Result<FusedResult> Search(const MapSet& maps, int start, int goal, const SearchOptions& options,
                             double gamma, const StopCheck& stop = NeverStop());

 private:
  // Implementation-owned workspace (stamps, g vectors, parents, open list).
  std::vector<std::uint32_t> stamp_;
  std::vector<std::uint32_t> slot_;     // cell -> row of g_ when reached
  std::vector<double> g_;               // slot * N + i
  std::vector<double> eg_;              // E_g per slot
  std::vector<int> parent_;
  std::vector<std::uint8_t> closed_;
  std::uint32_t generation_ = 0;
  OpenList open_;
};

}  // namespace rescueplan
