// The mission experiment (algorithms.md §10): seeded 50 x 50 scenarios with 3-6 hypotheses made
// from obstacle-level priors, a TRUE world drawn (a) from the hypotheses by weight and (b)
// freshly from the prior (usually none of the hypotheses), and closed-loop missions
// (core SimulateMission) for every strategy and sensor radius, summarised as driven / optimal - 1
// with wins and losses against FREESPACE. Its Markdown section goes into docs/experiments.md.
//
// Determinism: scenario i depends only on (seed, i) (DeriveSeed), each scenario's missions run
// alone, and results are aggregated in index order, so any thread count gives the same output.
// Thread-safety: RunMissionSuite starts its own threads and joins them before it returns; the
// other functions are pure.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "rescueplan/client/experiment/suite.h"
#include "rescueplan/core/grid.h"
#include "rescueplan/core/hypotheses.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/mission.h"
#include "rescueplan/core/status.h"

namespace rescueplan::client::experiment {

struct MissionSuiteOptions {
  int count = 300;            // Scenarios, >= 1.
  std::uint64_t seed = 2026;  // Mission suite seed.
  int threads = 2;            // Worker threads, >= 1 (does not change the results).
  int side = 50;              // Square grids of this side, >= 8.
  int min_hypotheses = 3;     // Scenarios keep 3..6 hypotheses after merging (re-drawn else).
  int max_hypotheses = 6;
  int samples = 100;                    // Generator samples M per scenario.
  std::vector<int> radii = {1, 4, 10};  // Sensor radii, each >= 1.
  // Called after each finished scenario with (done, count), from a worker thread; may be empty.
  std::function<void(int, int)> progress;
};

// Where the true world comes from.
enum TruthSource { kTruthFromHypotheses = 0, kTruthFresh = 1, kTruthSourceCount = 2 };
const char* TruthSourceName(int t);  // "drawn from the hypotheses", "fresh from the prior"

// One strategy of the experiment with its mismatch factor.
struct MissionVariant {
  const char* label;  // "freespace", "most likely (eps 0)", ...
  MissionStrategy strategy;
  double eps;
};
// FREESPACE first (the reference), then the soft strategies, then hard elimination (eps 0).
const std::vector<MissionVariant>& MissionVariants();

// One generated scenario with both true worlds.
struct MissionCase {
  int index = 0;
  int density = 0;               // Index into kDensityLevels.
  int requested_hypotheses = 0;  // Generator K.
  int redraws = 0;  // Scenarios re-drawn (too few hypotheses, no pair, no fresh truth).
  HypothesisPrior prior;
  std::shared_ptr<const MapSet> maps;
  Cell start, goal;
  Grid truth[kTruthSourceCount];
  int truth_hypothesis = 0;  // Which hypothesis truth (a) is.
  int fresh_equals = -1;     // The hypothesis truth (b) equals, or -1 (the usual case).
};
// Scenario `index`; kFailedPrecondition after a bounded number of re-draws.
Result<MissionCase> MakeMissionCase(const MissionSuiteOptions& options, int index);

// The MissionInput of one mission (trace off unless `record_trace`).
MissionInput MissionInputFor(const MissionCase& c, int truth, int radius,
                             const MissionVariant& variant, bool record_trace = false);

// What one mission gave (the experiment's view of a MissionResult).
struct MissionOutcome {
  bool reached_goal = false;
  bool step_bound_hit = false;
  double excess = 0;  // driven / optimal - 1 (only meaningful when reached_goal).
  int steps = 0;
  int replans = 0;
  int deaths = 0;  // Hypotheses that became inconsistent.
  int belief_fallback_plans = 0;
};
MissionOutcome Summarise(const MissionResult& r);

struct MissionScenarioOutcome {
  int index = 0;
  int hypotheses = 0;
  int density = 0;
  int redraws = 0;
  int fresh_equals = -1;
  // missions[(truth * radii + radius index) * variants + variant].
  std::vector<MissionOutcome> missions;
};

// One row of a results table: a strategy over every scenario for one (truth, radius).
struct MissionRow {
  int missions = 0;
  int reached = 0;
  GapStats excess;               // Percent, over missions that reached the goal.
  int wins = 0;                  // Strictly better than FREESPACE (excess lower by more than 1e-9).
  int losses = 0;                // Worse by more than 1e-9 (or FREESPACE reached and this did not).
  int bound_hits = 0;            // Stopped by the step bound.
  int with_belief_fallback = 0;  // Missions with at least one plan on the known world.
};

struct MissionSuiteResult {
  MissionSuiteOptions options;
  std::vector<MissionScenarioOutcome> scenarios;  // In index order.
  // rows[(truth * radii + radius index) * variants + variant].
  std::vector<MissionRow> rows;
};

// Index helpers for the flat vectors above.
int MissionSlot(const MissionSuiteOptions& o, int truth, int radius_index, int variant);

// Runs every mission. Fails (naming the scenario and mission) only when a scenario cannot be made
// or SimulateMission returns an error.
Result<MissionSuiteResult> RunMissionSuite(const MissionSuiteOptions& options);

// The summary row of one (truth, radius, variant) from the per-mission outcomes.
MissionRow SummariseRow(const MissionSuiteResult& result, int truth, int radius_index, int variant);

// The figure's mission: the first scenario (index order) whose fresh-truth mission under soft
// exact at the middle radius saw at least two hypotheses die and drove a different length from
// FREESPACE's; scenario 0 when none. Sets `*scenario`,
// `*radius`, `*variant` (index into MissionVariants()).
void PickFigureMission(const MissionSuiteResult& result, int* scenario, int* radius, int* variant);

// The docs/experiments.md section; `figure` is the SVG's path relative to the report (may be
// empty: no figure referenced).
std::string RenderMissionSection(const MissionSuiteResult& result, const std::string& figure);

// The mission `options`' scenario `scenario` drawn as an SVG (render_mission.h).
Result<std::string> RenderFigureMission(const MissionSuiteOptions& options, int scenario,
                                        int radius, int variant);

}  // namespace rescueplan::client::experiment
