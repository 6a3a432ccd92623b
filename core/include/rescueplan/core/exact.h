// The exact strategy (algorithms.md §7.1, beyond the paper): the path with the least expected
// driven length L_w under repair = replan, found by A* over (cell, alive set) states, with
// per-hypothesis distance-to-goal fields as the heuristic. Alive sets are 64-bit masks (up to
// kMaxHypotheses).
//
// Thread-safety: a free function; safe to call from many threads at once (each thread reuses its
// own thread_local workspace, freed after a plan when it grew above 32 MB). The stop check must
// not call ExactPlan on the same thread.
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
  Path planning_path;            // start .. goal; may revisit cells.
  double weighted_length = 0;    // L_w under replan, cell units.
  std::uint64_t states = 0;      // (cell, alive set) states created.
  std::uint64_t expansions = 0;  // States popped and closed.
};

// `distance_fields` may hold the N DistanceField results to the goal (one per hypothesis) when
// the caller has them already; pass nullptr to compute them. The heuristic option is not used
// (the distance fields are the heuristic); connectivity and corner cutting are.
// Errors: kInvalidArgument for start or goal outside the grid, start == goal, state_budget 0, or
// distance fields of the wrong count or size or not to this goal; kFailedPrecondition naming
// the hypothesis (index and name) and cell when start or goal is blocked or the goal is
// unreachable in some hypothesis;
// kResourceExhausted when more than `state_budget` states would be created ("exact search
// exceeded its state budget of N states ..."); stop-check statuses (polled before the distance
// fields and every kStopPollInterval expansions; an empty stop check never stops).
Result<ExactResult> ExactPlan(const MapSet& maps, CellIndex start, CellIndex goal,
                              const SearchOptions& options, std::uint64_t state_budget,
                              const std::vector<std::vector<double>>* distance_fields = nullptr,
                              const StopCheck& stop = NeverStop());

// The same with the fields given by pointer (one per hypothesis, none null), so a caller that
// keeps fields elsewhere (the mission loop's BeliefFields) need not copy them.
Result<ExactResult> ExactPlanWithFields(
    const MapSet& maps, CellIndex start, CellIndex goal, const SearchOptions& options,
    std::uint64_t state_budget, const std::vector<const std::vector<double>*>& distance_fields,
    const StopCheck& stop = NeverStop());

}  // namespace rescueplan
