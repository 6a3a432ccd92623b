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

std::int64_t EstimateRowsBytes(int rows, int cols, int hypotheses) {
  // Each row: tag (1) + length varint (<= 5) + cols bytes; each summary: a few dozen more.
  return std::int64_t(hypotheses) * (std::int64_t(rows) * (cols + 6) + 64);
}

}  // namespace rescueplan::api
