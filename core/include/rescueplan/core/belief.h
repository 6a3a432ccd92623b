// Belief over a map set during a mission (algorithms.md §10; rules in docs/decisions.md, "Mission
// loop"): the known overlay (every observed cell, free or blocked, overriding every hypothesis) and
// the posterior weights w_i ~ w_i * eps^m_i * (1 - eps)^k_i of the hypotheses, m_i / k_i the
// observed cells hypothesis i got wrong / right and eps the mismatch factor.
//
// The overlay and the per-hypothesis counts are kept incrementally, so an observation costs
// O(observed cells x hypotheses); posterior weights are computed from the counts in log space on
// demand (O(hypotheses)), so long missions never underflow.
//
// Thread-safety: Belief is a value (it shares its immutable prior MapSet). Const methods are safe
// from many threads; Observe, Reset and SetMismatchFactor need exclusive access.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/status.h"

namespace rescueplan {

// The session's default mismatch factor eps (soft belief; 0 would be hard elimination).
inline constexpr double kDefaultMismatchFactor = 0.1;
// A hypothesis whose posterior is below this fraction of the largest posterior is negligible:
// it is reported but left out of planning (docs/decisions.md, "Mission loop").
inline constexpr double kNegligibleRelativeWeight = 1e-12;

// What the overlay knows about one cell.
enum class CellKnowledge : std::int8_t {
  kUnknown = -1,  // Never observed: each hypothesis keeps its own value.
  kFree = 0,      // Observed free: free in every hypothesis while planning.
  kBlocked = 1,   // Observed blocked: blocked in every hypothesis while planning.
};

// A rectangular patch: value k of row j is cell (top_left.row + j, top_left.col + k).
// Values: 0 free, 1 blocked, -1 not observed (a hole, e.g. a cell hidden behind an obstacle).
// Rows may differ in length.
struct ObservedPatch {
  Cell top_left;
  std::vector<std::vector<std::int8_t>> rows;
};

// One call's observation. A cell may appear several times with the same value; with two
// different values it is a contradiction (kInvalidArgument).
struct Observation {
  std::vector<Cell> free_cells;
  std::vector<Cell> blocked_cells;
  std::vector<ObservedPatch> patches;
};

// One cell whose known value an observation changed.
struct CellChange {
  CellIndex index = 0;                             // Row-major cell index.
  CellKnowledge before = CellKnowledge::kUnknown;  // Known value before the call.
  CellKnowledge after = CellKnowledge::kUnknown;   // Known value after (never kUnknown).
};

struct ObserveResult {
  std::vector<CellChange> changes;  // Cells whose known value changed, ascending index.
  int observed_cells = 0;           // Distinct cells in the observation.
  std::uint64_t generation = 0;     // The belief's generation after the call.
};

// Per-hypothesis belief.
struct HypothesisBelief {
  double weight = 0;        // Posterior, normalised over all hypotheses; 0 when eliminated.
  double log_weight = 0;    // ln w_i + m_i ln eps + k_i ln(1 - eps); -inf when eliminated.
  bool consistent = true;   // m_i == 0: agrees with every observed cell.
  int wrong = 0;            // m_i: observed cells this hypothesis has the other value for.
  int right = 0;            // k_i: observed cells this hypothesis has right.
  bool negligible = false;  // Zero, or below kNegligibleRelativeWeight x the largest posterior.
};

struct BeliefSnapshot {
  std::vector<HypothesisBelief> hypotheses;  // In map set order.
  // False when every hypothesis has zero posterior (eps = 0 and each one contradicted):
  // planning then falls back to the known world (docs/decisions.md).
  bool usable = true;
  int known_cells = 0;
  std::uint64_t generation = 0;
  double mismatch_factor = kDefaultMismatchFactor;
};

class Belief {
 public:
  // kInvalidArgument when `prior` is null or eps is not finite or outside [0, 1).
  static Result<Belief> Create(std::shared_ptr<const MapSet> prior,
                               double mismatch_factor = kDefaultMismatchFactor);

  // Validates the whole observation first (every cell inside the grid, patch values in
  // {-1, 0, 1}, no cell with two values), then applies it; on error nothing changes.
  // kInvalidArgument names the first bad cell: outside cells and bad values in input order (free
  // cells, blocked cells, then patches row by row), contradictions by lowest row-major index.
  // A re-observed cell replaces its earlier value. The generation advances when a known value
  // changed.
  Result<ObserveResult> Observe(const Observation& observation);

  // Forgets every observation (the prior weights return). Advances the generation.
  void Reset();

  // Sets eps (kInvalidArgument unless finite and in [0, 1), nothing changed then). The counts
  // are kept, so the posterior follows at once. Advances the generation when eps changes.
  Status SetMismatchFactor(double eps);

  BeliefSnapshot Snapshot() const;
  // Normalised posterior weights in map set order (all 0 when the belief is not usable).
  std::vector<double> PosteriorWeights() const;

  CellKnowledge Known(CellIndex index) const { return CellKnowledge(overlay_[index]); }
  // Per cell, row-major: -1 unknown, 0 free, 1 blocked.
  const std::vector<std::int8_t>& overlay() const { return overlay_; }
  int known_cells() const { return known_cells_; }
  int wrong(int i) const { return wrong_[i]; }
  int right(int i) const { return right_[i]; }
  std::uint64_t generation() const { return generation_; }
  double mismatch_factor() const { return eps_; }
  const MapSet& prior() const { return *prior_; }

 private:
  std::shared_ptr<const MapSet> prior_;
  double eps_ = kDefaultMismatchFactor;
  std::vector<std::int8_t> overlay_;
  std::vector<int> wrong_, right_;
  int known_cells_ = 0;
  std::uint64_t generation_ = 0;

  void Count(CellIndex index, std::int8_t value, int sign);
};

// The known world of a belief: observed cells as observed, unknown cells free, except that, when
// `prior_fixed_known`, an unknown cell blocked in every prior hypothesis (a fixed obstacle) is
// blocked. This is the free-space robot's map and the fallback map (docs/decisions.md).
Grid KnownWorld(const Belief& belief, bool prior_fixed_known);

}  // namespace rescueplan
