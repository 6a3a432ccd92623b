#include "rescueplan/client/experiment/report.h"

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <thread>

#include "rescueplan/client/experiment/evaluation.h"
#include "rescueplan/client/experiment/markdown.h"

namespace rescueplan::client::experiment {
namespace {

std::string Pct(double v) { return Fixed(v, 2); }
std::string Len(double v) { return Fixed(v, 2); }

const SuiteRuleSummary* SummaryFor(const SuiteResult& s, RepairRule rule) {
  for (const SuiteRuleSummary& x : s.summaries)
    if (x.rule == rule) return &x;
  return nullptr;
}

double Share(int a, int n) { return n > 0 ? 100.0 * a / n : 0; }

// Claims about the base look-alike under one rule.
std::string BaseClaims(const PaperResults& paper, RepairRule rule) {
  const ScenarioRuns* set = FindSet(paper, "base");
  const QueryRun* run = FindRun(paper, "base", "base", rule);
  if (!set || !run) return "";
  const MapSet& maps = set->scenario.maps;
  const PlanReport& rep = run->report;
  const StrategyResult* f = FindResult(rep, StrategyKind::kFused, 0, 1.0);
  std::string out;
  const std::string rn = RepairRuleName(rule);
  if (!f || !f->status.ok()) return "- `" + rn + "`: fused(1.0) finds no path at all.\n";
  out += "- Under `" + rn + "` repair:\n";
  // Weighted length against every map k (paper Tables 5-11, section 5).
  int worse = 0;
  std::string list;
  for (int k = 0; k < maps.size(); ++k) {
    const StrategyResult* m = FindResult(rep, StrategyKind::kMapK, k);
    if (!m || !m->status.ok()) continue;
    list += std::string(k ? ", " : "") + m->label + " " + Len(m->weighted_length) + " m";
    worse += f->weighted_length > m->weighted_length + kCostEpsilon;
  }
  out +=
      "  - **Fused beats every single-map plan on the base map** (paper: fused L_w 68.81 m below "
      "map2's 69.90 / 69.76 m and map3's 71.06 m; its own Table 11 puts map1 at 68.17 m, below "
      "fused). Ours: fused(1.0) L_w " +
      Len(f->weighted_length) + " m; " + list + ". " +
      (worse == 0 ? "On this one map set our result agrees."
                  : "Fused is longer than " + std::to_string(worse) + " of the " +
                        std::to_string(maps.size()) +
                        " single-map plans here: " + "**not supported** on our look-alike.") +
      "\n";
  // Closeness (Table 2).
  double lo = 1e9, hi = -1e9;
  for (const HypothesisOutcome& h : f->per_hypothesis) {
    lo = std::min(lo, h.closeness.percent);
    hi = std::max(hi, h.closeness.percent);
  }
  out += "  - **Closeness 95-97 %** (Table 2): ours " + Pct(lo) + "-" + Pct(hi) + " %. " +
         (lo >= 95 ? "Consistent." : "**Not supported**: below 95 % in at least one map.") +
         " Closeness alone is a weak test: a single-map plan can be as close.\n";
  // Penalty (Table 4).
  const StrategyResult* g[3] = {f, FindResult(rep, StrategyKind::kFused, 0, 1.2),
                                FindResult(rep, StrategyKind::kFused, 0, 1.4)};
  if (g[1] && g[2] && g[1]->status.ok() && g[2]->status.ok()) {
    const bool falls = g[0]->closeness_mean >= g[1]->closeness_mean - 1e-9 &&
                       g[1]->closeness_mean >= g[2]->closeness_mean - 1e-9;
    out += "  - **Mean CP falls as gamma grows** (Table 4: 96.41 / 95.65 / 94.20 %): ours " +
           Pct(g[0]->closeness_mean) + " / " + Pct(g[1]->closeness_mean) + " / " +
           Pct(g[2]->closeness_mean) + " %. " +
           (falls ? "Same trend." : "**Not the paper's trend** here.") + "\n";
  }
  // Turning (Tables 6, 8, 10).
  int better = 0, total = 0;
  for (int k = 0; k < maps.size(); ++k) {
    TurnComparison tc = ComputeTurnComparison(maps, rep, k);
    if (!tc.ok) continue;
    for (int i = 0; i < maps.size(); ++i) {
      if (i == k) continue;  // map k's path in its own map needs no repair.
      ++total;
      better += tc.fused_cev[i] <= tc.mapk_cev[i] + 1e-12;
    }
  }
  out +=
      "  - **Fused's obs_paths turn better (lower CEV) than each baseline's** (Tables 6, 8, 10): "
      "ours: fused's CEV is no higher in " +
      std::to_string(better) + " of the " + std::to_string(total) +
      " (baseline, other map) cells (each table normalised over its "
      "own 2N paths). " +
      (better == total ? "Consistent." : "**Only partly supported.**") + "\n";
  return out;
}

}  // namespace

std::string MachineLine() {
  std::string model = "unknown CPU";
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) model = line.substr(colon + 2);
      break;
    }
  }
  return model + ", " + std::to_string(std::thread::hardware_concurrency()) + " hardware threads";
}

std::string RenderClaims(const PaperResults& paper, const SuiteResult& suite) {
  std::string out;
  out +=
      "Every sentence below is computed from this run's numbers; the verdict words follow "
      "fixed rules (a claim is \"supported\" by the suite only when it holds in at least 90 % "
      "of the scenarios compared). Nothing was tuned towards the paper.\n\n";
  out += "On the paper look-alike maps (one map set each, so anecdotes, like the paper's):\n\n";
  out += BaseClaims(paper, RepairRule::kLocal);
  out += BaseClaims(paper, RepairRule::kReplan);
  out += "\nOver the seeded suite (" + std::to_string(suite.options.count) + " scenarios):\n\n";
  for (RepairRule rule : {RepairRule::kLocal, RepairRule::kReplan}) {
    const SuiteRuleSummary* s = SummaryFor(suite, rule);
    if (!s) continue;
    const std::string rn = RepairRuleName(rule);
    const double best = Share(s->no_worse[0], s->compared[0]);
    const double likely = Share(s->no_worse[1], s->compared[1]);
    const double avg = Share(s->no_worse[2], s->compared[2]);
    const double opt = Share(s->no_worse[3], s->compared[3]);
    const double pes = Share(s->no_worse[4], s->compared[4]);
    auto verdict = [](double p) { return p >= 90 ? "supported" : "**not supported**"; };
    out += "- " + rn +
           ": the paper's central claim, that the fused plan is better than planning "
           "on a single map, holds against the best single-map plan in " +
           Pct(best) +
           " % of the "
           "scenarios (" +
           verdict(best) + "), against the most likely map in " + Pct(likely) + " % (" +
           verdict(likely) + "), against the average single-map plan in " + Pct(avg) + " % (" +
           verdict(avg) + "); fused(1.0) is worse than the best single-map plan in about " +
           Fixed((100 - best) / 10, 0) + " scenarios of 10. Against optimistic " + Pct(opt) +
           " %, pessimistic " + Pct(pes) + " %. Fused(1.0) found no path in " +
           std::to_string(s->no_path[kSFused10]) + " of them (algorithms.md §4.5).\n";
    const GapStats& f = s->gap[kSFused10];
    const GapStats& b = s->gap[kSBestMap];
    const GapStats& a = s->gap[kSAutoNoExact];
    const GapStats& e = s->gap[kSExact];
    const GapStats& au = s->gap[kSAuto];
    out += "  Median / mean / p90 G: fused(1.0) " + Pct(f.median) + " / " + Pct(f.mean) + " / " +
           Pct(f.p90) + " %, best map k " + Pct(b.median) + " / " + Pct(b.mean) + " / " +
           Pct(b.p90) + " %, auto without exact " + Pct(a.median) + " / " + Pct(a.mean) + " / " +
           Pct(a.p90) + " %, exact " + Pct(e.median) + " / " + Pct(e.mean) + " / " + Pct(e.p90) +
           " %" +
           (rule == RepairRule::kLocal ? " (exact's path repaired locally, not an optimum)" : "") +
           ", auto " + Pct(au.median) + " / " + Pct(au.mean) + " / " + Pct(au.p90) + " %.\n";
    const double g10 = s->gap[kSFused10].mean, g12 = s->gap[kSFused12].mean,
                 g14 = s->gap[kSFused14].mean;
    out += "  Gamma (\"1.0 should be prioritised\", section 4.3): mean G at 1.0 / 1.2 / 1.4 is " +
           Pct(g10) + " / " + Pct(g12) + " / " + Pct(g14) + " % (" +
           (g10 <= g12 && g10 <= g14 ? "supported" : "**not supported**") + ").\n";
  }
  out +=
      "\nalgorithms.md §9 records that an independent implementation (per-cell draws, local "
      "repair, "
      "600 scenarios) found fused(1.0) no worse than the best map k in 62.3 %, than the most "
      "likely map in 75.7 % and than optimistic in 96.2 %, median G fused 4.0 %, best map k "
      "4.1 %, auto 2.9 %: fused worse than the best single-map plan in about 4 scenarios of 10. "
      "Our suite uses obstacle-level priors and sizes up to 200, so the figures differ; compare "
      "the direction, not the digits.\n\n";
  out +=
      "The paper's own numbers do not hold together: from its Table 11, map1's L_w is "
      "65.43 x 1.042 = 68.17 m, below the fused 68.81 m, and its text gives map2's L_w as both "
      "69.8985 and 69.7569 m. Its redundancy R (Formula 10) rewards plans whose planning path "
      "is already long (pessimistic has R = 0 by construction), so a lower R is not a shorter "
      "drive; G against the clairvoyant bound B is the figure to compare.\n";
  return out;
}

std::string RenderReport(const ReportInputs& in, const PaperResults& paper,
                         const SuiteResult& suite) {
  std::string out;
  out += "# Experiments: the paper's tables on look-alike maps, and a seeded suite\n\n";
  out +=
      "Made by this command, run from the repository root after `bash scripts/test.sh` (or any "
      "release build; `rescueplan` is `build/release/client/rescueplan`):\n\n```sh\n" +
      in.command + "\n```\n\n";
  const std::time_t now = std::time(nullptr);
  char when[64];
  std::strftime(when, sizeof when, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  // The 1-minute load average as the report is written: wall-clock times grow with it.
  double load[1] = {-1};
  const std::string load_text =
      getloadavg(load, 1) == 1 ? "load average " + Fixed(load[0], 2) : "load average unknown";
  out += "Run on " + MachineLine() + ", " + when + ", with " + std::to_string(in.suite.threads) +
         " worker threads for the suite (" + load_text +
         " when it ended; times are wall clock and grow with the load). Paper tables: " +
         Fixed(paper.seconds, 1) + " s; suite: " + Fixed(suite.seconds, 1) +
         " s. The numbers "
         "do not depend on the thread count.\n\n";
  out +=
      "Heuristic: octile (the default); 8-connected moves, no corner cutting. Every table "
      "names its repair rule: `local` is the paper's (algorithms.md §5), `replan` goes beyond it. "
      "Lengths in metres (1 m cells), CP, R and G in percent.\n\n";
  out += "## What our results say about the paper's claims\n\n" + RenderClaims(paper, suite) + "\n";
  out += "## The scenarios\n\n";
  out +=
      "The paper's maps are not published. `scenarios/` holds look-alike map sets made with "
      "the core hypothesis generator from obstacle-level priors and fixed seeds (see "
      "[scenarios/README.md](../scenarios/README.md) to regenerate them byte for byte); the "
      "paper's weights replace the generator's, the largest group taking the largest weight.\n\n";
  for (const ScenarioRuns& s : paper.sets) {
    out += "- `" + s.scenario.name + "`: " + s.scenario.label + "; " +
           std::to_string(s.scenario.maps.rows()) + "x" + std::to_string(s.scenario.maps.cols()) +
           ", " + std::to_string(s.scenario.maps.size()) + " hypotheses, weights";
    for (int i = 0; i < s.scenario.maps.size(); ++i) {
      out += ' ';
      out += Fixed(s.scenario.maps.weight(i), 2);
    }
    out += ".\n";
  }
  out += "\n## The paper's tables on the look-alike maps\n\n";
  out +=
      "The paper's figures beside ours are the ones its text states (its table images are not "
      "available to us); † marks a value we derived from stated ones, as the note under the "
      "table says. \"paper\" columns are left empty where the paper gives nothing. Strategy "
      "names: fused(gamma) is the paper's improved A*, mapk its single-map baseline; "
      "optimistic, pessimistic, exact and auto go beyond the paper (algorithms.md §7).\n\n";
  out += RenderPaperTables(paper);
  out += "## The seeded suite\n\n";
  out += RenderSuite(suite);
  return out;
}

}  // namespace rescueplan::client::experiment
