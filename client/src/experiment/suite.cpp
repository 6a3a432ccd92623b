// The seeded suite. Draw order of scenario i (Rng seeded with DeriveSeed(seed, i)), repeated per
// re-draw: side UniformInt(min_side, max_side), K UniformInt(min_hypotheses, max_hypotheses),
// density level UniformInt(0, 2), the prior (MakeObstaclePrior, no corridor, no keep-free zone,
// probabilities in [0.1, 0.9]), the generator seed Next(); then up to kPairTries start/goal
// pairs (start row, start col, goal row, goal col, each UniformInt over the grid) until one is
// free in every hypothesis, at octile distance >= side / 2, and passes ValidateRequest.
#include "rescueplan/client/experiment/suite.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>

#include "rescueplan/client/experiment/evaluation.h"
#include "rescueplan/client/experiment/markdown.h"
#include "rescueplan/client/experiment/rng.h"
#include "rescueplan/client/experiment/scenarios.h"
#include "rescueplan/core/hypotheses.h"
#include "rescueplan/core/metrics.h"
#include "rescueplan/core/strategies.h"

namespace rescueplan::client::experiment {
namespace {

SuiteRuleOutcome Evaluate(const SuiteCase& c, RepairRule rule) {
  SuiteRuleOutcome o;
  o.rule = rule;
  Result<PlanReport> rep = PlanAllStrategies(c.maps, c.start, c.goal, rule);
  if (!rep.ok()) {
    o.error = rep.status().ToString();
    return o;
  }
  const PlanReport& r = *rep;
  o.bound = r.clairvoyant_bound;
  auto set = [&](int s, const StrategyResult* x) {
    if (x && x->status.ok()) {
      o.has[s] = true;
      o.lw[s] = x->weighted_length;
    } else {
      o.missing_reason[s] = x ? x->status.ToString() : "not in the report";
    }
  };
  set(kSFused10, FindResult(r, StrategyKind::kFused, 0, 1.0));
  set(kSFused12, FindResult(r, StrategyKind::kFused, 0, 1.2));
  set(kSFused14, FindResult(r, StrategyKind::kFused, 0, 1.4));
  set(kSOptimistic, FindResult(r, StrategyKind::kOptimistic));
  set(kSPessimistic, FindResult(r, StrategyKind::kPessimistic));
  const StrategyResult* ex = FindResult(r, StrategyKind::kExact);
  set(kSExact, ex);
  o.exact_budget_exceeded = ex && ex->status.code() == StatusCode::kResourceExhausted;
  const StrategyResult* au = FindResult(r, StrategyKind::kAuto);
  set(kSAuto, au);
  if (au && au->status.ok()) o.auto_pick = au->auto_pick;
  const StrategyResult* ane = AutoWithoutExact(r);
  set(kSAutoNoExact, ane);
  if (ane) o.auto_no_exact_pick = ane->label;
  MapBaselines b = SingleMapBaselines(c.maps, r);
  o.most_likely = b.most_likely;
  if (b.ok) {
    o.has[kSBestMap] = o.has[kSMostLikely] = o.has[kSAverageMap] = true;
    o.lw[kSBestMap] = b.best_lw;
    o.lw[kSMostLikely] = b.most_likely_lw;
    o.lw[kSAverageMap] = b.average_lw;
  } else {
    o.missing_reason[kSBestMap] = o.missing_reason[kSMostLikely] = o.missing_reason[kSAverageMap] =
        "a map k baseline has no path";
  }
  return o;
}

SuiteRuleSummary Summarise(const SuiteResult& res, std::size_t rule_index) {
  SuiteRuleSummary s;
  s.rule = res.options.rules[rule_index];
  s.auto_picks.assign(kPickCategoryCount, 0);
  s.auto_no_exact_picks.assign(kPickCategoryCount, 0);
  s.by_hyp_no_worse.assign(kMaxHypotheses + 1, 0);
  s.by_hyp_n.assign(kMaxHypotheses + 1, 0);
  std::array<std::vector<double>, kSuiteStrategyCount> gaps;
  const int targets[5] = {kSBestMap, kSMostLikely, kSAverageMap, kSOptimistic, kSPessimistic};
  for (const SuiteScenarioOutcome& sc : res.scenarios) {
    const SuiteRuleOutcome& o = sc.rules[rule_index];
    ++s.scenarios;
    if (!o.error.empty()) {
      ++s.plan_failures;
      continue;
    }
    for (int k = 0; k < kSuiteStrategyCount; ++k) {
      if (!o.has[k]) {
        ++s.no_path[k];
        continue;
      }
      gaps[k].push_back(ExpectedLengthGap(o.lw[k], o.bound));
    }
    if (o.exact_budget_exceeded) ++s.exact_budget_exceeded;
    if (o.has[kSExact]) {
      bool beaten = false;
      for (int k = 0; k < kSuiteStrategyCount; ++k)
        beaten |= k != kSExact && k != kSAverageMap && o.has[k] && o.lw[k] < o.lw[kSExact] - 1e-6;
      s.exact_beaten += beaten;
    }
    for (int t = 0; t < 5; ++t) {
      if (!o.has[kSFused10] || !o.has[targets[t]]) continue;
      ++s.compared[t];
      if (o.lw[kSFused10] <= o.lw[targets[t]] + kCostEpsilon) ++s.no_worse[t];
    }
    if (o.has[kSFused10] && o.has[kSBestMap]) {
      const bool nw = o.lw[kSFused10] <= o.lw[kSBestMap] + kCostEpsilon;
      ++s.by_density_n[sc.density];
      s.by_density_no_worse[sc.density] += nw;
      ++s.by_hyp_n[sc.hypotheses];
      s.by_hyp_no_worse[sc.hypotheses] += nw;
    }
    if (o.has[kSAuto]) ++s.auto_picks[SuitePickCategory(o.auto_pick, o.most_likely)];
    if (o.has[kSAutoNoExact])
      ++s.auto_no_exact_picks[SuitePickCategory(o.auto_no_exact_pick, o.most_likely)];
  }
  for (int k = 0; k < kSuiteStrategyCount; ++k) s.gap[k] = ComputeGapStats(gaps[k]);
  return s;
}

}  // namespace

const char* SuiteStrategyName(int s) {
  static const char* const kNames[kSuiteStrategyCount] = {
      "fused(1.0)",         "fused(1.2)",    "fused(1.4)", "best map k",
      "most likely map",    "average map k", "optimistic", "pessimistic",
      "auto without exact", "exact",         "auto"};
  return s >= 0 && s < kSuiteStrategyCount ? kNames[s] : "?";
}

const char* SuitePickCategoryName(int c) {
  static const char* const kNames[kPickCategoryCount] = {
      "fused(1.0)",    "fused(1.2)", "fused(1.4)",  "most likely map",
      "another map k", "optimistic", "pessimistic", "exact"};
  return c >= 0 && c < kPickCategoryCount ? kNames[c] : "?";
}

int SuitePickCategory(const std::string& label, int most_likely) {
  if (label == "fused(1.0)") return 0;
  if (label == "fused(1.2)") return 1;
  if (label == "fused(1.4)") return 2;
  if (label == "optimistic") return 5;
  if (label == "pessimistic") return 6;
  if (label == "exact") return 7;
  if (label.rfind("map", 0) == 0) {
    const int k = std::atoi(label.c_str() + 3) - 1;
    return k == most_likely ? 3 : 4;
  }
  return 4;
}

GapStats ComputeGapStats(std::vector<double> v) {
  GapStats g;
  g.n = int(v.size());
  if (v.empty()) return g;
  std::sort(v.begin(), v.end());
  double sum = 0;
  for (double x : v) sum += x;
  g.mean = sum / v.size();
  auto q = [&](double p) {
    const double h = (v.size() - 1) * p;
    const std::size_t lo = std::size_t(std::floor(h));
    const std::size_t hi = std::min(v.size() - 1, lo + 1);
    return v[lo] + (h - lo) * (v[hi] - v[lo]);
  };
  g.median = q(0.5);
  g.p90 = q(0.9);
  return g;
}

Result<MapSet> DrawScenarioMaps(int side, int density, int clusters, int samples, Rng& rng,
                                HypothesisPrior* prior) {
  PriorParams p;
  p.rows = p.cols = side;
  p.fixed_density = kDensityLevels[density].fixed;
  p.uncertain_density = kDensityLevels[density].uncertain;
  p.p_min = 0.1;
  p.p_max = 0.9;
  *prior = MakeObstaclePrior(p, rng);
  GeneratorOptions g;
  g.samples = samples;
  g.clusters = clusters;
  g.seed = rng.Next();
  return GenerateHypotheses(*prior, g);
}

Result<SuiteCase> MakeSuiteCase(const SuiteOptions& options, int index) {
  Rng rng(DeriveSeed(options.seed, std::uint64_t(index)));
  for (int redraw = 0; redraw < kMaxRedraws; ++redraw) {
    SuiteCase c;
    c.index = index;
    c.redraws = redraw;
    const int side = rng.UniformInt(options.min_side, options.max_side);
    c.requested_hypotheses = rng.UniformInt(options.min_hypotheses, options.max_hypotheses);
    c.density = rng.UniformInt(0, 2);
    HypothesisPrior prior;
    Result<MapSet> maps =
        DrawScenarioMaps(side, c.density, c.requested_hypotheses, options.samples, rng, &prior);
    if (!maps.ok())
      return Status(maps.status().code(),
                    "suite scenario " + std::to_string(index) + ": " + maps.status().message());
    if (maps->size() < 2) continue;
    c.maps = std::move(*maps);
    const Grid& any = c.maps.any_blocked();
    for (int t = 0; t < kPairTries; ++t) {
      Cell s{rng.UniformInt(0, side - 1), rng.UniformInt(0, side - 1)};
      Cell e{rng.UniformInt(0, side - 1), rng.UniformInt(0, side - 1)};
      if (any.Blocked(s.row, s.col) || any.Blocked(e.row, e.col)) continue;
      if (MoveDistance(e.row - s.row, e.col - s.col, Connectivity::kEight) < side / 2.0) continue;
      if (!ValidateRequest(c.maps, s, e, SearchOptions()).ok()) continue;
      c.start = s;
      c.goal = e;
      return c;
    }
  }
  return Status::FailedPrecondition("suite scenario " + std::to_string(index) +
                                    ": no map set with " + "a valid start/goal pair after " +
                                    std::to_string(kMaxRedraws) + " re-draws");
}

Result<SuiteResult> RunSuite(const SuiteOptions& options) {
  if (options.count < 1) return Status::InvalidArgument("suite count must be >= 1");
  if (options.threads < 1) return Status::InvalidArgument("suite threads must be >= 1");
  if (options.min_side < 8 || options.max_side < options.min_side)
    return Status::InvalidArgument("suite sides must satisfy 8 <= min_side <= max_side");
  if (options.min_hypotheses < 2 || options.max_hypotheses < options.min_hypotheses ||
      options.max_hypotheses > kMaxHypotheses)
    return Status::InvalidArgument("suite hypotheses must satisfy 2 <= min <= max <= 64");
  if (options.rules.empty()) return Status::InvalidArgument("suite needs at least one repair rule");
  const auto t0 = std::chrono::steady_clock::now();
  SuiteResult res;
  res.options = options;
  res.scenarios.resize(options.count);
  std::vector<std::string> errors(options.count);
  std::atomic<int> next{0};
  std::atomic<int> done{0};
  std::mutex progress_mutex;
  auto worker = [&]() {
    for (;;) {
      const int i = next.fetch_add(1);
      if (i >= options.count) return;
      Result<SuiteCase> c = MakeSuiteCase(options, i);
      if (!c.ok()) {
        errors[i] = c.status().ToString();
      } else {
        SuiteScenarioOutcome& out = res.scenarios[i];
        out.index = i;
        out.side = c->maps.rows();
        out.hypotheses = c->maps.size();
        out.requested_hypotheses = c->requested_hypotheses;
        out.density = c->density;
        out.redraws = c->redraws;
        for (RepairRule rule : options.rules) out.rules.push_back(Evaluate(*c, rule));
      }
      const int d = done.fetch_add(1) + 1;
      if (options.progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        options.progress(d, options.count);
      }
    }
  };
  std::vector<std::thread> pool;
  const int n = std::min(options.threads, options.count);
  for (int t = 0; t < n; ++t) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  for (int i = 0; i < options.count; ++i)
    if (!errors[i].empty()) return Status::FailedPrecondition(errors[i]);
  for (std::size_t r = 0; r < options.rules.size(); ++r) res.summaries.push_back(Summarise(res, r));
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

std::string RenderSuite(const SuiteResult& res) {
  const SuiteOptions& o = res.options;
  std::string out;
  // What was drawn.
  std::array<int, 3> dens{};
  std::vector<int> hyp(kMaxHypotheses + 1, 0);
  int merged = 0, redraws = 0;
  std::vector<int> sides;
  for (const SuiteScenarioOutcome& s : res.scenarios) {
    ++dens[s.density];
    ++hyp[s.hypotheses];
    merged += s.hypotheses < s.requested_hypotheses;
    redraws += s.redraws;
    sides.push_back(s.side);
  }
  std::sort(sides.begin(), sides.end());
  out += std::to_string(o.count) + " scenarios, suite seed " + std::to_string(o.seed) +
         ": square grids of side " + std::to_string(o.min_side) + "-" + std::to_string(o.max_side) +
         " (median " + std::to_string(sides[sides.size() / 2]) + "), generator K drawn in " +
         std::to_string(o.min_hypotheses) + "-" + std::to_string(o.max_hypotheses) +
         " from M = " + std::to_string(o.samples) + " samples each; density levels";
  for (int d = 0; d < 3; ++d)
    out += std::string(d ? "," : "") + " " + kDensityLevels[d].name + " " +
           std::to_string(dens[d]) + " (fixed " + Fixed(kDensityLevels[d].fixed * 100, 0) +
           " %, uncertain " + Fixed(kDensityLevels[d].uncertain * 100, 0) + " %)";
  out += "; hypotheses after merging:";
  for (int h = 1; h <= kMaxHypotheses; ++h)
    if (hyp[h]) out += " N=" + std::to_string(h) + ": " + std::to_string(hyp[h]) + ";";
  out += " " + std::to_string(merged) +
         " scenarios have fewer hypotheses than K (identical "
         "medoids merged), " +
         std::to_string(redraws) +
         " map-set re-draws. Every strategy's "
         "weights are the generator's (group size / M).\n\n";

  for (const SuiteRuleSummary& s : res.summaries) {
    const bool replan = s.rule == RepairRule::kReplan;
    out += "#### Repair rule: " + std::string(RepairRuleName(s.rule)) + "\n\n";
    if (s.plan_failures)
      out += "**" + std::to_string(s.plan_failures) +
             " plans failed as a whole** (not counted below).\n\n";
    static const char* const kTargets[5] = {"the best map k", "the most likely map",
                                            "the average map k (mean of their L_w)", "optimistic",
                                            "pessimistic"};
    MarkdownTable t({"fused(1.0) is no worse (L_w within 1e-9) than", "scenarios"});
    for (int k = 0; k < 5; ++k) t.AddRow({kTargets[k], CountShare(s.no_worse[k], s.compared[k])});
    out += t.Render();
    out += "\nDenominators count the scenarios where both strategies have a path.\n\n";

    MarkdownTable g(
        {"strategy", "scenarios with a path", "median G %", "mean G %", "p90 G %", "no path"});
    for (int k = 0; k < kSuiteStrategyCount; ++k) {
      std::string name = SuiteStrategyName(k);
      if (k == kSExact && !replan) name += " (its path repaired locally, not an optimum)";
      const GapStats& x = s.gap[k];
      g.AddRow({name, std::to_string(x.n), Fixed(x.median, 2), Fixed(x.mean, 2), Fixed(x.p90, 2),
                std::to_string(s.no_path[k])});
    }
    out += g.Render();
    out +=
        "\nG = (L_w - B) / B x 100 over the scenarios where the strategy has a path; p90 by "
        "linear interpolation between closest ranks. Exact exceeded its state budget in " +
        std::to_string(s.exact_budget_exceeded) + " scenarios.";
    out += replan ? " Under replan exact is the least L_w of all paths (algorithms.md §7.1); "
                    "scenarios where "
                    "another strategy's L_w was below exact's by more than 1e-6 m: " +
                        std::to_string(s.exact_beaten) + ".\n\n"
                  : " Under local, exact's planning path (optimal for replan) is repaired by the "
                    "local rule and reported as such; it is not an optimum here.\n\n";

    MarkdownTable p({"auto picked", "auto", "auto without exact"});
    int na = 0, nb = 0;
    for (int c = 0; c < kPickCategoryCount; ++c) {
      na += s.auto_picks[c];
      nb += s.auto_no_exact_picks[c];
    }
    for (int c = 0; c < kPickCategoryCount; ++c)
      p.AddRow({SuitePickCategoryName(c), CountShare(s.auto_picks[c], na),
                c == 7 ? "-" : CountShare(s.auto_no_exact_picks[c], nb)});
    out += p.Render();
    out +=
        "\nEach scenario's pick counts once (ties within 1e-9 go to fused, then the lower gamma, "
        "as algorithms.md §7 says).\n\n";

    MarkdownTable b({"fused(1.0) no worse than the best map k, by", "scenarios"});
    for (int d = 0; d < 3; ++d)
      b.AddRow({std::string("density ") + kDensityLevels[d].name,
                CountShare(s.by_density_no_worse[d], s.by_density_n[d])});
    for (int h = 2; h <= kMaxHypotheses; ++h)
      if (s.by_hyp_n[h])
        b.AddRow({"N = " + std::to_string(h) + " hypotheses",
                  CountShare(s.by_hyp_no_worse[h], s.by_hyp_n[h])});
    out += b.Render() + "\n";
  }
  return out;
}

}  // namespace rescueplan::client::experiment
