// Planning during a mission (algorithms.md §10; rules in docs/decisions.md, "Mission loop"): the
// effective map set of a belief, the mission strategies (FREESPACE, most likely, pessimistic,
// fused, exact, auto) planned from the robot's cell, and the closed-loop SimulateMission in
// which a robot drives one cell at a time in a TRUE world, observes with a line-of-sight sensor,
// updates its belief and replans.
//
// Cells are (row, col) as in algorithms.md §2; lengths are cell units unless a name says metres.
// Thread-safety: free functions; they only read their inputs (BeliefFields* arguments are
// updated and must not be shared across threads).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "rescueplan/core/belief.h"
#include "rescueplan/core/goal_fields.h"
#include "rescueplan/core/grid.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/options.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/stop.h"

namespace rescueplan {

// ------------------------------------------------------------------ effective map set

// Why a hypothesis is or is not part of one plan's effective map set.
enum class HypothesisUse {
  kUsed = 0,              // In the effective map set with its posterior weight.
  kNegligible = 1,        // Posterior zero or below kNegligibleRelativeWeight x the largest.
  kRobotCellBlocked = 2,  // The robot's (unknown) cell is blocked in it: it cannot be the world.
  kGoalUnreachable = 3,   // After the overlay the goal cannot be reached from the robot's cell.
};
const char* HypothesisUseName(HypothesisUse u);  // "used", "negligible", ...

struct BeliefMapSet {
  // True when no hypothesis is usable: `maps` then holds one hypothesis, the known world
  // (KnownWorld with prior fixed obstacles, or without them when those wall the goal off).
  bool fallback = false;
  std::string fallback_reason;  // Why, in words; empty unless fallback.
  // Effective hypotheses (overlay applied), posterior weights; never null on success.
  std::shared_ptr<const MapSet> maps;
  std::vector<int> source;         // Prior index of each hypothesis of `maps` (empty on fallback).
  std::vector<HypothesisUse> use;  // Per prior hypothesis.
};

// The map set to plan on from `robot` under `belief`: every usable hypothesis with the overlay
// applied, weighted by its renormalised posterior. `fields`, when given, must follow `belief` for
// this goal and options (their grids and distances are used instead of new searches).
// Errors: robot or goal outside the grid, or robot == goal (kInvalidArgument); robot or goal
// known blocked, or the goal unreachable from the robot even in the known world with unknown
// cells free (kFailedPrecondition); stop-check statuses.
Result<BeliefMapSet> BuildBeliefMapSet(const Belief& belief, Cell robot, Cell goal,
                                       const SearchOptions& options,
                                       const BeliefFields* fields = nullptr,
                                       const StopCheck& stop = NeverStop());

// ------------------------------------------------------------------ mission strategies

enum class MissionStrategyKind {
  kFreeSpace = 0,    // A* on the known world, unknown cells free (prior fixed obstacles known).
  kMostLikely = 1,   // A* on the effective hypothesis with the largest posterior.
  kPessimistic = 2,  // A* with every unknown cell blocked in some usable hypothesis blocked.
  kFused = 3,        // Fused multi-map A* (algorithms.md §4) on the effective map set at `gamma`.
  kExact = 4,  // algorithms.md §7.1's exact plan (least L_w under replan) on the effective map set.
  kAuto = 5,   // Least L_w under replan among the candidates (docs/decisions.md).
};

struct MissionStrategy {
  MissionStrategyKind kind = MissionStrategyKind::kExact;
  double gamma = 1.0;  // For kFused: penalty factor, finite and >= 1.
};

// "freespace", "most_likely", "pessimistic", "fused(1.2)", "exact", "auto".
std::string MissionStrategyLabel(const MissionStrategy& s);

struct MissionPlan {
  Path path;          // robot .. goal, cell indices.
  double length = 0;  // L(path), cell units.
  // L_w under repair = replan over the effective map set (cell units): what the plan expects to
  // drive if the world is one of the usable hypotheses.
  double expected_length = 0;
  std::string planner;  // What planned it: a label, plus "<- <label> had no path" fallbacks.
  bool strategy_fallback = false;  // The requested strategy had no path; another planned.
  bool belief_fallback = false;    // No usable hypothesis: planned on the known world.
  std::string auto_pick;           // For kAuto: the chosen candidate's label.
  std::string fallback_reason;     // Why belief_fallback, in words (else empty).
  std::vector<HypothesisUse> use;  // Per prior hypothesis: how it took part (BeliefMapSet::use).
  std::vector<double> weights;     // Per prior hypothesis: effective weight (0 unless used).
};

// Plans from `robot` to `goal` under `belief`. `fields` (optional, kept in step with the belief
// by the caller) speed up the exact strategy, auto, expected_length and the reachability checks;
// without them each plan computes the used hypotheses' fields (N Dijkstras). Errors, in order:
// bad options or strategy gamma (kInvalidArgument), BuildBeliefMapSet's request checks, fields for
// another goal, map set or move model (kInvalidArgument), then BuildBeliefMapSet's other errors;
// kInternal if no strategy finds a path although the known world has one (a bug).
Result<MissionPlan> PlanUnderBelief(const Belief& belief, Cell robot, Cell goal,
                                    const MissionStrategy& strategy, const PlanOptions& options,
                                    const BeliefFields* fields = nullptr,
                                    const StopCheck& stop = NeverStop());

// L_w under repair = replan (as MissionPlan::expected_length) of `path`, which runs from the
// robot's cell to `goal`, over the effective map set of `belief` from its first cell: what the
// mission's commitment rule compares a new plan with. Errors: a path of fewer than two cells or
// not ending at the goal, fields for another goal (kInvalidArgument); BuildBeliefMapSet's.
Result<double> ExpectedLengthUnderBelief(const Belief& belief, const Path& path, Cell goal,
                                         const SearchOptions& options,
                                         const BeliefFields* fields = nullptr,
                                         const StopCheck& stop = NeverStop());

// ------------------------------------------------------------------ sensor and simulation

// Line-of-sight range sensor: sees cell (r + dr, c + dc) when dr^2 + dc^2 <= radius (radius + 1)
// (radius 1 = the 8 neighbours) and every cell strictly between the two on the Bresenham line
// from the robot's cell to it is free in the true world. The robot's own cell is always seen.
struct SensorModel {
  int radius = 1;  // Cells, >= 1.
};

// The cells the sensor sees from `robot` in `truth`, as an observation of their true values.
Observation Sense(const Grid& truth, Cell robot, const SensorModel& sensor);

// When the robot replans.
enum class ReplanRule {
  kOnChange = 0,   // When a cell on or next to the remaining path became known, or the next step
                   // is known illegal (default).
  kEveryStep = 1,  // After every step.
};

// The commitment rule's margin (algorithms.md §10.10): a replan not forced by a contradiction
// replaces the current plan only when the new plan's expected length is below (1 - margin) x the
// expected length of the current plan's remainder minus kCostEpsilon, both under the belief of
// that moment. 0: any strict improvement switches, a tie or a worse plan never does (measured
// best of 0, 0.02 and 0.1; docs/decisions.md, "Mission loop: commitment").
inline constexpr double kCommitMargin = 0.0;

struct MissionInput {
  std::shared_ptr<const MapSet> maps;  // Hypotheses and prior weights.
  Grid truth;                          // The true world, same size; need not be a hypothesis.
  Cell start;
  Cell goal;
  SensorModel sensor;
  MissionStrategy strategy;
  double mismatch_factor = kDefaultMismatchFactor;  // eps in [0, 1).
  ReplanRule replan = ReplanRule::kOnChange;
  // Most steps driven before giving up (reported, not an error). 0: 4 x rows x cols.
  int step_bound = 0;
  PlanOptions options;       // Move model, corner rule, gamma (auto's fused), exact budget.
  bool record_trace = true;  // Keep the belief trace (weights after every overlay change).
  // The commitment rule (algorithms.md §10.10): keep the current plan unless it is contradicted
  // (a move of its remainder is known illegal) or a new plan is better by kCommitMargin. False:
  // every replan adopts the new plan (the loop before the rule; for comparison only).
  bool commit = true;
  double commit_margin = kCommitMargin;  // The rule's margin, in [0, 1).
};

struct BeliefTraceEntry {
  int step = 0;  // Steps driven when the observation was made (0 = at start).
  int known_cells = 0;
  std::vector<double> weights;  // Posterior per prior hypothesis.
};

// The first observation that made hypothesis `hypothesis` inconsistent (m_i > 0).
struct HypothesisDeath {
  int hypothesis = 0;
  int step = 0;  // Steps driven at that moment.
  Cell robot;    // Where the robot stood.
  Cell cell;     // The first (lowest index) newly observed cell it got wrong.
};

struct MissionResult {
  Path driven;  // start .. end, legal in the true world.
  bool reached_goal = false;
  bool step_bound_hit = false;  // Stopped by the step bound before the goal.
  int steps = 0;                // Moves driven.
  double driven_length = 0;     // Metres.
  double optimal_length = 0;    // Metres: traditional A* on the true world.
  double ratio = 0;             // driven / optimal (>= 1 when the goal is reached).
  int replans = 0;              // Plans made after the first.
  int plan_switches = 0;    // Replans whose plan was adopted (the others kept the current plan).
  int forced_switches = 0;  // Of those, the ones forced by a contradicted current plan.
  int max_cell_visits = 0;  // The most times the robot stood on one cell (the start counts once).
  int belief_fallback_plans = 0;        // Plans made on the known world (no usable hypothesis).
  int strategy_fallback_plans = 0;      // Plans where the strategy had no path and another planned.
  double planning_seconds = 0;          // Wall time in planning (reported, never asserted).
  std::vector<BeliefTraceEntry> trace;  // When record_trace.
  std::vector<HypothesisDeath> deaths;  // In the order they happened.
  std::vector<double> final_weights;    // Posterior per prior hypothesis at the end.
};

// Runs the closed loop (docs/decisions.md, "Mission loop"). Errors: null maps, truth of another
// size, start or goal outside, start == goal, bad eps, radius < 1, negative step bound, bad plan
// options (kInvalidArgument); start or goal blocked in the truth or the goal unreachable from the
// start in it (kFailedPrecondition); stop-check statuses.
Result<MissionResult> SimulateMission(const MissionInput& input,
                                      const StopCheck& stop = NeverStop());

}  // namespace rescueplan
