// The seeded scenario suite (algorithms.md §9: "report honestly, over many seeded scenarios"):
// random obstacle-level priors turned into multi-map sets by the core hypothesis generator, random
// start/goal pairs free and reachable in every hypothesis, every strategy planned under both
// repair rules, and the summary the paper lacks: how often fused(1.0) is no worse than each
// baseline, G's distribution per strategy, how often auto picks each strategy.
//
// Determinism: scenario i depends only on (seed, i) (DeriveSeed), every scenario is planned
// alone, and results are aggregated in index order, so any thread count gives the same output.
// Thread-safety: RunSuite starts its own threads and joins them before it returns.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "rescueplan/client/experiment/rng.h"
#include "rescueplan/core/grid.h"
#include "rescueplan/core/hypotheses.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/options.h"
#include "rescueplan/core/status.h"

namespace rescueplan::client::experiment {

struct SuiteOptions {
  int count = 1000;           // Scenarios, >= 1.
  std::uint64_t seed = 2025;  // Suite seed.
  int threads = 2;            // Worker threads, >= 1 (does not change the results).
  int min_side = 50;          // Square grids, side uniform in [min_side, max_side].
  int max_side = 200;
  int min_hypotheses = 2;  // Generator clusters K uniform in [min, max] (<= kMaxHypotheses).
  int max_hypotheses = 8;
  int samples = 100;  // Generator samples M per scenario.
  std::vector<RepairRule> rules = {RepairRule::kLocal, RepairRule::kReplan};
  // Called after each finished scenario with (done, count), from a worker thread; may be empty.
  std::function<void(int, int)> progress;
};

// Obstacle density levels of the suite: share of cells fixed and uncertain.
struct DensityLevel {
  const char* name;
  double fixed;
  double uncertain;
};
inline constexpr DensityLevel kDensityLevels[3] = {
    {"sparse", 0.08, 0.05}, {"medium", 0.14, 0.09}, {"dense", 0.20, 0.13}};

// The random world of one scenario, drawn the same way by the suite and the mission experiment:
// the prior (MakeObstaclePrior on side x side at kDensityLevels[density], no corridor, no
// keep-free zone, probabilities in [0.1, 0.9]) into *prior, then the generator seed Next() and
// `clusters` hypotheses from `samples` samples. Errors are GenerateHypotheses'.
Result<MapSet> DrawScenarioMaps(int side, int density, int clusters, int samples, Rng& rng,
                                HypothesisPrior* prior);

// One generated scenario.
struct SuiteCase {
  int index = 0;
  int density = 0;  // Index into kDensityLevels.
  int requested_hypotheses = 0;
  int redraws = 0;  // Map sets re-drawn (fewer than 2 hypotheses, or no valid start/goal pair).
  MapSet maps;
  Cell start, goal;
};
// Scenario `index` of the suite; kFailedPrecondition after a bounded number of re-draws.
Result<SuiteCase> MakeSuiteCase(const SuiteOptions& options, int index);

// The strategies the summary reports G for. kBestMap, kMostLikely and kAverageMap are chosen per
// scenario among the map k baselines (average: the mean of their L_w).
enum SuiteStrategy {
  kSFused10 = 0,
  kSFused12,
  kSFused14,
  kSBestMap,
  kSMostLikely,
  kSAverageMap,
  kSOptimistic,
  kSPessimistic,
  kSAutoNoExact,
  kSExact,
  kSAuto,
  kSuiteStrategyCount
};
const char* SuiteStrategyName(int s);

// What one scenario gave under one rule.
struct SuiteRuleOutcome {
  RepairRule rule = RepairRule::kLocal;
  std::string error;  // Non-empty when the whole plan failed (then nothing else is set).
  double bound = 0;   // B, metres.
  std::array<bool, kSuiteStrategyCount> has{};                    // The strategy had a path.
  std::array<double, kSuiteStrategyCount> lw{};                   // Its L_w, metres.
  std::array<std::string, kSuiteStrategyCount> missing_reason{};  // Status message when !has.
  bool exact_budget_exceeded = false;
  std::string auto_pick;           // Label auto chose ("" when auto has no path).
  std::string auto_no_exact_pick;  // Label auto without exact chose.
  int most_likely = 0;             // 0-based most likely map (for pick categories).
};

struct SuiteScenarioOutcome {
  int index = 0;
  int side = 0;
  int hypotheses = 0;
  int requested_hypotheses = 0;
  int density = 0;
  int redraws = 0;
  std::vector<SuiteRuleOutcome> rules;
};

// Summary statistics of G over scenarios where the strategy had a path.
struct GapStats {
  int n = 0;
  double median = 0, mean = 0, p90 = 0;
};

struct SuiteRuleSummary {
  RepairRule rule = RepairRule::kLocal;
  int scenarios = 0;
  int plan_failures = 0;
  // fused(1.0) no worse (L_w within 1e-9) than: best map k, most likely map, average map k,
  // optimistic, pessimistic; counted over scenarios where both have a path (n).
  std::array<int, 5> no_worse{};
  std::array<int, 5> compared{};
  std::array<int, kSuiteStrategyCount> no_path{};
  int exact_budget_exceeded = 0;
  // Scenarios where some strategy's L_w is below exact's by more than 1e-6 m (must be 0 under
  // replan, algorithms.md §7.1; a check, not an assumption).
  int exact_beaten = 0;
  std::array<GapStats, kSuiteStrategyCount> gap{};
  // Auto's picks by category (SuitePickCategoryName); each scenario with an auto path counts once.
  std::vector<int> auto_picks;
  std::vector<int> auto_no_exact_picks;
  // fused(1.0) no worse than best map k, per density level and per hypothesis count (2..8).
  std::array<int, 3> by_density_no_worse{}, by_density_n{};
  std::vector<int> by_hyp_no_worse, by_hyp_n;
};

inline constexpr int kPickCategoryCount = 8;
// 0 fused(1.0), 1 fused(1.2), 2 fused(1.4), 3 most likely map, 4 another map k, 5 optimistic,
// 6 pessimistic, 7 exact.
const char* SuitePickCategoryName(int c);
int SuitePickCategory(const std::string& label, int most_likely);

struct SuiteResult {
  SuiteOptions options;
  std::vector<SuiteScenarioOutcome> scenarios;  // In index order.
  std::vector<SuiteRuleSummary> summaries;      // One per rule, in options.rules order.
  double seconds = 0;
};

// Runs the suite. Fails (naming the scenario) only if a scenario cannot be made or a plan fails
// for a reason other than a strategy without a path.
Result<SuiteResult> RunSuite(const SuiteOptions& options);

// Median / mean / 90th percentile (linear interpolation between closest ranks) of `values`.
GapStats ComputeGapStats(std::vector<double> values);

// The suite's Markdown section.
std::string RenderSuite(const SuiteResult& result);

}  // namespace rescueplan::client::experiment
