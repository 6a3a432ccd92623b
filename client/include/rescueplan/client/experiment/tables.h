// The paper's tables (algorithms.md §9, paper Tables 2-12) rebuilt on the committed look-alike
// scenarios, with our columns the paper lacks (optimistic, pessimistic, exact, auto, B and G) and
// the paper's own figures (those its text states) beside ours, under each repair rule.
//
// The computation (RunPaperExperiments, the Compute* functions) is kept apart from the Markdown
// rendering so tests can check table rows against an independent recomputation.
// Thread-safety: pure functions.
#pragma once

#include <string>
#include <vector>

#include "rescueplan/client/experiment/scenarios.h"
#include "rescueplan/core/metrics.h"
#include "rescueplan/core/options.h"
#include "rescueplan/core/strategies.h"

namespace rescueplan::client::experiment {

// One query of one scenario planned with every strategy under one repair rule.
struct QueryRun {
  std::string query;
  Cell start, goal;
  RepairRule rule = RepairRule::kLocal;
  PlanReport report;
};

struct ScenarioRuns {
  Scenario scenario;
  std::vector<QueryRun> runs;
};

struct PaperResults {
  std::vector<ScenarioRuns> sets;  // base, large, six (those found), in that order.
  double seconds = 0;              // Wall time of all the plans.
};

// Loads scenarios_dir/{base,large,six} and plans every query under every rule in `rules`.
Result<PaperResults> RunPaperExperiments(const std::string& scenarios_dir,
                                         const std::vector<RepairRule>& rules);

const ScenarioRuns* FindSet(const PaperResults& results, const std::string& scenario);
const QueryRun* FindRun(const PaperResults& results, const std::string& scenario,
                        const std::string& query, RepairRule rule);

// Tables 5, 7, 9: obs_path lengths of fused(1.0) and of map k's planning path per hypothesis.
struct LengthComparison {
  int map_k = 0;                     // 0-based baseline map.
  bool ok = false;                   // Both strategies have a path.
  std::vector<double> opt_length;    // L(opt_path_i), metres.
  std::vector<double> fused_length;  // L(obs_path_i) of fused(1.0), metres.
  std::vector<double> mapk_length;   // L(mapk_obs_path_i), metres.
  double fused_lw = 0, mapk_lw = 0;  // L_w (Formula 9), metres.
  double fused_r = 0, mapk_r = 0;    // R (Formula 10), percent.
  double fused_g = 0, mapk_g = 0;    // G, percent.
};
LengthComparison ComputeLengthComparison(const MapSet& maps, const PlanReport& report, int map_k);

// Tables 6, 8, 10: turning figures of the 2N obs_paths of fused(1.0) and map k, with CEV
// min-max normalised over exactly these 2N paths (algorithms.md §6), not over the whole report.
struct TurnComparison {
  int map_k = 0;
  bool ok = false;
  std::vector<TurnStats> fused, mapk;       // Per hypothesis.
  std::vector<double> fused_cev, mapk_cev;  // Per hypothesis, over the 2N paths.
};
TurnComparison ComputeTurnComparison(const MapSet& maps, const PlanReport& report, int map_k);

// All the paper's tables in Markdown, for every rule in `results`.
std::string RenderPaperTables(const PaperResults& results);

// A summary of every strategy of one report: L(P), L_w, R, G, mean/std CP, plus auto's pick and
// auto without exact.
std::string RenderStrategySummary(const MapSet& maps, const PlanReport& report);

}  // namespace rescueplan::client::experiment
