// Tests of Plan (algorithms.md §6-7) on small hand-built map sets whose figures are derived by hand
// in the comments: opt lengths, B, the single-map baselines, pessimistic R = 0, auto's choice and
// tie rule, the baselines list, the CEV set, and every error status.
#include "rescueplan/core/strategies.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/metrics.h"
#include "core_builders.h"
#include "test_numbers.h"

namespace rescueplan {
namespace {

using testing::kTol;

using testing::TextGrid;

MapSet Make(std::vector<std::pair<std::string, std::vector<std::string>>> hyps,
            std::vector<double> weights, double resolution = 1.0) {
  MapSetInput in;
  const Grid first = TextGrid(hyps[0].second);
  in.rows = first.rows();
  in.cols = first.cols();
  in.resolution = resolution;
  for (std::size_t i = 0; i < hyps.size(); ++i) {
    Hypothesis h;
    h.name = hyps[i].first;
    h.weight = weights[i];
    h.grid = TextGrid(hyps[i].second);
    in.hypotheses.push_back(std::move(h));
  }
  return testing::Valid(MapSet::Create(std::move(in)));
}

// Two worlds, equally likely, start (2,0), goal (2,4). In "blocked" the cell (2,2) is rubble; in
// "clear" everything is free. By hand (8-connected, no corner cutting):
//   opt_clear = 4 (the straight row). opt_blocked = 2 + 2 sqrt2: the row-2 route must pass (1,2)
//   or (3,2), and every diagonal touching (2,2) as a side cell is illegal, so
//   (2,0)-(1,1)-(1,2)-(1,3)-(2,4) = sqrt2 + 1 + 1 + sqrt2 is shortest.
//   B = 0.5 * 4 + 0.5 * (2 + 2 sqrt2) = 3 + sqrt2.
// map "blocked" (index 0) plans the detour, legal in both: L_w = 2 + 2 sqrt2, R = 0.
// map "clear" (index 1) plans the straight row; local repair in "blocked" meets (2,2) at step 2,
// s = (2,1), t = (2,3), and the detour s -> t avoiding every diagonal at (2,2) is 4 straight steps
// (up, right, right, down), so L(obs_blocked) = 1 + 4 + 1 = 6 and L_w = 0.5 * 6 + 0.5 * 4 = 5.
// Under replan: L(obs_blocked) = 1 + d(2,1) with d(2,1) = 3 + sqrt2 (up, right, right, diagonal),
// so L_w = 0.5 * (4 + sqrt2) + 0.5 * 4 = 4 + sqrt2 / 2.
// optimistic = the clear world's path, pessimistic = the blocked world's path.
MapSet Rubble() {
  return Make({{"blocked", {".....", ".....", "..#..", ".....", "....."}},
               {"clear", {".....", ".....", ".....", ".....", "....."}}},
              {0.5, 0.5});
}

PlanRequest Request(StrategyKind kind, bool baselines = false) {
  PlanRequest r;
  r.start = {2, 0};
  r.goal = {2, 4};
  r.strategy.kind = kind;
  r.include_baselines = baselines;
  return r;
}

const StrategyResult* Find(const PlanReport& report, const std::string& label) {
  if (report.primary.label == label) return &report.primary;
  for (const StrategyResult& b : report.baselines)
    if (b.label == label) return &b;
  return nullptr;
}

TEST(StrategyLabelTest, NamesEveryKind) {
  StrategySpec s;
  s.kind = StrategyKind::kFused;
  s.gamma = 1.0;
  EXPECT_EQ(StrategyLabel(s), "fused(1.0)");
  s.gamma = 1.2;
  EXPECT_EQ(StrategyLabel(s), "fused(1.2)");
  s.gamma = 1.25;
  EXPECT_EQ(StrategyLabel(s), "fused(1.25)");
  s.kind = StrategyKind::kMapK;
  s.map_index = 2;
  EXPECT_EQ(StrategyLabel(s), "map3");
  s.kind = StrategyKind::kOptimistic;
  EXPECT_EQ(StrategyLabel(s), "optimistic");
  s.kind = StrategyKind::kPessimistic;
  EXPECT_EQ(StrategyLabel(s), "pessimistic");
  s.kind = StrategyKind::kExact;
  EXPECT_EQ(StrategyLabel(s), "exact");
  s.kind = StrategyKind::kAuto;
  EXPECT_EQ(StrategyLabel(s), "auto");
}

TEST(PlanTest, OptLengthsAndBoundByHand) {
  const MapSet maps = Rubble();
  Result<PlanReport> r = Plan(maps, Request(StrategyKind::kFused));
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->opt_lengths.size(), 2u);
  EXPECT_NEAR(r->opt_lengths[0], 2 + 2 * kSqrt2, kTol);
  EXPECT_NEAR(r->opt_lengths[1], 4.0, kTol);
  EXPECT_NEAR(r->clairvoyant_bound, 3 + kSqrt2, kTol);
  EXPECT_EQ(r->repair, RepairRule::kLocal);
  ASSERT_EQ(r->opt_paths.size(), 2u);
  EXPECT_TRUE(PathLegal(maps.grid(0), r->opt_paths[0], SearchOptions{}));
  EXPECT_EQ(r->primary.label, "fused(1.0)");
}

TEST(PlanTest, MapKBaselinesByHandLocal) {
  const MapSet maps = Rubble();
  PlanRequest req = Request(StrategyKind::kMapK);
  req.strategy.map_index = 1;  // the clear world
  Result<PlanReport> r = Plan(maps, req);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const StrategyResult& p = r->primary;
  EXPECT_EQ(p.label, "map2");
  EXPECT_EQ(p.planning_path, (Path{10, 11, 12, 13, 14}));
  EXPECT_NEAR(p.planning_length, 4.0, kTol);
  ASSERT_EQ(p.per_hypothesis.size(), 2u);
  EXPECT_NEAR(p.per_hypothesis[0].obs_length, 6.0, kTol);
  EXPECT_EQ(p.per_hypothesis[0].conflicts, 1);
  EXPECT_NEAR(p.per_hypothesis[1].obs_length, 4.0, kTol);
  EXPECT_EQ(p.per_hypothesis[1].obs_path, p.planning_path);
  EXPECT_NEAR(p.weighted_length, 5.0, kTol);
  EXPECT_NEAR(p.redundancy, (5.0 - 4.0) / 4.0 * 100, 1e-7);
  EXPECT_NEAR(p.gap, (5.0 - (3 + kSqrt2)) / (3 + kSqrt2) * 100, 1e-7);
  // CP_blocked = (1 - (6 - opt) / opt) * 100, CP_clear = 100.
  const double opt0 = 2 + 2 * kSqrt2;
  const double cp0 = (1 - (6 - opt0) / opt0) * 100;
  EXPECT_NEAR(p.per_hypothesis[0].closeness.c, 6 - opt0, 1e-9);
  EXPECT_NEAR(p.per_hypothesis[0].closeness.percent, cp0, 1e-7);
  EXPECT_NEAR(p.per_hypothesis[1].closeness.percent, 100.0, 1e-9);
  EXPECT_NEAR(p.closeness_mean, (cp0 + 100) / 2, 1e-7);
  EXPECT_NEAR(p.closeness_std, std::fabs(100 - cp0) / 2, 1e-7);

  req.strategy.map_index = 0;
  Result<PlanReport> r0 = Plan(maps, req);
  ASSERT_TRUE(r0.ok());
  EXPECT_NEAR(r0->primary.planning_length, 2 + 2 * kSqrt2, kTol);
  EXPECT_NEAR(r0->primary.weighted_length, 2 + 2 * kSqrt2, kTol);
  EXPECT_NEAR(r0->primary.redundancy, 0.0, 1e-9);
  EXPECT_EQ(r0->primary.per_hypothesis[0].conflicts, 0);
  EXPECT_EQ(r0->primary.per_hypothesis[1].conflicts, 0);
}

TEST(PlanTest, MapKPathEqualsTraditionalAStar) {
  const MapSet maps = Rubble();
  for (int k = 0; k < maps.size(); ++k) {
    PlanRequest req = Request(StrategyKind::kMapK);
    req.strategy.map_index = k;
    Result<PlanReport> r = Plan(maps, req);
    ASSERT_TRUE(r.ok());
    AStar astar;
    Result<SearchResult> a = astar.Search(maps.grid(k), 10, 14, SearchOptions{});
    ASSERT_TRUE(a.ok());
    EXPECT_EQ(r->primary.planning_path, a->path) << "map" << k + 1;
    EXPECT_EQ(r->opt_paths[k], a->path);
  }
}

TEST(PlanTest, ReplanRuleByHand) {
  const MapSet maps = Rubble();
  PlanRequest req = Request(StrategyKind::kMapK);
  req.strategy.map_index = 1;
  req.options.repair = RepairRule::kReplan;
  Result<PlanReport> r = Plan(maps, req);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->repair, RepairRule::kReplan);
  EXPECT_NEAR(r->primary.per_hypothesis[0].obs_length, 4 + kSqrt2, kTol);
  EXPECT_NEAR(r->primary.weighted_length, 4 + kSqrt2 / 2, kTol);
  // The exact strategy cannot do better than the straight row here (its clear-world length is
  // at least 4 and it learns of the rubble at (2,1) at the earliest), so it matches map2.
  req.strategy.kind = StrategyKind::kExact;
  Result<PlanReport> e = Plan(maps, req);
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  EXPECT_NEAR(e->primary.weighted_length, 4 + kSqrt2 / 2, 1e-7);
}

TEST(PlanTest, OptimisticAndPessimistic) {
  const MapSet maps = Rubble();
  Result<PlanReport> o = Plan(maps, Request(StrategyKind::kOptimistic));
  ASSERT_TRUE(o.ok());
  EXPECT_EQ(o->primary.planning_path, (Path{10, 11, 12, 13, 14}));
  EXPECT_NEAR(o->primary.weighted_length, 5.0, kTol);
  Result<PlanReport> p = Plan(maps, Request(StrategyKind::kPessimistic));
  ASSERT_TRUE(p.ok());
  EXPECT_NEAR(p->primary.planning_length, 2 + 2 * kSqrt2, kTol);
  for (int c : p->primary.planning_path) EXPECT_FALSE(maps.any_blocked().Blocked(c));
  // algorithms.md §6: R = 0 for the pessimistic path by construction.
  EXPECT_NEAR(p->primary.redundancy, 0.0, 1e-12);
  EXPECT_NEAR(p->primary.weighted_length, p->primary.planning_length, 1e-12);
}

TEST(PlanTest, ResolutionScalesEveryLength) {
  const MapSet unit = Rubble();
  const MapSet half = Make({{"blocked", {".....", ".....", "..#..", ".....", "....."}},
                            {"clear", {".....", ".....", ".....", ".....", "....."}}},
                           {0.5, 0.5}, 0.5);
  PlanRequest req = Request(StrategyKind::kMapK);
  req.strategy.map_index = 1;
  Result<PlanReport> a = Plan(unit, req);
  Result<PlanReport> b = Plan(half, req);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_NEAR(b->clairvoyant_bound, a->clairvoyant_bound / 2, kTol);
  EXPECT_NEAR(b->primary.weighted_length, 2.5, kTol);
  EXPECT_NEAR(b->primary.per_hypothesis[0].obs_length, 3.0, kTol);
  // Percentages do not depend on the unit.
  EXPECT_NEAR(b->primary.gap, a->primary.gap, 1e-9);
  EXPECT_NEAR(b->primary.redundancy, a->primary.redundancy, 1e-9);
}

// Three worlds on a 3 x 5 corridor, start (1,0), goal (1,4): "open" (0.5) is free, "middle"
// (0.3) has rubble at (1,2), "wall" (0.2) blocks (0,2) and (1,2), leaving only (2,2).
// By hand: opt_open = 4; opt_middle = opt_wall = 2 + 2 sqrt2 (round the blocked middle cell; no
// diagonal may touch a blocked side cell), so B = 0.5 * 4 + 0.5 * (2 + 2 sqrt2) = 3 + sqrt2.
// Optimistic plans the straight row; local repair in middle and wall meets (1,2) from s = (1,1)
// with t = (1,3), a 4-step detour, so both drive 6 and L_w = 0.5 * 4 + 0.5 * 6 = 5, R = 25 %.
// Pessimistic (every random cell blocked = the wall world) goes through (2,2): legal in all
// three, L_w = 2 + 2 sqrt2, R = 0, and map3 (the wall world) plans the same path.
TEST(PlanTest, ThreeWorldsByHand) {
  const MapSet maps = Make({{"open", {".....", ".....", "....."}},
                            {"middle", {".....", "..#..", "....."}},
                            {"wall", {"..#..", "..#..", "....."}}},
                           {0.5, 0.3, 0.2});
  PlanRequest req;
  req.start = {1, 0};
  req.goal = {1, 4};
  req.strategy.kind = StrategyKind::kAuto;
  req.include_baselines = true;
  Result<PlanReport> r = Plan(maps, req);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_NEAR(r->opt_lengths[0], 4.0, kTol);
  EXPECT_NEAR(r->opt_lengths[1], 2 + 2 * kSqrt2, kTol);
  EXPECT_NEAR(r->opt_lengths[2], 2 + 2 * kSqrt2, kTol);
  EXPECT_NEAR(r->clairvoyant_bound, 3 + kSqrt2, kTol);
  const StrategyResult* o = Find(*r, "optimistic");
  ASSERT_NE(o, nullptr);
  EXPECT_EQ(o->planning_path, (Path{5, 6, 7, 8, 9}));
  EXPECT_NEAR(o->per_hypothesis[1].obs_length, 6.0, kTol);
  EXPECT_NEAR(o->per_hypothesis[2].obs_length, 6.0, kTol);
  EXPECT_NEAR(o->weighted_length, 5.0, kTol);
  EXPECT_NEAR(o->redundancy, 25.0, 1e-9);
  const StrategyResult* p = Find(*r, "pessimistic");
  const StrategyResult* m3 = Find(*r, "map3");
  ASSERT_NE(p, nullptr);
  ASSERT_NE(m3, nullptr);
  EXPECT_EQ(p->planning_path, m3->planning_path);
  EXPECT_NEAR(p->weighted_length, 2 + 2 * kSqrt2, kTol);
  EXPECT_NEAR(p->redundancy, 0.0, 1e-12);
  EXPECT_NEAR(p->gap, (2 + 2 * kSqrt2 - (3 + kSqrt2)) / (3 + kSqrt2) * 100, 1e-7);
  EXPECT_LE(r->primary.weighted_length, 2 + 2 * kSqrt2 + 1e-9);
}

std::set<std::string> Labels(const PlanReport& r) {
  std::set<std::string> s;
  for (const StrategyResult& b : r.baselines) s.insert(b.label);
  return s;
}

TEST(PlanTest, BaselinesHoldEveryOtherStrategyOnce) {
  const MapSet maps = Rubble();
  struct Case {
    StrategyKind kind;
    int map_index;
    double gamma;
    std::string primary;
    std::set<std::string> expected;
  };
  const std::vector<Case> cases = {
      {StrategyKind::kFused,
       0,
       1.0,
       "fused(1.0)",
       {"fused(1.2)", "fused(1.4)", "map1", "map2", "optimistic", "pessimistic", "exact", "auto"}},
      {StrategyKind::kFused,
       0,
       1.3,
       "fused(1.3)",
       {"fused(1.0)", "fused(1.2)", "fused(1.4)", "map1", "map2", "optimistic", "pessimistic",
        "exact", "auto"}},
      {StrategyKind::kMapK,
       1,
       1.0,
       "map2",
       {"fused(1.0)", "fused(1.2)", "fused(1.4)", "map1", "optimistic", "pessimistic", "exact",
        "auto"}},
      {StrategyKind::kAuto,
       0,
       1.0,
       "auto",
       {"fused(1.0)", "fused(1.2)", "fused(1.4)", "map1", "map2", "optimistic", "pessimistic",
        "exact"}},
      {StrategyKind::kExact,
       0,
       1.0,
       "exact",
       {"fused(1.0)", "fused(1.2)", "fused(1.4)", "map1", "map2", "optimistic", "pessimistic",
        "auto"}},
  };
  for (const Case& c : cases) {
    PlanRequest req = Request(c.kind, true);
    req.strategy.map_index = c.map_index;
    req.strategy.gamma = c.gamma;
    Result<PlanReport> r = Plan(maps, req);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(r->primary.label, c.primary);
    EXPECT_EQ(r->baselines.size(), c.expected.size()) << c.primary;  // so no label twice
    EXPECT_EQ(Labels(*r), c.expected) << c.primary;
    for (const StrategyResult& b : r->baselines) EXPECT_TRUE(b.status.ok()) << b.label;
  }
}

TEST(PlanTest, OptionsGammaIsTheRequestedGammaForNonFusedPrimary) {
  const MapSet maps = Rubble();
  PlanRequest req = Request(StrategyKind::kOptimistic, true);
  req.options.gamma = 1.1;
  Result<PlanReport> r = Plan(maps, req);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(Labels(*r).count("fused(1.1)"), 1u);
  EXPECT_EQ(r->baselines.front().label, "fused(1.1)");
  EXPECT_EQ(RequestedGamma(req), 1.1);
}

TEST(PlanTest, AutoPicksTheLeastWeightedLengthAmongTheBaselines) {
  const MapSet maps = Rubble();
  for (RepairRule rule : {RepairRule::kLocal, RepairRule::kReplan}) {
    PlanRequest req = Request(StrategyKind::kAuto, true);
    req.options.repair = rule;
    Result<PlanReport> r = Plan(maps, req);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    const StrategyResult& a = r->primary;
    ASSERT_TRUE(a.status.ok());
    const StrategyResult* pick = Find(*r, a.auto_pick);
    ASSERT_NE(pick, nullptr) << a.auto_pick;
    EXPECT_EQ(a.planning_path, pick->planning_path);
    EXPECT_EQ(a.weighted_length, pick->weighted_length);
    EXPECT_EQ(a.gap, pick->gap);
    for (const StrategyResult& b : r->baselines)
      if (b.status.ok()) {
        EXPECT_LE(a.weighted_length, b.weighted_length + 1e-9) << b.label;
      }
    if (rule == RepairRule::kLocal) {
      // By hand: map1 and pessimistic reach 2 + 2 sqrt2 (the same A* on the same grid), below
      // map2 / optimistic (5). Fused through (2,2): the replacement rule gives r = (2,3) and
      // g_blocked(2,2) = gamma * 3, so the straight row ends with E_g = 0.5 (3 gamma + 2 + 4) =
      // 1.5 gamma + 3: 4.5 at gamma 1.0 and 4.8 at 1.2 (straight, L_w 5), but 5.1 at 1.4, above
      // the detour's 2 + 2 sqrt2 = 4.83, so fused(1.4) plans the detour and ties map1. Ties go to
      // fused: the pick is fused(1.4).
      EXPECT_NEAR(a.weighted_length, 2 + 2 * kSqrt2, kTol);
      EXPECT_EQ(a.auto_pick, "fused(1.4)");
      EXPECT_NEAR(Find(*r, "fused(1.0)")->weighted_length, 5.0, kTol);
      EXPECT_NEAR(Find(*r, "fused(1.2)")->weighted_length, 5.0, kTol);
      EXPECT_NEAR(Find(*r, "map1")->weighted_length, 2 + 2 * kSqrt2, kTol);
    } else {
      EXPECT_NEAR(a.weighted_length, 4 + kSqrt2 / 2, 1e-7);
    }
  }
}

TEST(PlanTest, AutoTiesGoToFusedAtTheLowestGamma) {
  // The random obstacle at (0,4) is off the only shortest route (the straight row 2), so every
  // strategy plans that row and all L_w tie at 4: the pick is fused at the lowest gamma.
  const MapSet maps = Make({{"a", {"....#", ".....", ".....", ".....", "....."}},
                            {"b", {".....", ".....", ".....", ".....", "....."}}},
                           {0.7, 0.3});
  PlanRequest req = Request(StrategyKind::kAuto, true);
  Result<PlanReport> r = Plan(maps, req);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_NEAR(r->primary.weighted_length, 4.0, kTol);
  EXPECT_EQ(r->primary.auto_pick, "fused(1.0)");
  // The same when the requested gamma is above 1.
  req.strategy.kind = StrategyKind::kFused;
  req.strategy.gamma = 1.3;
  Result<PlanReport> f = Plan(maps, req);
  ASSERT_TRUE(f.ok());
  const StrategyResult* a = Find(*f, "auto");
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->auto_pick, "fused(1.0)");
  // Pessimistic exists here, legal in both worlds: R = 0 and G = 0.
  const StrategyResult* p = Find(*f, "pessimistic");
  ASSERT_NE(p, nullptr);
  EXPECT_NEAR(p->redundancy, 0.0, 1e-12);
  EXPECT_NEAR(p->gap, 0.0, 1e-9);
}

TEST(PlanTest, CevIsNormalisedOverTheDocumentedSet) {
  const MapSet maps = Rubble();
  for (StrategyKind kind : {StrategyKind::kFused, StrategyKind::kAuto}) {
    Result<PlanReport> r = Plan(maps, Request(kind, true));
    ASSERT_TRUE(r.ok());
    // Independent rebuild of the set: every non-auto strategy with a path, primary first.
    std::vector<const StrategyResult*> members;
    const StrategyResult* automatic = nullptr;
    std::vector<const StrategyResult*> all = {&r->primary};
    for (const StrategyResult& b : r->baselines) all.push_back(&b);
    for (const StrategyResult* s : all) {
      if (!s->status.ok()) continue;
      if (s->spec.kind == StrategyKind::kAuto) automatic = s;
      else members.push_back(s);
    }
    std::vector<TurnStats> set;
    for (const StrategyResult* s : members)
      for (const HypothesisOutcome& h : s->per_hypothesis) set.push_back(h.turns);
    const std::vector<double> cev = ComputeCev(set);
    std::size_t at = 0;
    for (const StrategyResult* s : members)
      for (const HypothesisOutcome& h : s->per_hypothesis) {
        EXPECT_GE(h.cev, 0.0);
        EXPECT_LE(h.cev, 1.0);
        EXPECT_NEAR(h.cev, cev[at++], 1e-12) << s->label;
      }
    ASSERT_NE(automatic, nullptr);
    const StrategyResult* pick = Find(*r, automatic->auto_pick);
    ASSERT_NE(pick, nullptr);
    for (std::size_t i = 0; i < automatic->per_hypothesis.size(); ++i)
      EXPECT_EQ(automatic->per_hypothesis[i].cev, pick->per_hypothesis[i].cev);
    EXPECT_NE(r->cev_set.find(std::to_string(set.size()) + " obs_paths"), std::string::npos)
        << r->cev_set;
  }
}

TEST(PlanTest, CevOfAutoAloneUsesItsOwnPaths) {
  const MapSet maps = Rubble();
  Result<PlanReport> r = Plan(maps, Request(StrategyKind::kAuto));
  ASSERT_TRUE(r.ok());
  std::vector<TurnStats> set;
  for (const HypothesisOutcome& h : r->primary.per_hypothesis) set.push_back(h.turns);
  const std::vector<double> cev = ComputeCev(set);
  for (std::size_t i = 0; i < cev.size(); ++i)
    EXPECT_NEAR(r->primary.per_hypothesis[i].cev, cev[i], 1e-12);
  EXPECT_NE(r->cev_set.find("2 obs_paths"), std::string::npos) << r->cev_set;
}

// Plan(maps, req) fails with `code`, and its message names `words`.
void ExpectPlanError(const MapSet& maps, const PlanRequest& req, StatusCode code,
                     const std::string& words) {
  Result<PlanReport> r = Plan(maps, req);
  EXPECT_EQ(r.status().code(), code) << r.status().ToString();
  EXPECT_NE(r.status().message().find(words), std::string::npos) << r.status().ToString();
}

TEST(PlanErrorTest, BadGamma) {
  const MapSet maps = Rubble();
  PlanRequest req = Request(StrategyKind::kFused);
  req.strategy.gamma = 0.5;
  ExpectPlanError(maps, req, StatusCode::kInvalidArgument, "gamma");
  req.strategy.gamma = std::nan("");
  EXPECT_EQ(Plan(maps, req).status().code(), StatusCode::kInvalidArgument);
  req = Request(StrategyKind::kOptimistic);
  req.options.gamma = 0.9;
  ExpectPlanError(maps, req, StatusCode::kInvalidArgument, "gamma");
}

TEST(PlanErrorTest, MapIndexOutOfRange) {
  const MapSet maps = Rubble();
  for (int k : {-1, 2, 7}) {
    PlanRequest req = Request(StrategyKind::kMapK);
    req.strategy.map_index = k;
    ExpectPlanError(maps, req, StatusCode::kInvalidArgument, "map_index");
  }
}

TEST(PlanErrorTest, RequestChecksAreReturnedAsTheyAre) {
  const MapSet maps = Make({{"first", {".....", ".....", ".....", ".....", "....."}},
                            {"second", {".....", ".....", "#....", ".....", "....."}},
                            {"third", {"...#.", "...#.", "...#.", "...#.", "...#."}}},
                           {0.4, 0.3, 0.3});
  PlanRequest req = Request(StrategyKind::kFused);
  req.goal = req.start;
  Result<PlanReport> r = Plan(maps, req);
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << r.status().ToString();

  // Start (2,0) blocked in hypothesis 1 ("second"); the goal (0,0) is reachable in all three.
  req = Request(StrategyKind::kFused);
  req.goal = {0, 0};
  ExpectPlanError(maps, req, StatusCode::kFailedPrecondition, "second");

  // Goal (1,4) walled off by column 3 in hypothesis 2 ("third").
  req.start = {0, 0};
  req.goal = {1, 4};
  ExpectPlanError(maps, req, StatusCode::kFailedPrecondition, "third");

  req.goal = {5, 0};
  EXPECT_EQ(Plan(maps, req).status().code(), StatusCode::kInvalidArgument);
}

// A wall at column 2 with its gap at row 0 in one world and at row 4 in the other: each world is
// connected, but with every random obstacle blocked (the pessimistic world) it is not.
MapSet TwoGaps() {
  return Make({{"top", {".....", "..#..", "..#..", "..#..", "..#.."}},
               {"bottom", {"..#..", "..#..", "..#..", "..#..", "....."}}},
              {0.5, 0.5});
}

TEST(PlanErrorTest, PessimisticPrimaryWithoutPathIsNotFound) {
  const MapSet maps = TwoGaps();
  ExpectPlanError(maps, Request(StrategyKind::kPessimistic), StatusCode::kNotFound,
                  "no pessimistic path");

  // As a baseline, it is reported without figures and the plan succeeds.
  Result<PlanReport> b = Plan(maps, Request(StrategyKind::kMapK, true));
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  const StrategyResult* p = Find(*b, "pessimistic");
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->status.code(), StatusCode::kNotFound);
  EXPECT_TRUE(p->planning_path.empty());
  EXPECT_TRUE(p->per_hypothesis.empty());
  const StrategyResult* a = Find(*b, "auto");
  ASSERT_NE(a, nullptr);
  EXPECT_TRUE(a->status.ok());
  EXPECT_NE(a->auto_pick, "pessimistic");
  // The CEV set holds only strategies with a path.
  EXPECT_EQ(b->cev_set.find("pessimistic"), std::string::npos) << b->cev_set;
}

TEST(PlanErrorTest, ExactOverBudgetIsResourceExhausted) {
  const MapSet maps = Rubble();
  PlanRequest req = Request(StrategyKind::kExact);
  req.options.exact_state_budget = 1;
  Result<PlanReport> r = Plan(maps, req);
  EXPECT_EQ(r.status().code(), StatusCode::kResourceExhausted) << r.status().ToString();
  // As a baseline it is reported, and auto answers from the other candidates.
  req.strategy.kind = StrategyKind::kAuto;
  req.include_baselines = true;
  Result<PlanReport> a = Plan(maps, req);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  const StrategyResult* e = Find(*a, "exact");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->status.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(a->primary.auto_pick, "exact");
}

TEST(PlanErrorTest, StopCheckAbortsThePlan) {
  const MapSet maps = Rubble();
  StopCheck cancel = [] { return Status::Cancelled("caller went away"); };
  Result<PlanReport> r = Plan(maps, Request(StrategyKind::kAuto, true), cancel);
  EXPECT_EQ(r.status().code(), StatusCode::kCancelled);
  // A stop check that fails later (after some polls) still aborts with its status.
  for (int after : {1, 3, 6, 12}) {
    int calls = 0;
    StopCheck late = [&calls, after] {
      return ++calls > after ? Status::DeadlineExceeded("deadline passed") : Status::Ok();
    };
    Result<PlanReport> d = Plan(maps, Request(StrategyKind::kAuto, true), late);
    EXPECT_EQ(d.status().code(), StatusCode::kDeadlineExceeded) << "after " << after;
  }
}

}  // namespace
}  // namespace rescueplan
