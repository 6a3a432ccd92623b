// The exact strategy (SPEC 7.1, beyond the paper): the path with the least expected driven length
// L_w under repair = replan, found by A* over (cell, alive set) states, with per-hypothesis
// distance-to-goal fields as the heuristic. Alive sets are 64-bit masks (up to kMaxHypotheses).
//
// Thread-safety: a free function that owns its workspace.
#pragma once

#include <cstdint>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/options.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/stop.h"

namespace rescueplan {

struct ExactResult {
  Path planning_path;               // start .. goal; may revisit cells.
  double weighted_length = 0;       // L_w under replan, cell units.
  std::uint64_t states = 0;         // (cell, alive set) states created.
  std::uint64_t expansions = 0;     // States popped and closed.
};

// `distance_fields` may hold the N DistanceField results to the goal (one per hypothesis) when
// the caller has them already; pass nullptr to compute them. kResourceExhausted when more than
// `state_budget` states would be created ("exact search exceeded its state budget of N states");
// stop-check statuses.
Result<ExactResult> ExactPlan(const MapSet& maps, int start, int goal, const SearchOptions& options,
                              std::uint64_t state_budget,
                              const std::vector<std::vector<double>>* distance_fields = nullptr,
                              const StopCheck& stop = NeverStop());

}  // namespace rescueplan
