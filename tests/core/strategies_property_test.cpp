// Property tests of Plan on seeded random map sets, for every option combination: G >= 0 for
// every strategy (no plan beats the clairvoyant bound), every obs_path is a legal start-to-goal
// path of its hypothesis with the reported length, L_w and R follow from them, pessimistic
// R = 0, auto's L_w is no more than any candidate's, exact's is no more than any other's under
// replan, opt lengths match an independent Dijkstra (tests/support/reference_search.h), and the
// same input gives the same report.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "rescueplan/core/hypotheses.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/strategies.h"
#include "reference_search.h"

namespace rescueplan {
namespace {

struct Scenario {
  MapSet maps;
  Cell start, goal;
};

// Random map sets: a fixed layer, then per hypothesis random cells and a random rectangle.
bool MakeScenario(std::mt19937_64& rng, Scenario* out) {
  auto below = [&rng](int n) { return int(rng() % std::uint64_t(n)); };
  const int rows = 6 + below(9), cols = 6 + below(9);
  const int n = 2 + below(3);
  Grid fixed(rows, cols);
  for (int c = 0; c < rows * cols; ++c) fixed.SetBlocked(c, below(100) < 12);
  MapSetInput in;
  in.rows = rows;
  in.cols = cols;
  in.resolution = below(2) == 0 ? 1.0 : 0.5;
  in.normalise_weights = true;
  for (int i = 0; i < n; ++i) {
    Hypothesis h;
    h.weight = 1 + below(9);
    h.grid = fixed;
    for (int c = 0; c < rows * cols; ++c)
      if (below(100) < 8) h.grid.SetBlocked(c, true);
    const int r0 = below(rows), c0 = below(cols), hh = 1 + below(3), ww = 1 + below(3);
    for (int r = r0; r < std::min(rows, r0 + hh); ++r)
      for (int c = c0; c < std::min(cols, c0 + ww); ++c) h.grid.SetBlocked(r, c, true);
    in.hypotheses.push_back(std::move(h));
  }
  Result<MapSet> m = MapSet::Create(std::move(in));
  if (!m.ok()) return false;
  out->maps = std::move(m.value());
  out->start = {below(rows), below(cols)};
  out->goal = {below(rows), below(cols)};
  return true;
}

std::vector<const StrategyResult*> All(const PlanReport& r) {
  std::vector<const StrategyResult*> v = {&r.primary};
  for (const StrategyResult& b : r.baselines) v.push_back(&b);
  return v;
}

void CheckReport(const Scenario& sc, const PlanRequest& req, const PlanReport& r,
                 const std::string& where) {
  const MapSet& maps = sc.maps;
  const int start = maps.fixed().Index(sc.start), goal = maps.fixed().Index(sc.goal);
  const double res = maps.resolution();
  double bound = 0;
  for (int i = 0; i < maps.size(); ++i) {
    const double ref =
        testing::ReferenceDistances(maps.grid(i), start, req.options.search)[goal] * res;
    EXPECT_NEAR(r.opt_lengths[i], ref, 1e-9) << where << " opt " << i;
    bound += maps.weight(i) * ref;
  }
  EXPECT_NEAR(r.clairvoyant_bound, bound, 1e-9) << where;

  const StrategyResult* exact = nullptr;
  for (const StrategyResult* s : All(r)) {
    if (!s->status.ok()) {
      EXPECT_TRUE(s->per_hypothesis.empty()) << where << s->label;
      continue;
    }
    if (s->spec.kind == StrategyKind::kExact) exact = s;
    ASSERT_FALSE(s->planning_path.empty()) << where << s->label;
    EXPECT_EQ(s->planning_path.front(), start);
    EXPECT_EQ(s->planning_path.back(), goal);
    EXPECT_NEAR(s->planning_length, PathLengthCells(s->planning_path, maps.cols()) * res, 1e-9);
    ASSERT_EQ(int(s->per_hypothesis.size()), maps.size());
    double lw = 0;
    for (int i = 0; i < maps.size(); ++i) {
      const HypothesisOutcome& h = s->per_hypothesis[i];
      ASSERT_FALSE(h.obs_path.empty());
      EXPECT_EQ(h.obs_path.front(), start) << where << s->label << " hyp " << i;
      EXPECT_EQ(h.obs_path.back(), goal) << where << s->label << " hyp " << i;
      EXPECT_TRUE(PathLegal(maps.grid(i), h.obs_path, req.options.search))
          << where << s->label << " hyp " << i;
      EXPECT_NEAR(h.obs_length, PathLengthCells(h.obs_path, maps.cols()) * res, 1e-9);
      EXPECT_GE(h.obs_length, r.opt_lengths[i] - 1e-9) << where << s->label << " hyp " << i;
      EXPECT_GE(h.cev, 0.0);
      EXPECT_LE(h.cev, 1.0);
      lw += maps.weight(i) * h.obs_length;
    }
    EXPECT_NEAR(s->weighted_length, lw, 1e-9) << where << s->label;
    EXPECT_GE(s->weighted_length, r.clairvoyant_bound - 1e-9) << where << s->label;
    EXPECT_GE(s->gap, -1e-7) << where << s->label;
    EXPECT_NEAR(s->redundancy, (lw - s->planning_length) / s->planning_length * 100, 1e-7);
    if (s->spec.kind == StrategyKind::kPessimistic) {
      EXPECT_NEAR(s->redundancy, 0.0, 1e-9) << where;
    }
  }
  // Auto (the primary) is no worse than any candidate; every baseline is one.
  ASSERT_TRUE(r.primary.status.ok()) << where;
  for (const StrategyResult& b : r.baselines)
    if (b.status.ok()) {
      EXPECT_LE(r.primary.weighted_length, b.weighted_length + 1e-9) << where << b.label;
    }
  // Under replan, exact is optimal among all paths (algorithms.md §7.1), so no strategy beats it.
  if (req.options.repair == RepairRule::kReplan && exact != nullptr)
    for (const StrategyResult* s : All(r))
      if (s->status.ok()) {
        EXPECT_LE(exact->weighted_length, s->weighted_length + 1e-7) << where << s->label;
      }
}

TEST(PlanPropertyTest, RandomMapSets) {
  std::mt19937_64 rng(20240611);
  int planned = 0;
  for (int trial = 0; trial < 400; ++trial) {
    Scenario sc;
    if (!MakeScenario(rng, &sc)) continue;
    PlanRequest req;
    req.start = sc.start;
    req.goal = sc.goal;
    req.strategy.kind = StrategyKind::kAuto;
    req.include_baselines = true;
    req.options.repair = trial % 2 == 0 ? RepairRule::kLocal : RepairRule::kReplan;
    req.options.search.connectivity = trial % 3 == 2 ? Connectivity::kFour : Connectivity::kEight;
    req.options.search.allow_corner_cutting = trial % 5 == 4;
    req.options.search.heuristic = trial % 7 == 6 ? Heuristic::kEuclidean : Heuristic::kMoveModel;
    req.options.gamma = trial % 4 == 1 ? 1.1 : 1.0;
    Result<PlanReport> r = Plan(sc.maps, req);
    if (!r.ok()) {
      // Only the request checks may refuse a random scenario.
      EXPECT_TRUE(r.status().code() == StatusCode::kInvalidArgument ||
                  r.status().code() == StatusCode::kFailedPrecondition)
          << r.status().ToString();
      continue;
    }
    ++planned;
    const std::string where = "trial " + std::to_string(trial) + ": ";
    CheckReport(sc, req, *r, where);
    // Determinism: the same input gives the same paths.
    Result<PlanReport> again = Plan(sc.maps, req);
    ASSERT_TRUE(again.ok());
    const auto a = All(*r), b = All(*again);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t k = 0; k < a.size(); ++k) {
      EXPECT_EQ(a[k]->label, b[k]->label);
      EXPECT_EQ(a[k]->planning_path, b[k]->planning_path) << where << a[k]->label;
      EXPECT_EQ(a[k]->auto_pick, b[k]->auto_pick);
      EXPECT_EQ(a[k]->weighted_length, b[k]->weighted_length);
      for (std::size_t i = 0; i < a[k]->per_hypothesis.size(); ++i)
        EXPECT_EQ(a[k]->per_hypothesis[i].obs_path, b[k]->per_hypothesis[i].obs_path);
    }
    // Fused alone gives the same path as within the report.
    PlanRequest fused = req;
    fused.strategy.kind = StrategyKind::kFused;
    fused.strategy.gamma = 1.2;
    fused.include_baselines = false;
    Result<PlanReport> f = Plan(sc.maps, fused);
    const StrategyResult* in_report = nullptr;
    for (const StrategyResult* s : a)
      if (s->label == "fused(1.2)") in_report = s;
    ASSERT_NE(in_report, nullptr);
    if (in_report->status.ok()) {
      ASSERT_TRUE(f.ok()) << f.status().ToString();
      EXPECT_EQ(f->primary.planning_path, in_report->planning_path);
    } else {
      EXPECT_EQ(f.status().code(), in_report->status.code());
    }
  }
  std::printf("planned %d random scenarios\n", planned);
  EXPECT_GE(planned, 100) << "too few random scenarios passed the request checks";
}

TEST(PlanPropertyTest, GeneratedMapSets) {
  // Obstacle-level priors through the generator (algorithms.md §8), then the same report checks.
  int planned = 0;
  for (std::uint64_t seed = 1; seed <= 24; ++seed) {
    std::mt19937_64 rng(seed);
    const int n = 20 + int(rng() % 11);
    HypothesisPrior prior;
    prior.rows = n;
    prior.cols = n;
    prior.fixed = Grid(n, n);
    for (int c = 0; c < n * n; ++c) prior.fixed.SetBlocked(c, rng() % 100 < 10);
    prior.fixed.SetBlocked(n - 2, 1, false);
    prior.fixed.SetBlocked(1, n - 2, false);
    for (int j = 0; j < n / 2; ++j)
      prior.obstacles.push_back({"",
                                 RectangleCells(n, n, int(rng() % n), int(rng() % n),
                                                1 + int(rng() % 4), 1 + int(rng() % 4)),
                                 0.2 + 0.1 * double(rng() % 5)});
    GeneratorOptions o;
    o.samples = 150;
    o.clusters = 2 + int(seed % 4);
    o.seed = seed;
    Result<MapSet> maps = GenerateHypotheses(prior, o);
    ASSERT_TRUE(maps.ok()) << maps.status().ToString();
    Scenario sc{std::move(maps.value()), {n - 2, 1}, {1, n - 2}};
    PlanRequest req;
    req.start = sc.start;
    req.goal = sc.goal;
    req.strategy.kind = StrategyKind::kAuto;
    req.include_baselines = true;
    req.options.repair = seed % 2 ? RepairRule::kLocal : RepairRule::kReplan;
    Result<PlanReport> r = Plan(sc.maps, req);
    if (!r.ok()) {
      EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition) << r.status().ToString();
      continue;
    }
    ++planned;
    CheckReport(sc, req, *r, "seed " + std::to_string(seed) + ": ");
  }
  std::printf("planned %d generated scenarios\n", planned);
  EXPECT_GE(planned, 8);
}

}  // namespace
}  // namespace rescueplan
