// The strategies report (algorithms.md §6-7): plans one request on a map set with the requested
// strategy, repairs its planning path for every hypothesis, computes opt_path_i, every metric, and
// when asked the same figures for every other strategy (the baselines), so users see which plan is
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
  kFused = 0,        // Fused multi-map A* at a gamma (algorithms.md §4).
  kMapK = 1,         // Traditional A* on hypothesis k alone (paper's mapk_planning_path).
  kOptimistic = 2,   // Traditional A* with only fixed obstacles.
  kPessimistic = 3,  // Traditional A* with every random obstacle blocked (may not exist).
  kExact = 4,        // Least L_w under replan, found exactly (algorithms.md §7.1).
  kAuto = 5,  // The candidate with the least L_w under the report's repair rule (algorithms.md §7).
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
  Path obs_path;          // The planning path repaired for this hypothesis (algorithms.md §5).
  double obs_length = 0;  // L(obs_path_i), metres.
  int conflicts = 0;      // Conflicts the repair met.
  Closeness closeness;    // C_i (metres) and CP_i (percent) against opt_path_i.
  TurnStats turns;        // T, Z, M, S of obs_path_i.
  double cev = 0;         // CEV of obs_path_i over the report's CEV set.
};

struct StrategyResult {
  StrategySpec spec;
  std::string label;
  // OK, or why this strategy has no path: kNotFound (fused open list emptied, no pessimistic
  // path), kResourceExhausted (exact state budget). The figures below are unset when not OK.
  Status status;
  Path planning_path;
  double planning_length = 0;                     // L(P), metres.
  std::vector<HypothesisOutcome> per_hypothesis;  // One per hypothesis, in map set order.
  double weighted_length = 0;                     // L_w (Formula 9), metres.
  double redundancy = 0;                          // R (Formula 10), percent.
  double gap = 0;                                 // G, percent.
  double closeness_mean = 0;                      // Mean of CP_i, percent.
  double closeness_std = 0;                       // Population std of CP_i, percent.
  TurnStats planning_turns;                       // T, Z, M, S of the planning path itself.
  std::string auto_pick;                          // For kAuto: the label of the candidate it chose.
  // Search expansions spent on the planning path. For kAuto: the sum over all its candidates
  // (what auto costs when run alone), while the figures above are its pick's.
  std::uint64_t expansions = 0;
  // Wall time spent on this strategy (planning and repair). For kAuto: the sum over all its
  // candidates, counted in full even when the baselines of the same report share them.
  double seconds = 0;
};

struct PlanRequest {
  Cell start;
  Cell goal;
  PlanOptions options;
  // The primary strategy. For kFused its gamma is the requested gamma (validated: finite,
  // >= 1, else kInvalidArgument naming "strategy.gamma"); for other kinds the requested gamma is
  // options.gamma (see RequestedGamma). For kMapK, map_index must name a hypothesis (else
  // kInvalidArgument naming "strategy.map_index").
  StrategySpec strategy;
  // When true, the report also holds every other strategy of algorithms.md §7: fused at the
  // requested gamma and at 1.0 / 1.2 / 1.4, every map k, optimistic, pessimistic, exact and auto
  // (each once; the primary is not repeated).
  bool include_baselines = false;
};

struct PlanReport {
  RepairRule repair = RepairRule::kLocal;  // The rule every obs_path of this report used.
  SearchOptions search;
  std::vector<Path> opt_paths;            // opt_path_i per hypothesis (traditional A*).
  std::vector<double> opt_lengths;        // L(opt_path_i), metres.
  double clairvoyant_bound = 0;           // B, metres.
  StrategyResult primary;                 // The requested strategy.
  std::vector<StrategyResult> baselines;  // Every other strategy, when asked.
  // Which paths CEV was normalised over, in words (algorithms.md §6 asks reports to say so).
  std::string cev_set;
  double seconds = 0;  // Wall time of the whole plan.
};

// The gamma of "fused at the requested gamma" among the baselines and auto's candidates:
// strategy.gamma when the primary is fused, otherwise options.gamma.
double RequestedGamma(const PlanRequest& request);

// Validates options, the strategy and the request (algorithms.md §2, ValidateRequest, whose status
// is returned as it is), then plans.
//
// Auto (algorithms.md §7) picks the least L_w among fused at 1.0 / 1.2 / 1.4 and the requested
// gamma, every map k, optimistic, pessimistic and exact; candidates without a path are skipped. A
// candidate replaces the best so far only when its L_w is lower by more than 1e-9, and the
// candidates are tried fused first by ascending gamma, then map 1..N, optimistic, pessimistic,
// exact: so ties go to fused, then the lower gamma, then the earlier candidate of that order. Under
// repair = local the exact strategy's path (optimal only under replan, algorithms.md §7.1) is
// repaired like any other path.
//
// Baselines, in this order, each once and without the primary: fused at the requested gamma,
// fused at 1.0 / 1.2 / 1.4 (duplicates skipped), map 1..N, optimistic, pessimistic, exact, auto.
// Every strategy is computed once per call; auto reuses the baselines' results.
//
// CEV set (algorithms.md §6): every obs_path of every strategy with a path in the report; auto's
// paths are not added again when its pick is in the report (auto then copies its pick's CEV
// values), and are the set's members when auto is reported alone. PlanReport::cev_set says which.
//
// A baseline with no path is not an error of Plan: the report says so in its status. The caller
// asked for exactly the primary, though, so Plan returns the primary's status (kNotFound /
// kResourceExhausted) when the primary has no path. Stop-check statuses abort the whole plan.
Result<PlanReport> Plan(const MapSet& maps, const PlanRequest& request,
                        const StopCheck& stop = NeverStop());

// Scores a caller-supplied path (e.g. drawn by an operator) with the same repair and metrics.
// The path must start at its first cell, end at its last (the goal), be a chain of legal moves of
// the move model in at least the pessimistic sense of adjacency (each step to one of the
// neighbours), and not step into a fixed obstacle; kInvalidArgument names the bad step.
// Checks, in order: options; the path is non-empty; every cell is inside the grid; at least 2
// cells; each step goes to a neighbour of the move model (no diagonal when 4-connected), does not
// enter a fixed obstacle and, without corner cutting, does not squeeze diagonally past a fixed
// obstacle (a move illegal in every hypothesis); then ValidateRequest(start = first cell,
// goal = last cell). The result has label "evaluated" (its spec is left default and means
// nothing), closeness against opt_path_i, G against B, and CEV normalised over its own N
// obs_paths.
Result<StrategyResult> EvaluatePath(const MapSet& maps, const Path& path,
                                    const PlanOptions& options,
                                    const StopCheck& stop = NeverStop());

// B (algorithms.md §6) of a result that reports no opt paths (an EvaluatePath result): with
// C_i = L(obs_i) - L(opt_i), B = sum_i w_i (L(obs_i) - C_i) = sum_i w_i L(opt_i), through
// ClairvoyantBound. 0 when the result has no per-hypothesis figures.
double ClairvoyantBound(const MapSet& maps, const StrategyResult& result);

}  // namespace rescueplan
