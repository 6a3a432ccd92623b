// Repair of a planning path into obs_path_i, what the robot drives if hypothesis i is the true
// world (algorithms.md §5): the paper's local A* detour with loop cutting after the discovery
// point, or a full replan to the goal at the first conflict.
//
// Thread-safety: free functions; the AStar workspace passed in must not be shared across threads.
#pragma once

#include <vector>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/grid.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/options.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/stop.h"

namespace rescueplan {

struct RepairResult {
  Path obs_path;            // Legal in the hypothesis; starts at c_0, ends at the goal.
  double length = 0;        // L(obs_path) in cell units.
  int conflicts = 0;        // How many conflicts were met and repaired (0: path legal as it is).
  int first_conflict = -1;  // Step j of the first conflict (c_{j-1} -> c_j), -1 when none.
};

// Repairs `planning_path` (c_0 = start .. c_k = goal) for hypothesis `grid` by `rule`.
// For kReplan, `distance_to_goal` may hold the hypothesis' DistanceField (then no search is
// needed for the length; the path is still built with A*); pass nullptr to compute on demand.
// kInternal if the path is empty, leaves the grid, does not start and end free or is not a chain
// of moves; kInvalidArgument if `distance_to_goal` does not have one entry per cell; kNotFound
// (only without the algorithms.md §2 checks) if the goal cannot be reached from a discovery point;
// stop-check statuses (an empty stop check never stops). `first_conflict` is the step index j
// in `planning_path`.
Result<RepairResult> RepairPath(const Grid& grid, const Path& planning_path, RepairRule rule,
                                const SearchOptions& options, AStar& workspace,
                                const std::vector<double>* distance_to_goal = nullptr,
                                const StopCheck& stop = NeverStop());

}  // namespace rescueplan
