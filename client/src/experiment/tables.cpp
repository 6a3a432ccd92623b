// The paper's tables. The paper's own figures below are those its text states (its table images
// are not in the text we have); a value marked † is derived from stated ones, as its comment says.
#include "rescueplan/client/experiment/tables.h"

#include <chrono>
#include <cmath>
#include <limits>

#include "rescueplan/client/experiment/evaluation.h"
#include "rescueplan/client/experiment/markdown.h"
#include "rescueplan/client/io/map_formats.h"
#include "rescueplan/core/cell_text.h"

namespace rescueplan::client::experiment {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Paper Table 2 / section 5: C_i of the fused obs_paths in maps 1-3 and (Table 5/7/9 text) the
// obs_path lengths; L(opt_i) = L(obs_i) - C_i and CP_i are derived (†).
constexpr double kPaperC[3] = {1.7574, 2.9290, 2.4853};
constexpr double kPaperFusedObs[3] = {67.1838, 67.7696, 72.0122};
// Table 3: CP per map with swapped ends.
constexpr double kPaperSwappedCp[3] = {91.59, 95.63, 91.01};
// Table 4: mean and population std of CP at gamma 1.0 / 1.2 / 1.4.
constexpr double kPaperGammaMean[3] = {96.41, 95.65, 94.20};
constexpr double kPaperGammaStd[3] = {0.75, 1.70, 2.95};
// Table 11: R of fused, map1, map2, map3 planning paths.
constexpr double kPaperR[4] = {2.4177, 4.1994, 7.5821, 2.1983};
// L_w stated in the text: fused 68.8081 (sections 4.4, 5); map2 69.8985 (section 4.4) but
// 69.7569 (section 5); map3 71.0553. map1's is not stated; from Table 11 it is
// L(P_map1) * (1 + R/100) = 65.4264 * 1.041994 = 68.17 †, below the fused one.
constexpr double kPaperFusedLw = 68.8081;
// map k's obs_path lengths stated in the text (NaN: not stated). A baseline's obs_path in its
// own map is its planning path, so equals L(opt_k) †.
const double kPaperMapObs[3][3] = {
    {kPaperFusedObs[0] - kPaperC[0], 64.8406, 72.4198},  // map1: own †, optimal in map2, map3
    {kNaN, kPaperFusedObs[1] - kPaperC[1], kNaN},        // map2: own †; others 64.84-74.48
    {73.2996, 69.5914, kPaperFusedObs[2] - kPaperC[2]},  // map3
};
const char* const kPaperMapLw[3] = {"68.17 †", "69.8985 / 69.7569", "71.0553"};

std::string Pct(double v) { return Fixed(v, 2); }
std::string Len(double v) { return Fixed(v, 4); }

// CP_i of a strategy, or "-" when it has no path.
std::string CpOf(const StrategyResult* r, int i) {
  if (!r || !r->status.ok()) return "no path";
  return Pct(r->per_hypothesis[i].closeness.percent);
}
std::string MeanStdOf(const StrategyResult* r) {
  if (!r || !r->status.ok()) return "no path";
  return Pct(r->closeness_mean) + " (" + Pct(r->closeness_std) + ")";
}

std::string ExactNote(RepairRule rule) {
  return rule == RepairRule::kReplan
             ? "exact is the least L_w under replan (algorithms.md §7.1)."
             : "exact here is exact's replan-optimal planning path repaired by the local rule: it "
               "is not an optimum under local (algorithms.md §7.1).";
}

// The closeness table (Tables 2, 3, 12 and the large set): fused(1.0) per hypothesis, the
// paper's figures when given, and our other strategies' CP.
std::string ClosenessTable(const MapSet& maps, const PlanReport& rep,
                           const std::vector<std::string>& paper_c,
                           const std::vector<std::string>& paper_cp,
                           const std::string& paper_mean) {
  const StrategyResult* fused = FindResult(rep, StrategyKind::kFused, 0, 1.0);
  const StrategyResult* opt = FindResult(rep, StrategyKind::kOptimistic);
  const StrategyResult* pes = FindResult(rep, StrategyKind::kPessimistic);
  const StrategyResult* ex = FindResult(rep, StrategyKind::kExact);
  const StrategyResult* au = FindResult(rep, StrategyKind::kAuto);
  const bool paper = !paper_cp.empty();
  std::vector<std::string> head = {"map",       "w",         "L(opt) m", "fused L(obs) m",
                                   "fused C m", "fused CP %"};
  if (paper) head.insert(head.end(), {"paper C m", "paper CP %"});
  head.insert(head.end(), {"optimistic CP %", "pessimistic CP %", "exact CP %", "auto CP %"});
  MarkdownTable t(head);
  const bool fok = fused && fused->status.ok();
  for (int i = 0; i < maps.size(); ++i) {
    std::vector<std::string> row = {maps.hypothesis(i).name, Fixed(maps.weight(i), 2),
                                    Len(rep.opt_lengths[i])};
    if (fok) {
      const HypothesisOutcome& h = fused->per_hypothesis[i];
      row.insert(row.end(), {Len(h.obs_length), Len(h.closeness.c), Pct(h.closeness.percent)});
    } else {
      row.insert(row.end(), {"no path", "-", "-"});
    }
    if (paper) row.insert(row.end(), {paper_c[i], paper_cp[i]});
    row.insert(row.end(), {CpOf(opt, i), CpOf(pes, i), CpOf(ex, i), CpOf(au, i)});
    t.AddRow(row);
  }
  std::vector<std::string> foot = {"mean (std)", "", "", "", "", MeanStdOf(fused)};
  if (paper) foot.insert(foot.end(), {"", paper_mean});
  foot.insert(foot.end(), {MeanStdOf(opt), MeanStdOf(pes), MeanStdOf(ex), MeanStdOf(au)});
  t.AddRow(foot);
  return t.Render();
}

std::string StrategyLine(const PlanReport& rep) {
  std::string s = "B = " + Len(rep.clairvoyant_bound) + " m. G:";
  bool first = true;
  for (const StrategyResult* r : AllResults(rep)) {
    s += first ? " " : ", ";
    first = false;
    s += r->label + " " + (r->status.ok() ? Pct(r->gap) + " %" : std::string("no path"));
  }
  return s + ".\n";
}

std::string Header(const QueryRun& run) {
  return "query \"" + run.query + "\" " + FormatCell(run.start) + " -> " + FormatCell(run.goal) +
         ", repair = " + RepairRuleName(run.rule);
}

// Table 2: closeness per hypothesis on the base query.
std::string RenderClosenessTable(const MapSet& maps, const QueryRun& base) {
  const PlanReport& rep = base.report;
  std::string out;
  std::vector<std::string> pc, pcp;
  for (int i = 0; i < 3; ++i) {
    pc.push_back(Len(kPaperC[i]));
    const double opt = kPaperFusedObs[i] - kPaperC[i];
    pcp.push_back(Pct((1 - kPaperC[i] / opt) * 100) + " †");
  }
  out += "#### Table 2: closeness per hypothesis (" + Header(base) + ")\n\n";
  out += ClosenessTable(maps, rep, pc, pcp, "96.41 (0.75)");
  out += "\n" + StrategyLine(rep) + "\n";
  out +=
      "Paper: C_i 1.7574 / 2.9290 / 2.4853 m (stated); CP_i † = (1 - C_i / (L(obs_i) - "
      "C_i)) x 100 from its stated obs lengths 67.1838 / 67.7696 / 72.0122 m.\n\n";
  return out;
}

// Table 4: the penalty factors and the other strategies.
std::string RenderGammaTable(const QueryRun& base) {
  const PlanReport& rep = base.report;
  std::string out = "#### Table 4: penalty factor gamma (" + Header(base) + ")\n\n";
  MarkdownTable t({"strategy", "mean CP %", "std CP %", "L(P) m", "L_w m", "G %", "paper mean CP %",
                   "paper std CP %"});
  const double gammas[3] = {1.0, 1.2, 1.4};
  for (int g = 0; g < 3; ++g) {
    const StrategyResult* r = FindResult(rep, StrategyKind::kFused, 0, gammas[g]);
    if (r && r->status.ok())
      t.AddRow({r->label, Pct(r->closeness_mean), Pct(r->closeness_std), Len(r->planning_length),
                Len(r->weighted_length), Pct(r->gap), Pct(kPaperGammaMean[g]),
                Pct(kPaperGammaStd[g])});
    else
      t.AddRow({"fused(" + Fixed(gammas[g], 1) + ")", "no path", "", "", "", "",
                Pct(kPaperGammaMean[g]), Pct(kPaperGammaStd[g])});
  }
  for (StrategyKind k : {StrategyKind::kOptimistic, StrategyKind::kPessimistic,
                         StrategyKind::kExact, StrategyKind::kAuto}) {
    const StrategyResult* r = FindResult(rep, k);
    if (r && r->status.ok())
      t.AddRow({r->label, Pct(r->closeness_mean), Pct(r->closeness_std), Len(r->planning_length),
                Len(r->weighted_length), Pct(r->gap), "", ""});
    else if (r) t.AddRow({r->label, "no path", "", "", "", "", "", ""});
  }
  return out + t.Render() + "\n";
}

// Tables 5-10 for map k: obs_path lengths, then turning figures and CEV, fused(1.0) vs map k.
std::string RenderMapComparison(const MapSet& maps, const QueryRun& base, int k) {
  const PlanReport& rep = base.report;
  std::string out;
  const int table = 5 + 2 * k;
  const std::string mk = "map" + std::to_string(k + 1);
  LengthComparison lc = ComputeLengthComparison(maps, rep, k);
  out += "#### Table " + std::to_string(table) + ": obs_path lengths, fused(1.0) vs " + mk +
         "_planning_path (" + Header(base) + ")\n\n";
  if (!lc.ok) return out + "fused(1.0) or " + mk + " has no path.\n\n";
  MarkdownTable lt({"map", "w", "L(opt) m", "fused L(obs) m", mk + " L(obs) m", "paper fused m",
                    "paper " + mk + " m"});
  for (int i = 0; i < maps.size(); ++i) {
    const double pm = i < 3 ? kPaperMapObs[k][i] : kNaN;
    lt.AddRow(
        {maps.hypothesis(i).name, Fixed(maps.weight(i), 2), Len(lc.opt_length[i]),
         Len(lc.fused_length[i]), Len(lc.mapk_length[i]), i < 3 ? Len(kPaperFusedObs[i]) : "",
         std::isnan(pm) ? "not stated" : Len(pm) + (i == k || (k == 0 && i == 1) ? " †" : "")});
  }
  lt.AddRow({"L_w (Formula 9)", "", Len(rep.clairvoyant_bound) + " (B)", Len(lc.fused_lw),
             Len(lc.mapk_lw), Len(kPaperFusedLw), kPaperMapLw[k]});
  lt.AddRow({"R % (Formula 10)", "", "", Pct(lc.fused_r), Pct(lc.mapk_r), Pct(kPaperR[0]),
             Pct(kPaperR[k + 1])});
  lt.AddRow({"G %", "", "", Pct(lc.fused_g), Pct(lc.mapk_g), "", ""});
  out += lt.Render() + "\n";

  TurnComparison tc = ComputeTurnComparison(maps, rep, k);
  out += "#### Table " + std::to_string(table + 1) +
         ": turning figures and CEV, fused(1.0) "
         "vs " +
         mk + " (" + Header(base) + "; CEV min-max normalised over this table's " +
         std::to_string(2 * maps.size()) + " obs_paths)\n\n";
  MarkdownTable tt(
      {"map", "fused T", "Z", "M deg", "S", "CEV", mk + " T", "Z", "M deg", "S", "CEV"});
  for (int i = 0; i < maps.size(); ++i) {
    const TurnStats& a = tc.fused[i];
    const TurnStats& b = tc.mapk[i];
    tt.AddRow({maps.hypothesis(i).name, std::to_string(a.turns), std::to_string(a.sharp_turns),
               Fixed(a.angle_std, 2), std::to_string(a.consecutive_turns),
               Fixed(tc.fused_cev[i], 3), std::to_string(b.turns), std::to_string(b.sharp_turns),
               Fixed(b.angle_std, 2), std::to_string(b.consecutive_turns),
               Fixed(tc.mapk_cev[i], 3)});
  }
  out += tt.Render();
  out +=
      "\nPaper (text only, no figures stated): the fused obs_path has the better "
      "(lower) CEV in every map.\n\n";
  return out;
}

// Table 11: redundancy of every planning path, then the summary of all strategies.
std::string RenderRedundancyTable(const MapSet& maps, const QueryRun& base, RepairRule rule) {
  const PlanReport& rep = base.report;
  std::string out = "#### Table 11: redundancy R of every planning path (" + Header(base) + ")\n\n";
  MarkdownTable rt({"strategy", "L(P) m", "L_w m", "R %", "G %", "paper R %"});
  for (const StrategyResult* r : AllResults(rep)) {
    std::string paper;
    if (r->spec.kind == StrategyKind::kFused && std::fabs(r->spec.gamma - 1.0) < 1e-12)
      paper = Pct(kPaperR[0]);
    if (r->spec.kind == StrategyKind::kMapK && r->spec.map_index < 3)
      paper = Pct(kPaperR[r->spec.map_index + 1]);
    if (r->status.ok())
      rt.AddRow({r->label, Len(r->planning_length), Len(r->weighted_length), Pct(r->redundancy),
                 Pct(r->gap), paper});
    else rt.AddRow({r->label, "no path", "", "", "", paper});
  }
  out += rt.Render();
  out +=
      "\nR can be negative, and is 0 for the pessimistic path by construction (algorithms.md §6): "
      "a "
      "low R is not a short drive. " +
      ExactNote(rule) + "\n\n";
  out += "#### All strategies (" + Header(base) + ")\n\n" + RenderStrategySummary(maps, rep) + "\n";
  return out;
}

// Table 3: closeness per hypothesis with start and goal swapped.
std::string RenderSwappedTable(const MapSet& maps, const QueryRun& swapped) {
  std::vector<std::string> pc = {"not stated", "not stated", "not stated"};
  std::vector<std::string> pcp;
  for (double v : kPaperSwappedCp) pcp.push_back(Pct(v));
  std::string out =
      "#### Table 3: closeness per hypothesis, swapped ends (" + Header(swapped) + ")\n\n";
  out += ClosenessTable(maps, swapped.report, pc, pcp, "92.74 (2.02) †");
  out += "\n" + StrategyLine(swapped.report);
  out += "\nPaper's mean (std) † computed by us from its three stated CP values.\n\n";
  return out;
}

// The base scenario's tables (2, 4-11, then 3), in the report's order.
std::string RenderBase(const ScenarioRuns& set, RepairRule rule) {
  const MapSet& maps = set.scenario.maps;
  const QueryRun* base = nullptr;
  const QueryRun* swapped = nullptr;
  for (const QueryRun& r : set.runs) {
    if (r.rule != rule) continue;
    if (r.query == "base") base = &r;
    if (r.query == "swapped_ends") swapped = &r;
  }
  std::string out;
  if (base) {
    out += RenderClosenessTable(maps, *base);
    out += RenderGammaTable(*base);
    for (int k = 0; k < maps.size() && k < 3; ++k) out += RenderMapComparison(maps, *base, k);
    out += RenderRedundancyTable(maps, *base, rule);
  }
  if (swapped) out += RenderSwappedTable(maps, *swapped);
  return out;
}

std::string RenderSimple(const ScenarioRuns& set, RepairRule rule, const std::string& title,
                         bool six) {
  const MapSet& maps = set.scenario.maps;
  std::string out;
  for (const QueryRun& r : set.runs) {
    if (r.rule != rule) continue;
    out += "#### " + title + " (" + Header(r) + ")\n\n";
    std::vector<std::string> pc, pcp;
    std::string mean;
    if (six) {
      for (int i = 0; i < maps.size(); ++i) {
        pc.push_back(i == 0 || i == 1 || i == 4 ? Len(1.7574) : "not stated");
        pcp.push_back(i == 3 ? Pct(94.33) : "> 96");
      }
    }
    out += ClosenessTable(maps, r.report, pc, pcp, mean);
    out += "\n" + StrategyLine(r.report) + "\n";
    if (six)
      out +=
          "Paper (Table 12 text): CP above 96 % in every map but map 4 (94.33 %); C = 1.7574 m "
          "in maps 1, 2 and 5.\n\n";
    else
      out +=
          "Paper: Figures 17-18 only (no figures stated): obs_paths \"highly consistent\" with "
          "the opt_paths.\n\n";
    out += "#### All strategies (" + Header(r) + ")\n\n" + RenderStrategySummary(maps, r.report) +
           "\n";
  }
  return out;
}

}  // namespace

Result<PaperResults> RunPaperExperiments(const std::string& scenarios_dir,
                                         const std::vector<RepairRule>& rules) {
  const auto t0 = std::chrono::steady_clock::now();
  PaperResults out;
  for (const char* name : {"base", "large", "six"}) {
    Result<Scenario> s = LoadScenario(JoinPath(scenarios_dir, name));
    if (!s.ok()) return s.status();
    ScenarioRuns set;
    set.scenario = std::move(*s);
    for (RepairRule rule : rules) {
      for (const ScenarioQuery& q : set.scenario.queries) {
        Result<PlanReport> rep = PlanAllStrategies(set.scenario.maps, q.start, q.goal, rule);
        if (!rep.ok())
          return Status(rep.status().code(), "scenario \"" + set.scenario.name + "\" query \"" +
                                                 q.name + "\": " + rep.status().message());
        set.runs.push_back({q.name, q.start, q.goal, rule, std::move(*rep)});
      }
    }
    out.sets.push_back(std::move(set));
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

const ScenarioRuns* FindSet(const PaperResults& results, const std::string& scenario) {
  for (const ScenarioRuns& s : results.sets)
    if (s.scenario.name == scenario) return &s;
  return nullptr;
}

const QueryRun* FindRun(const PaperResults& results, const std::string& scenario,
                        const std::string& query, RepairRule rule) {
  const ScenarioRuns* s = FindSet(results, scenario);
  if (!s) return nullptr;
  for (const QueryRun& r : s->runs)
    if (r.query == query && r.rule == rule) return &r;
  return nullptr;
}

LengthComparison ComputeLengthComparison(const MapSet& maps, const PlanReport& report, int map_k) {
  LengthComparison lc;
  lc.map_k = map_k;
  const StrategyResult* f = FindResult(report, StrategyKind::kFused, 0, 1.0);
  const StrategyResult* m = FindResult(report, StrategyKind::kMapK, map_k);
  lc.opt_length = report.opt_lengths;
  if (!f || !m || !f->status.ok() || !m->status.ok()) return lc;
  lc.ok = true;
  for (int i = 0; i < maps.size(); ++i) {
    lc.fused_length.push_back(f->per_hypothesis[i].obs_length);
    lc.mapk_length.push_back(m->per_hypothesis[i].obs_length);
  }
  lc.fused_lw = f->weighted_length;
  lc.mapk_lw = m->weighted_length;
  lc.fused_r = f->redundancy;
  lc.mapk_r = m->redundancy;
  lc.fused_g = f->gap;
  lc.mapk_g = m->gap;
  return lc;
}

TurnComparison ComputeTurnComparison(const MapSet& maps, const PlanReport& report, int map_k) {
  TurnComparison tc;
  tc.map_k = map_k;
  const StrategyResult* f = FindResult(report, StrategyKind::kFused, 0, 1.0);
  const StrategyResult* m = FindResult(report, StrategyKind::kMapK, map_k);
  if (!f || !m || !f->status.ok() || !m->status.ok()) return tc;
  tc.ok = true;
  std::vector<TurnStats> set;
  for (int i = 0; i < maps.size(); ++i) tc.fused.push_back(f->per_hypothesis[i].turns);
  for (int i = 0; i < maps.size(); ++i) tc.mapk.push_back(m->per_hypothesis[i].turns);
  set = tc.fused;
  set.insert(set.end(), tc.mapk.begin(), tc.mapk.end());
  std::vector<double> cev = ComputeCev(set);
  tc.fused_cev.assign(cev.begin(), cev.begin() + maps.size());
  tc.mapk_cev.assign(cev.begin() + maps.size(), cev.end());
  return tc;
}

std::string RenderStrategySummary(const MapSet& maps, const PlanReport& report) {
  MarkdownTable t({"strategy", "L(P) m", "L_w m", "R %", "G %", "mean CP %", "std CP %",
                   "conflicts", "CEV mean"});
  for (const StrategyResult* r : AllResults(report)) {
    if (!r->status.ok()) {
      t.AddRow({r->label, "no path: " + r->status.message(), "", "", "", "", "", "", ""});
      continue;
    }
    int conflicts = 0;
    double cev = 0;
    for (const HypothesisOutcome& h : r->per_hypothesis) {
      conflicts += h.conflicts;
      cev += h.cev;
    }
    std::string label = r->label;
    if (r->spec.kind == StrategyKind::kAuto) label += " = " + r->auto_pick;
    t.AddRow({label, Len(r->planning_length), Len(r->weighted_length), Pct(r->redundancy),
              Pct(r->gap), Pct(r->closeness_mean), Pct(r->closeness_std), std::to_string(conflicts),
              Fixed(cev / maps.size(), 3)});
  }
  std::string out = t.Render();
  const StrategyResult* ane = AutoWithoutExact(report);
  out += "\nB = " + Len(report.clairvoyant_bound) + " m; auto without exact picks " +
         (ane ? ane->label + " (G " + Pct(ane->gap) + " %)" : std::string("nothing")) +
         ". CEV mean: the mean over hypotheses of CEV normalised over " + report.cev_set + ". " +
         ExactNote(report.repair) + "\n";
  return out;
}

std::string RenderPaperTables(const PaperResults& results) {
  std::vector<RepairRule> rules;
  for (const ScenarioRuns& s : results.sets)
    for (const QueryRun& r : s.runs) {
      bool seen = false;
      for (RepairRule x : rules) seen |= x == r.rule;
      if (!seen) rules.push_back(r.rule);
    }
  std::string out;
  for (RepairRule rule : rules) {
    out += "### Repair rule: " + std::string(RepairRuleName(rule)) +
           (rule == RepairRule::kLocal ? " (the paper's rule)" : " (beyond the paper)") + "\n\n";
    if (const ScenarioRuns* base = FindSet(results, "base")) out += RenderBase(*base, rule);
    if (const ScenarioRuns* large = FindSet(results, "large"))
      out += RenderSimple(*large, rule, "Large map (paper section 4.5, Figures 17-18): closeness",
                          false);
    if (const ScenarioRuns* six = FindSet(results, "six"))
      out += RenderSimple(*six, rule, "Table 12: six-map closeness", true);
  }
  return out;
}

}  // namespace rescueplan::client::experiment
