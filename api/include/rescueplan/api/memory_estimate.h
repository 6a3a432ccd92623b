// memory_estimate: how many bytes a request will make the server hold, computed from the request
// and the session before any of it is allocated, so the server can charge its memory budget up
// front (server/include/rescueplan/server/memory_budget.h) and refuse with RESOURCE_EXHAUSTED
// instead of running past its limit. Every estimate is an upper bound of the big allocations of the
// core routine it names (grids, search records, distance fields, sample pools), read off the core's
// data structures; small per-call objects (messages, strings, paths) are the fixed overhead the
// docs/deploy.md documents ("The memory budget").
//
// Thread-safety: pure functions.
#pragma once

#include <cstdint>

#include "rescueplan/api/handlers.h"
#include "rescueplan/api/mission.h"
#include "rescueplan/api/session.h"
#include "rescueplan/core/map_set.h"

namespace rescueplan::api {

// MapSet::MemoryBytes of a map set of `hypotheses` grids of `cells` cells (about: names of up
// to 64 bytes included).
std::int64_t EstimateMapSetBytes(std::int64_t cells, int hypotheses);

// Plan: the searches' workspaces beyond the session's map set (A*, fused records, distance
// fields for the replan repair and the exact strategy, the exact strategy's states).
std::int64_t EstimatePlanBytes(const PlanCall& call, const MapSet& maps);
// EvaluatePath: the repair's workspaces (A*, distance fields under the replan rule).
std::int64_t EstimateEvaluateBytes(const EvaluateCall& call, const MapSet& maps);
// GenerateHypotheses: the sample pool (bitsets over the cells an uncertain obstacle covers, held
// twice while they are pooled), the clustering's arrays and the generated map set.
std::int64_t EstimateGenerateBytes(const GenerateCall& call);

// One plan under a belief (Plan on a session with a belief, Observe's plan; algorithms.md §10.5,
// §10.6): the known world and its A*, the strategy's workspaces (fused records, the exact states)
// and, when `with_fields` is false (no replanning cache entry holds the belief's goal fields),
// what PlanUnderBelief then builds itself: every effective grid, the effective map set, the
// reachability A* and one goal field per hypothesis.
std::int64_t EstimateBeliefPlanBytes(const BeliefPlanCall& call, const MapSet& maps,
                                     bool with_fields);
// SimulateMission: the mission's belief and goal fields (its own, one per hypothesis, with the
// effective grids and map set), the truth, the optimum's A*, the loop's per-cell arrays, the
// driven path and trace at their bounds, and one plan's workspaces at a time (with fields).
std::int64_t EstimateSimulateBytes(const SimulateCall& call);

// Bytes of the text rows GetSession / GenerateHypotheses would send for `hypotheses` grids of
// rows x cols (each row a string field: cols bytes plus its tag and length).
std::int64_t EstimateRowsBytes(int rows, int cols, int hypotheses);

}  // namespace rescueplan::api
