// Options of the planner (leveldb options.h style): every field has its meaning, units and
// default. Bad values are rejected by ValidateOptions, never clamped silently.
//
// Thread-safety: plain values.
#pragma once

#include <cstdint>

#include "rescueplan/core/status.h"

namespace rescueplan {

// Move model (algorithms.md §2).
enum class Connectivity {
  kEight = 0,  // 8-connected: straight steps cost 1, diagonals sqrt(2) (default).
  kFour = 1,   // 4-connected: straight steps only, cost 1.
};

// Heuristic h(n) to the goal (algorithms.md §3). One report uses one heuristic for every strategy.
enum class Heuristic {
  kMoveModel = 0,  // Octile distance when 8-connected, Manhattan when 4-connected (default).
  kEuclidean = 1,  // Straight-line distance (paper Formula 2).
};

// How a planning path is repaired into obs_path_i (algorithms.md §5).
enum class RepairRule {
  kLocal = 0,   // The paper's local A* detour from s to t, with loop cutting after s (default).
  kReplan = 1,  // At the first conflict, replan optimally to the goal from s.
};

// Options shared by every search of one plan.
struct SearchOptions {
  // Move model. Default: 8-connected.
  Connectivity connectivity = Connectivity::kEight;
  // When false (default), a diagonal move is legal in a hypothesis only if both orthogonal cells
  // beside it are free there (the MovingAI rule). When true, only the target cell must be free.
  bool allow_corner_cutting = false;
  // Heuristic. Default: octile / Manhattan by connectivity.
  Heuristic heuristic = Heuristic::kMoveModel;
};

// Options of a whole plan (strategies report, algorithms.md §7).
struct PlanOptions {
  SearchOptions search;
  // Penalty factor gamma of the fused search (algorithms.md §4, paper 4.3). Must be finite and
  // >= 1. Default 1.0.
  double gamma = 1.0;
  // Repair rule for obs_path_i. Default: local.
  RepairRule repair = RepairRule::kLocal;
  // Upper bound on the (cell, alive set) states the exact strategy may create (algorithms.md §7.1).
  // Must be >= 1. Default 4,000,000 states: about 66 bytes each, so up to ~260 MB of search
  // memory and a few seconds in the worst case measured (docs/performance.md, exact section).
  std::uint64_t exact_state_budget = 4'000'000;
};

// OK, or kInvalidArgument naming the bad field (e.g. "gamma must be finite and >= 1, got 0.5").
Status ValidateOptions(const PlanOptions& options);

const char* ConnectivityName(Connectivity c);  // "eight" / "four"
const char* HeuristicName(Heuristic h);        // "move_model" / "euclidean"
const char* RepairRuleName(RepairRule r);      // "local" / "replan"

}  // namespace rescueplan
