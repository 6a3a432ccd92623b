// The mission experiment's Markdown section and figure (see missions.h). Every sentence of the
// "what the missions say" list is computed from the run's numbers by fixed rules.
#include <algorithm>
#include <cmath>

#include "rescueplan/client/experiment/markdown.h"
#include "rescueplan/client/experiment/missions.h"
#include "rescueplan/client/render_mission.h"

namespace rescueplan::client::experiment {
namespace {

// Variant indices into MissionVariants() (the list's order is fixed there).
enum {
  kVFree = 0,
  kVLikely,
  kVPess,
  kVFused,
  kVExact,
  kVAuto,
  kVLikelyHard,
  kVPessHard,
  kVFusedHard,
  kVExactHard
};

std::string P(double v) { return Fixed(v, 1) + " %"; }

struct View {
  const MissionSuiteResult& res;
  int nv;
  const MissionRow& Row(int truth, int ri, int v) const {
    return res.rows[MissionSlot(res.options, truth, ri, v)];
  }
  double Mean(int truth, int ri, int v) const { return Row(truth, ri, v).excess.mean; }
};

int RadiusIndex(const MissionSuiteOptions& o, int radius) {
  for (std::size_t i = 0; i < o.radii.size(); ++i)
    if (o.radii[i] == radius) return int(i);
  return -1;
}

std::string Range(double a, double b) {
  return Fixed(std::min(a, b), 1) + "-" + Fixed(std::max(a, b), 1) + " %";
}

std::string FromHypothesesClaims(const View& w, int ri) {
  const int t = kTruthFromHypotheses;
  const double f = w.Mean(t, ri, kVFree), l = w.Mean(t, ri, kVLikely), u = w.Mean(t, ri, kVFused),
               e = w.Mean(t, ri, kVExact);
  std::string out =
      "- **Truth drawn from the hypotheses, radius 1** (prototype, bump sensor: "
      "FREESPACE 27.3 %, most likely 1.5 %, fused 1.3-3.4 %, exact 0.6 %). Ours: "
      "FREESPACE " +
      P(f) + ", most likely " + P(l) + ", fused(1.0) " + P(u) + ", exact " + P(e) + ". ";
  const bool same = l < f && u < f && e < f;
  out += same ? "Every belief strategy drives less than FREESPACE on average: the prototype's "
                "direction. "
              : "**Not the prototype's direction**: at least one belief strategy drives more than "
                "FREESPACE on average. ";
  if (f - e > 1e-9) {
    const double share = 100 * (f - l) / (f - e);
    out += "Most likely gets " + Fixed(share, 0) +
           " % of exact's gain over FREESPACE (prototype: " + "about 97 %), " +
           (share >= 80 ? "so here too most of the gain is the prior itself.\n"
                        : "so here the prior alone is **not** most of the gain.\n");
  } else {
    out += "Exact has no gain over FREESPACE to share out.\n";
  }
  return out;
}

std::string FreshClaims(const View& w, int ri) {
  const int t = kTruthFresh;
  const double f = w.Mean(t, ri, kVFree), l = w.Mean(t, ri, kVLikely), u = w.Mean(t, ri, kVFused),
               e = w.Mean(t, ri, kVExact), p = w.Mean(t, ri, kVPess);
  double hard_lo = 1e300, hard_hi = -1e300;
  for (int v : {kVLikelyHard, kVPessHard, kVFusedHard, kVExactHard}) {
    hard_lo = std::min(hard_lo, w.Mean(t, ri, v));
    hard_hi = std::max(hard_hi, w.Mean(t, ri, v));
  }
  std::string out =
      "- **Fresh truth, radius 1** (prototype: FREESPACE 27.3 %, hard elimination "
      "21.5-24.7 %, soft most likely 14.4 %, fused 14.4 %, exact 10.5 %). Ours: "
      "FREESPACE " +
      P(f) + ", hard elimination " + Range(hard_lo, hard_hi) + ", soft most likely " + P(l) +
      ", fused(1.0) " + P(u) + ", exact " + P(e) + ", pessimistic " + P(p) + ". ";
  out += e < f ? "Soft exact beats FREESPACE on average (the prototype's direction); "
               : "**Soft exact does not beat FREESPACE on average** (unlike the prototype); ";
  const bool soft_better = l < w.Mean(t, ri, kVLikelyHard) && e < w.Mean(t, ri, kVExactHard);
  out += soft_better ? "soft beats hard elimination for both most likely and exact (as in the "
                       "prototype). "
                     : "soft does **not** beat hard elimination for both most likely and exact "
                       "(the prototype found it did). ";
  int lo = 1 << 30, hi = -1;
  for (int v : {kVLikely, kVPess, kVFused, kVExact}) {
    lo = std::min(lo, w.Row(t, ri, v).losses);
    hi = std::max(hi, w.Row(t, ri, v).losses);
  }
  const int n = w.Row(t, ri, kVFree).missions;
  out += "The soft strategies still end worse than FREESPACE in " + std::to_string(lo) + "-" +
         std::to_string(hi) + " of " + std::to_string(n) + " missions (prototype: 16-36 of 150). ";
  int rank = 1;
  for (int v : {kVLikely, kVFused, kVExact}) rank += w.Mean(t, ri, v) < p - 1e-9;
  out += "Pessimistic ranks " + std::to_string(rank) +
         " of 4 soft strategies on the mean "
         "(the prototype found it did well with a bump sensor).\n";
  return out;
}

std::string RadiusClaims(const View& w) {
  const MissionSuiteOptions& o = w.res.options;
  std::string out;
  const int r4 = RadiusIndex(o, 4);
  if (r4 >= 0) {
    const double f = w.Mean(kTruthFresh, r4, kVFree), e = w.Mean(kTruthFresh, r4, kVExact);
    out +=
        "- **Fresh truth, radius 4** (prototype: FREESPACE 14.1 %, soft exact 7.1 %). Ours: "
        "FREESPACE " +
        P(f) + ", soft exact " + P(e) +
        (e < f ? ": the same direction.\n" : ": **not** the same direction.\n");
  }
  out += "- **Gain by radius** (fresh truth, mean FREESPACE minus mean soft exact):";
  for (std::size_t r = 0; r < o.radii.size(); ++r)
    out += std::string(r ? "," : "") + " radius " + std::to_string(o.radii[r]) + " " +
           Fixed(w.Mean(kTruthFresh, int(r), kVFree) - w.Mean(kTruthFresh, int(r), kVExact), 1) +
           " points";
  bool falls = true;
  for (std::size_t r = 1; r < o.radii.size(); ++r)
    falls &= w.Mean(kTruthFresh, int(r), kVFree) < w.Mean(kTruthFresh, int(r) - 1, kVFree);
  out += std::string(". FREESPACE's own mean ") +
         (falls ? "falls as the radius grows" : "does **not** fall steadily with the radius") +
         " (a longer sensor range leaves less to guess).\n";
  out += "- **Soft against hard elimination** (fresh truth, mean soft / eps 0):";
  for (std::size_t r = 0; r < o.radii.size(); ++r) {
    const int ri = int(r);
    out += std::string(r ? ";" : "") + " radius " + std::to_string(o.radii[r]) + ": most likely " +
           Fixed(w.Mean(kTruthFresh, ri, kVLikely), 1) + " / " +
           Fixed(w.Mean(kTruthFresh, ri, kVLikelyHard), 1) + " %, exact " +
           Fixed(w.Mean(kTruthFresh, ri, kVExact), 1) + " / " +
           Fixed(w.Mean(kTruthFresh, ri, kVExactHard), 1) +
           " %, hard missions with fallback plans " +
           std::to_string(w.Row(kTruthFresh, ri, kVExactHard).with_belief_fallback) + " of " +
           std::to_string(w.Row(kTruthFresh, ri, kVExactHard).missions);
  }
  out +=
      ". Once every hypothesis is contradicted, a hard mission plans on the known world, which "
      "is what FREESPACE plans on.\n";
  int differ = 0, total = 0, bound = 0;
  for (const MissionScenarioOutcome& s : w.res.scenarios)
    for (int t = 0; t < kTruthSourceCount; ++t)
      for (std::size_t r = 0; r < o.radii.size(); ++r) {
        const MissionOutcome& a = s.missions[MissionSlot(o, t, int(r), kVAuto)];
        const MissionOutcome& e = s.missions[MissionSlot(o, t, int(r), kVExact)];
        ++total;
        differ += std::fabs(a.excess - e.excess) > 1e-12 || a.reached_goal != e.reached_goal;
        for (int v = 0; v < w.nv; ++v)
          bound += s.missions[MissionSlot(o, t, int(r), v)].step_bound_hit;
      }
  out +=
      "- **Auto**: drove a different mission from exact in " + std::to_string(differ) + " of " +
      std::to_string(total) +
      " (scenario, truth, radius) cases; auto picks exact whenever exact "
      "fits its state budget (docs/decisions.md, \"Mission auto\"), which on 50 x 50 with at most "
      "6 hypotheses it always should.\n";
  out += "- **Step bound**: " + std::to_string(bound) +
         " missions of all strategies stopped at the "
         "step bound.\n";
  return out;
}

std::string Setup(const MissionSuiteResult& res) {
  const MissionSuiteOptions& o = res.options;
  std::vector<int> hyp(kMaxHypotheses + 1, 0);
  std::array<int, 3> dens{};
  int fresh_equal = 0, redraws = 0;
  for (const MissionScenarioOutcome& s : res.scenarios) {
    ++hyp[s.hypotheses];
    ++dens[s.density];
    fresh_equal += s.fresh_equals >= 0;
    redraws += s.redraws;
  }
  std::string out = std::to_string(o.count) + " scenarios, mission seed " + std::to_string(o.seed) +
                    ", " + std::to_string(o.side) + " x " + std::to_string(o.side) +
                    " grids from the suite's obstacle-level priors (density levels";
  for (int d = 0; d < 3; ++d)
    out += std::string(d ? "," : "") + " " + kDensityLevels[d].name + " " + std::to_string(dens[d]);
  out += "), generator K in " + std::to_string(o.min_hypotheses) + "-" +
         std::to_string(o.max_hypotheses) + " from M = " + std::to_string(o.samples) +
         " samples, scenarios re-drawn until " + std::to_string(o.min_hypotheses) + "-" +
         std::to_string(o.max_hypotheses) + " hypotheses remain (";
  bool first = true;
  for (int h = 1; h <= kMaxHypotheses; ++h)
    if (hyp[h]) {
      out +=
          std::string(first ? "" : ", ") + "N=" + std::to_string(h) + ": " + std::to_string(hyp[h]);
      first = false;
    }
  out += "; " + std::to_string(redraws) +
         " re-draws). Start and goal are free in every hypothesis, "
         "reachable in each and at least half a side apart (octile). Each scenario has two true "
         "worlds: (a) a hypothesis drawn by weight, (b) a fresh sample of the prior (every "
         "uncertain obstacle drawn again), which equalled one of the hypotheses in " +
         std::to_string(fresh_equal) + " of " + std::to_string(o.count) +
         " scenarios. Sensor radii";
  for (int r : o.radii) out += " " + std::to_string(r);
  out +=
      " (radius 1 sees the 8 neighbours, more than the prototype's bump sensor); line of sight; "
      "replanning when a cell on or next to the remaining path becomes known; step bound 4 x "
      "cells. Strategies plan from the robot's cell on the belief (docs/decisions.md, \"Mission "
      "loop\"): soft ones with eps 0.1 (the default), `(eps 0)` ones with hard elimination; "
      "FREESPACE is A* on the known world with unknown cells free and ignores the belief. Every "
      "mission of one scenario uses the same start, goal and true world, so the comparison "
      "with FREESPACE is paired.\n\n";
  return out;
}

std::string Tables(const View& w) {
  const MissionSuiteOptions& o = w.res.options;
  std::string out;
  const auto& variants = MissionVariants();
  for (int t = 0; t < kTruthSourceCount; ++t)
    for (std::size_t r = 0; r < o.radii.size(); ++r) {
      out += "#### Truth " + std::string(TruthSourceName(t)) + ", sensor radius " +
             std::to_string(o.radii[r]) + "\n\n";
      MarkdownTable tab({"strategy", "reached goal", "mean %", "median %", "p90 %",
                         "better than FREESPACE", "worse than FREESPACE", "step bound",
                         "missions with fallback plans"});
      for (int v = 0; v < w.nv; ++v) {
        const MissionRow& x = w.Row(t, int(r), v);
        tab.AddRow({variants[v].label, std::to_string(x.reached) + "/" + std::to_string(x.missions),
                    Fixed(x.excess.mean, 2), Fixed(x.excess.median, 2), Fixed(x.excess.p90, 2),
                    v == kVFree ? "-" : std::to_string(x.wins),
                    v == kVFree ? "-" : std::to_string(x.losses), std::to_string(x.bound_hits),
                    std::to_string(x.with_belief_fallback)});
      }
      out += tab.Render() + "\n";
    }
  out +=
      "Excess = driven / optimal - 1 in percent (optimal: traditional A* on the true world), "
      "over the missions that reached the goal; p90 by linear interpolation between closest "
      "ranks. Better / worse: missions whose excess is lower / higher than FREESPACE's on the "
      "same scenario by more than 1e-9. Fallback plans: plans made on the known world because "
      "no hypothesis was usable (with eps 0 once every hypothesis is contradicted).\n\n";
  return out;
}

// The short paragraph: how many of the prototype's directions hold, and the scale.
std::string Overall(const View& w) {
  const int r1 = RadiusIndex(w.res.options, 1), r4 = RadiusIndex(w.res.options, 4);
  if (r1 < 0) return "";
  const int a = kTruthFromHypotheses, b = kTruthFresh;
  std::vector<std::pair<const char*, bool>> checks = {
      {"belief strategies beat FREESPACE with the truth among the hypotheses",
       w.Mean(a, r1, kVLikely) < w.Mean(a, r1, kVFree) &&
           w.Mean(a, r1, kVFused) < w.Mean(a, r1, kVFree) &&
           w.Mean(a, r1, kVExact) < w.Mean(a, r1, kVFree)},
      {"exact is the best soft strategy with the truth among the hypotheses",
       w.Mean(a, r1, kVExact) <=
           std::min({w.Mean(a, r1, kVLikely), w.Mean(a, r1, kVFused), w.Mean(a, r1, kVPess)})},
      {"soft exact beats FREESPACE with a fresh truth",
       w.Mean(b, r1, kVExact) < w.Mean(b, r1, kVFree)},
      {"soft beats hard elimination for most likely and exact with a fresh truth",
       w.Mean(b, r1, kVLikely) < w.Mean(b, r1, kVLikelyHard) &&
           w.Mean(b, r1, kVExact) < w.Mean(b, r1, kVExactHard)},
  };
  if (r4 >= 0)
    checks.push_back({"soft exact beats FREESPACE at radius 4 with a fresh truth",
                      w.Mean(b, r4, kVExact) < w.Mean(b, r4, kVFree)});
  int held = 0;
  std::string yes, no;
  for (const auto& [what, ok] : checks) {
    held += ok;
    (ok ? yes : no) += std::string((ok ? yes : no).empty() ? "" : "; ") + what;
  }
  std::string out = "In short: " + std::to_string(held) + " of " + std::to_string(checks.size()) +
                    " of the prototype's directions hold at radius 1" +
                    (r4 >= 0 ? " (and 4)" : "") + " here" + (yes.empty() ? "" : " (" + yes + ")");
  out += no.empty() ? ". " : "; these do **not**: " + no + ". ";
  out +=
      "Our excesses are smaller throughout (FREESPACE " + P(w.Mean(b, r1, kVFree)) +
      " against the prototype's 27.3 % with a fresh truth at radius 1), so the gains are smaller "
      "in points too. Two differences we know of, neither tested on its own: our radius 1 sees "
      "all 8 neighbours where the prototype's bump sensor saw less, and our priors are "
      "obstacle-level (whole rubble rectangles and wall continuations) with fixed walls known "
      "to every strategy, FREESPACE included. ";
  int lo = 1 << 30, hi = -1, n = 0;
  for (int t = 0; t < kTruthSourceCount; ++t)
    for (int r = 0; r < int(w.res.options.radii.size()); ++r)
      for (int v : {kVLikely, kVPess, kVFused, kVExact, kVAuto}) {
        lo = std::min(lo, w.Row(t, r, v).losses);
        hi = std::max(hi, w.Row(t, r, v).losses);
        n = w.Row(t, r, v).missions;
      }
  out += "Mission by mission, a soft strategy ends worse than FREESPACE in " + std::to_string(lo) +
         "-" + std::to_string(hi) + " of " + std::to_string(n) +
         " missions per table (the tables' \"worse\" column).\n\n";
  return out;
}

}  // namespace

std::string RenderMissionSection(const MissionSuiteResult& res, const std::string& figure) {
  const View w{res, int(MissionVariants().size())};
  std::string out = "## Missions: the closed loop against a true world\n\n";
  out += Setup(res);
  out += "### What the missions say\n\n";
  out +=
      "Computed from this run's numbers by fixed rules; the prototype's figures are those of an "
      "independent prototype of the mission loop (150 scenarios, 50 x 50, 3-6 hypotheses). "
      "Compare the direction, not the digits.\n\n";
  const int r1 = RadiusIndex(res.options, 1);
  if (r1 >= 0) {
    out += FromHypothesesClaims(w, r1);
    out += FreshClaims(w, r1);
  }
  out += RadiusClaims(w);
  out += "\n" + Overall(w);
  if (!figure.empty()) {
    int sc = 0, radius = 0, variant = 0;
    PickFigureMission(res, &sc, &radius, &variant);
    out += "### One mission\n\n![A mission](" + figure + ")\n\nScenario " + std::to_string(sc) +
           ", fresh truth, radius " + std::to_string(radius) + ", " +
           MissionVariants()[variant].label +
           " (the first scenario in which at least two "
           "hypotheses died in that mission and it drove a different length from FREESPACE). Drawn "
           "with `rescueplan render`'s mission drawing; "
           "`rescueplan experiment missions --figure FILE` makes it again.\n\n";
  }
  out += "### Mission tables\n\n" + Tables(w);
  return out;
}

Result<std::string> RenderFigureMission(const MissionSuiteOptions& options, int scenario,
                                        int radius, int variant) {
  Result<MissionCase> c = MakeMissionCase(options, scenario);
  if (!c.ok()) return c.status();
  const MissionVariant& v = MissionVariants().at(std::size_t(variant));
  Result<MissionResult> m =
      SimulateMission(MissionInputFor(*c, kTruthFresh, radius, v, /*record_trace=*/true));
  if (!m.ok()) return m.status();
  Result<MissionResult> f = SimulateMission(
      MissionInputFor(*c, kTruthFresh, radius, MissionVariants()[0], /*record_trace=*/false));
  if (!f.ok()) return f.status();
  MissionDrawing d = MissionDrawingOf(c->maps.get(), c->truth[kTruthFresh], c->start, c->goal, *m);
  d.title = "Mission " + std::to_string(scenario) + ": fresh truth, radius " +
            std::to_string(radius) + ", " + v.label + ", driven / optimal " + Fixed(m->ratio, 3) +
            " (FREESPACE " + Fixed(f->ratio, 3) + "), " + std::to_string(m->deaths.size()) +
            " of " + std::to_string(c->maps->size()) + " hypotheses died";
  return RenderMissionSvg(d);
}

}  // namespace rescueplan::client::experiment
