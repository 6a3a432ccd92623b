#include "rescueplan/client/experiment/evaluation.h"

#include <cmath>

namespace rescueplan::client::experiment {

Result<PlanReport> PlanAllStrategies(const MapSet& maps, Cell start, Cell goal, RepairRule rule,
                                     const StopCheck& stop) {
  PlanRequest req;
  req.start = start;
  req.goal = goal;
  req.options.repair = rule;
  req.options.gamma = 1.0;
  req.strategy.kind = StrategyKind::kMapK;
  req.strategy.map_index = 0;
  req.include_baselines = true;
  return Plan(maps, req, stop);
}

std::vector<const StrategyResult*> AllResults(const PlanReport& report) {
  std::vector<const StrategyResult*> out;
  out.push_back(&report.primary);
  for (const StrategyResult& r : report.baselines) out.push_back(&r);
  return out;
}

const StrategyResult* FindResult(const PlanReport& report, StrategyKind kind, int map_index,
                                 double gamma) {
  for (const StrategyResult* r : AllResults(report)) {
    if (r->spec.kind != kind) continue;
    if (kind == StrategyKind::kMapK && r->spec.map_index != map_index) continue;
    if (kind == StrategyKind::kFused && std::fabs(r->spec.gamma - gamma) > 1e-12) continue;
    return r;
  }
  return nullptr;
}

const StrategyResult* AutoWithoutExact(const PlanReport& report) {
  std::vector<const StrategyResult*> candidates;
  for (double g : {1.0, 1.2, 1.4})
    candidates.push_back(FindResult(report, StrategyKind::kFused, 0, g));
  for (int k = 0;; ++k) {
    const StrategyResult* r = FindResult(report, StrategyKind::kMapK, k);
    if (!r) break;
    candidates.push_back(r);
  }
  candidates.push_back(FindResult(report, StrategyKind::kOptimistic));
  candidates.push_back(FindResult(report, StrategyKind::kPessimistic));
  const StrategyResult* best = nullptr;
  for (const StrategyResult* c : candidates) {
    if (!c || !c->status.ok()) continue;
    // Strictly better by more than the tie tolerance replaces; a tie keeps the earlier one.
    if (!best || c->weighted_length < best->weighted_length - kCostEpsilon) best = c;
  }
  return best;
}

MapBaselines SingleMapBaselines(const MapSet& maps, const PlanReport& report) {
  MapBaselines b;
  b.ok = true;
  double sum = 0;
  for (int k = 0; k < maps.size(); ++k) {
    const StrategyResult* r = FindResult(report, StrategyKind::kMapK, k);
    if (!r || !r->status.ok()) {
      b.ok = false;
      continue;
    }
    sum += r->weighted_length;
    if (b.best < 0 || r->weighted_length < b.best_lw - kCostEpsilon) {
      b.best = k;
      b.best_lw = r->weighted_length;
    }
  }
  for (int k = 0; k < maps.size(); ++k)
    if (b.most_likely < 0 || maps.weight(k) > maps.weight(b.most_likely)) b.most_likely = k;
  if (!b.ok) return b;
  b.average_lw = sum / maps.size();
  b.most_likely_lw = FindResult(report, StrategyKind::kMapK, b.most_likely)->weighted_length;
  return b;
}

}  // namespace rescueplan::client::experiment
