// One experiment evaluation: every strategy of algorithms.md §7 planned on one map set and query
// under one repair rule, through the core's strategies report (rescueplan::Plan with
// include_baselines), plus lookups by strategy and the figures the paper lacks that the report does
// not hold itself ("auto without exact", the best / most likely / average single-map baseline).
//
// Thread-safety: pure functions; PlanReport is a value.
#pragma once

#include <string>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/options.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/stop.h"
#include "rescueplan/core/strategies.h"

namespace rescueplan::client::experiment {

// Plans with every strategy. The primary strategy is map1, not fused: map k always has a path
// on a valid request, while Plan fails when the primary has none (a fused search can find no
// path, algorithms.md §4.5), and we want the other strategies' figures then too.
Result<PlanReport> PlanAllStrategies(const MapSet& maps, Cell start, Cell goal, RepairRule rule,
                                     const StopCheck& stop = NeverStop());

// Every strategy result of the report (primary first, then baselines in report order).
std::vector<const StrategyResult*> AllResults(const PlanReport& report);

// The result of one strategy (fused matched by gamma within 1e-12, map k by 0-based index), or
// nullptr when the report does not hold it.
const StrategyResult* FindResult(const PlanReport& report, StrategyKind kind, int map_index = 0,
                                 double gamma = 1.0);

// algorithms.md §7's auto rule without the exact candidate: least L_w among fused at 1.0 / 1.2
// / 1.4, every map k, optimistic and pessimistic (only those with a path); ties within 1e-9 go to
// the earlier candidate in that order (fused first, lower gamma first). nullptr when none has a
// path.
const StrategyResult* AutoWithoutExact(const PlanReport& report);

// The single-map baselines' figures of one report.
struct MapBaselines {
  int best = -1;         // 0-based index of the map k with the least L_w (ties: lower index).
  int most_likely = -1;  // Index of the hypothesis with the largest weight (ties: lower index).
  double best_lw = 0;
  double most_likely_lw = 0;
  double average_lw = 0;  // Mean of L_w over every map k.
  bool ok = false;        // False when some map k has no path (never on a valid request).
};
MapBaselines SingleMapBaselines(const MapSet& maps, const PlanReport& report);

}  // namespace rescueplan::client::experiment
