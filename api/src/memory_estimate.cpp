// Up-front memory estimates of the core's routines (see memory_estimate.h). The per-cell and
// per-state figures follow the core's records: AStar::Node (16 bytes) and its heap, FusedAStar's
// CellState (16 bytes), open entries (OpenEntry, 32 bytes) and g rows (8 bytes per hypothesis),
// DistanceField (8 bytes per cell per hypothesis), the exact search's State (24 bytes) with its
// closed flag, hash slots and open entry.
#include "rescueplan/api/memory_estimate.h"

#include <algorithm>

namespace rescueplan::api {
namespace {

constexpr std::int64_t kAStarBytesPerCell = 16 + 32;      // Node + one heap entry.
constexpr std::int64_t kFusedBytesPerCell = 16 + 32 + 8;  // CellState + open entry + eg row.
constexpr std::int64_t kFieldBytesPerCell = 8 + 1 + 4;    // double + settled flag + ring slot.
constexpr std::int64_t kExactBytesPerState = 24 + 1 + 8 + 32;
constexpr std::int64_t kPathBytesPerCell = 4;  // A path is a vector of int.

bool UsesExact(const PlanCall& call) {
  return call.request.include_baselines || call.request.strategy.kind == StrategyKind::kExact ||
         call.request.strategy.kind == StrategyKind::kAuto;
}

bool UsesFused(const PlanCall& call) {
  return call.request.include_baselines || call.request.strategy.kind == StrategyKind::kFused ||
         call.request.strategy.kind == StrategyKind::kAuto;
}

// Distinct (cell, alive set) states the exact search can create: the budget, or fewer when the
// grid cannot hold that many.
std::int64_t ExactStates(std::uint64_t budget, std::int64_t cells, int hypotheses) {
  const int bits = std::min(hypotheses, 40);
  const std::int64_t by_grid =
      cells > (std::int64_t(1) << 62) >> bits ? std::int64_t(1) << 62 : cells << bits;
  return std::min<std::int64_t>(std::int64_t(std::min<std::uint64_t>(budget, 1ull << 62)), by_grid);
}

// The repair of one planning path in every hypothesis, and the paths it returns.
std::int64_t RepairBytes(const MapSet& maps, RepairRule rule) {
  const std::int64_t cells = std::int64_t(maps.cells());
  const std::int64_t n = maps.size();
  std::int64_t bytes = cells * kAStarBytesPerCell + (n + 1) * cells * kPathBytesPerCell / 4;
  if (rule == RepairRule::kReplan) bytes += n * cells * kFieldBytesPerCell;
  return bytes;
}

}  // namespace

std::int64_t EstimateMapSetBytes(std::int64_t cells, int hypotheses) {
  // The grids, the fixed and any-blocked grids, the per-cell blocked masks, names.
  return std::int64_t(sizeof(MapSet)) +
         std::int64_t(hypotheses) * (cells + std::int64_t(sizeof(Hypothesis)) + 80) + 2 * cells +
         8 * cells;
}

std::int64_t EstimatePlanBytes(const PlanCall& call, const MapSet& maps) {
  const std::int64_t cells = std::int64_t(maps.cells());
  const std::int64_t n = maps.size();
  // The optimal path of every hypothesis (one A* workspace, reused), and the fused search (its
  // g rows hold one double per hypothesis for every cell it reaches).
  std::int64_t bytes = cells * kAStarBytesPerCell;
  if (UsesFused(call)) bytes += cells * (kFusedBytesPerCell + 8 * n);
  bytes += RepairBytes(maps, call.request.options.repair);
  if (UsesExact(call)) {
    if (call.request.options.repair != RepairRule::kReplan) bytes += n * cells * kFieldBytesPerCell;
    bytes +=
        ExactStates(call.request.options.exact_state_budget, cells, int(n)) * kExactBytesPerState;
  }
  return bytes;
}

std::int64_t EstimateEvaluateBytes(const EvaluateCall& call, const MapSet& maps) {
  return RepairBytes(maps, call.options.repair) +
         std::int64_t(call.path.size()) * kPathBytesPerCell * (maps.size() + 1);
}

std::int64_t EstimateGenerateBytes(const GenerateCall& call) {
  // The generator's own bound (core, next to the code it bounds), plus the input grids and the
  // map set it returns.
  const std::int64_t cells = std::int64_t(call.prior.rows) * call.prior.cols;
  return EstimateGeneratorBytes(call.prior, call.options) +
         2 * EstimateMapSetBytes(cells, call.options.clusters);
}

namespace {

// A goal field kept per hypothesis (algorithms.md §10.8): its grid byte, step counts and value,
// plus the bucket queue of its computation.
constexpr std::int64_t kGoalFieldBytesPerCell =
    1 + std::int64_t(sizeof(StepCount)) + 8 + kFieldBytesPerCell;

// The strategy's own workspaces under a belief, on a map set of `n` hypotheses.
std::int64_t MissionStrategyBytes(const MissionStrategy& s, const PlanOptions& options,
                                  std::int64_t cells, std::int64_t n) {
  const bool exact = s.kind == MissionStrategyKind::kExact || s.kind == MissionStrategyKind::kAuto;
  const bool fused = exact || s.kind == MissionStrategyKind::kFused;  // exact falls back to fused
  std::int64_t bytes = cells * kAStarBytesPerCell;  // A* (most likely, pessimistic, fallbacks)
  if (fused) bytes += cells * (kFusedBytesPerCell + 8 * n);
  if (exact) bytes += ExactStates(options.exact_state_budget, cells, int(n)) * kExactBytesPerState;
  return bytes;
}

// The known world (two grids while its walled-off case is tried) and a path of every cell.
std::int64_t KnownWorldBytes(std::int64_t cells) { return 2 * cells + cells * kPathBytesPerCell; }

}  // namespace

std::int64_t EstimateBeliefPlanBytes(const BeliefPlanCall& call, const MapSet& maps,
                                     bool with_fields) {
  const std::int64_t cells = std::int64_t(maps.cells());
  const std::int64_t n = maps.size();
  std::int64_t bytes =
      KnownWorldBytes(cells) + MissionStrategyBytes(call.strategy, call.options, cells, n);
  if (!with_fields) {
    // Effective grids, their map set, the reachability A*, a goal field per hypothesis.
    bytes += n * cells + EstimateMapSetBytes(cells, int(n)) + cells * kAStarBytesPerCell +
             n * cells * kGoalFieldBytesPerCell;
  }
  return bytes;
}

std::int64_t EstimateSimulateBytes(const SimulateCall& call) {
  const MissionInput& in = call.input;
  const std::int64_t cells = std::int64_t(in.maps->cells());
  const std::int64_t n = in.maps->size();
  // The belief (overlay) and the truth; the optimum's A*; the loop's plan lookup and visits.
  std::int64_t bytes = cells + cells + cells * kAStarBytesPerCell + 12 * cells;
  // The mission's goal fields with their effective grids and the effective map set they keep.
  bytes += n * cells * kGoalFieldBytesPerCell + cells + cells * (n + 10);
  // One plan at a time, with those fields.
  bytes += KnownWorldBytes(cells) + MissionStrategyBytes(in.strategy, in.options, cells, n);
  // The driven path and the trace (one entry per observation that changed a cell, at most one a
  // step and one per cell, plus the prior's), at their bounds.
  const std::int64_t steps = in.step_bound > 0 ? in.step_bound : 4 * cells;
  bytes += (steps + 1) * kPathBytesPerCell;
  if (in.record_trace) bytes += (std::min(steps, cells) + 2) * (8 * n + 40);
  return bytes;
}

std::int64_t EstimateRowsBytes(int rows, int cols, int hypotheses) {
  // Each row: tag (1) + length varint (<= 5) + cols bytes; each summary: a few dozen more.
  return std::int64_t(hypotheses) * (std::int64_t(rows) * (cols + 6) + 64);
}

}  // namespace rescueplan::api
