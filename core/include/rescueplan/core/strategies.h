// The strategies report (SPEC 6-7): plans one request on a map set with the requested strategy,
// repairs its planning path for every hypothesis, computes opt_path_i, every metric, and when
// asked the same figures for every other strategy (the baselines), so users see which plan is
// better and by how much. This is the one entry point the server and the client call.
//
// Lengths in this header are metres (cell units times the map set's resolution).
// Thread-safety: Plan and EvaluatePath are reentrant (they own their workspaces); the MapSet is
// only read.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/metrics.h"
#include "rescueplan/core/options.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/stop.h"

namespace rescueplan {

enum class StrategyKind {
  kFused = 0,        // Fused multi-map A* at a gamma (SPEC 4).
  kMapK = 1,         // Traditional A* on hypothesis k alone (paper's mapk_planning_path).
  kOptimistic = 2,   // Traditional A* with only fixed obstacles.
  kPessimistic = 3,  // Traditional A* with every random obstacle blocked (may not exist).
  kExact = 4,        // Least L_w under replan, found exactly (SPEC 7.1).
  kAuto = 5,         // The candidate with the least L_w under the report's repair rule (SPEC 7).
};

struct StrategySpec {
  StrategyKind kind = StrategyKind::kFused;
  int map_index = 0;   // For kMapK: 0-based hypothesis index.
  double gamma = 1.0;  // For kFused: penalty factor (>= 1). Other kinds ignore it.
};

// Label used in reports and tables: "fused(1.0)", "map1" (1-based, as the paper numbers maps),
// "optimistic", "pessimistic", "exact", "auto".
std::string StrategyLabel(const StrategySpec& spec);

// What one hypothesis sees of one strategy's planning path.
struct HypothesisOutcome {
  Path obs_path;             // The planning path repaired for this hypothesis (SPEC 5).
  double obs_length = 0;     // L(obs_path_i), metres.
  int conflicts = 0;         // Conflicts the repair met.
  Closeness closeness;       // C_i (metres) and CP_i (percent) against opt_path_i.
  TurnStats turns;           // T, Z, M, S of obs_path_i.
  double cev = 0;            // CEV of obs_path_i over the report's CEV set.
};

struct StrategyResult {
  StrategySpec spec;
  std::string label;
  // OK, or why this strategy has no path: kNotFound (fused open list emptied, no pessimistic
  // path), kResourceExhausted (exact state budget). The figures below are unset when not OK.
  Status status;
  Path planning_path;
  double planning_length = 0;  // L(P), metres.
  std::vector<HypothesisOutcome> per_hypothesis;  // One per hypothesis, in map set order.
  double weighted_length = 0;  // L_w (Formula 9), metres.
  double redundancy = 0;       // R (Formula 10), percent.
  double gap = 0;              // G, percent.
  double closeness_mean = 0;   // Mean of CP_i, percent.
  double closeness_std = 0;    // Population std of CP_i, percent.
  TurnStats planning_turns;    // T, Z, M, S of the planning path itself.
  std::string auto_pick;       // For kAuto: the label of the candidate it chose.
  std::uint64_t expansions = 0;  // Search expansions spent on the planning path.
  double seconds = 0;            // Wall time spent on this strategy (planning and repair).
};

struct PlanRequest {
  Cell start;
  Cell goal;
  PlanOptions options;
  StrategySpec strategy;
  // When true, the report also holds every other strategy of SPEC 7: fused at the requested
  // gamma and at 1.0 / 1.2 / 1.4, every map k, optimistic, pessimistic, exact and auto (each
  // once; the primary is not repeated).
  bool include_baselines = false;
};

struct PlanReport {
  RepairRule repair = RepairRule::kLocal;  // The rule every obs_path of this report used.
  SearchOptions search;
  std::vector<Path> opt_paths;       // opt_path_i per hypothesis (traditional A*).
  std::vector<double> opt_lengths;   // L(opt_path_i), metres.
  double clairvoyant_bound = 0;      // B, metres.
  StrategyResult primary;            // The requested strategy.
  std::vector<StrategyResult> baselines;  // Every other strategy, when asked.
  // Which paths CEV was normalised over, in words (SPEC 6 asks reports to say so).
  std::string cev_set;
  double seconds = 0;                // Wall time of the whole plan.
};

// Validates options and the request (SPEC 2, ValidateRequest), then plans. A primary strategy
// with no path is not an error of Plan: the report says so in primary.status, except that the
// caller asked for exactly that strategy, so Plan returns its status (kNotFound /
// kResourceExhausted) when the primary has no path. Stop-check statuses abort the whole plan.
Result<PlanReport> Plan(const MapSet& maps, const PlanRequest& request,
                        const StopCheck& stop = NeverStop());

// Scores a caller-supplied path (e.g. drawn by an operator) with the same repair and metrics.
// The path must start at its first cell, end at its last (the goal), be a chain of legal moves of
// the move model in at least the pessimistic sense of adjacency (each step to one of the
// neighbours), and not step into a fixed obstacle; kInvalidArgument names the bad step.
Result<StrategyResult> EvaluatePath(const MapSet& maps, const Path& path, const PlanOptions& options,
                                    const StopCheck& stop = NeverStop());

}  // namespace rescueplan
