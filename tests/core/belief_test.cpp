// Tests of the belief (belief.h) and of the effective map set built from it (mission.h):
// posterior arithmetic worked by hand, overlay precedence, elimination and fallback, and
// rejected observations leaving the belief unchanged.
#include "rescueplan/core/belief.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "rescueplan/core/mission.h"
#include "core_builders.h"

namespace rescueplan {
namespace {

std::shared_ptr<const MapSet> Maps(const std::vector<std::vector<std::string>>& grids,
                                   const std::vector<double>& weights) {
  MapSetInput in;
  in.rows = int(grids[0].size());
  in.cols = int(grids[0][0].size());
  for (std::size_t i = 0; i < grids.size(); ++i)
    in.hypotheses.push_back({"", weights[i], testing::TextGrid(grids[i])});
  return std::make_shared<const MapSet>(testing::Valid(MapSet::Create(std::move(in))));
}

// Three hypotheses on one row: h0 has (0,2) blocked, h1 has (0,1) blocked, h2 is all free.
std::shared_ptr<const MapSet> ThreeMaps() {
  return Maps({{"..#."}, {".#.."}, {"...."}}, {0.5, 0.3, 0.2});
}

Belief Make(std::shared_ptr<const MapSet> maps, double eps) {
  return testing::Valid(Belief::Create(std::move(maps), eps));
}

Observation FreeBlocked(std::vector<Cell> free_cells, std::vector<Cell> blocked_cells) {
  Observation o;
  o.free_cells = std::move(free_cells);
  o.blocked_cells = std::move(blocked_cells);
  return o;
}

// Observing (0,1) free and (0,2) blocked: h0 right twice, h1 wrong twice, h2 one of each.
void ObserveTwo(Belief& b) {
  Result<ObserveResult> r = b.Observe(FreeBlocked({{0, 1}}, {{0, 2}}));
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->observed_cells, 2);
  ASSERT_EQ(r->changes.size(), 2u);
  EXPECT_EQ(r->changes[0].index, 1);
  EXPECT_EQ(r->changes[0].after, CellKnowledge::kFree);
  EXPECT_EQ(r->changes[1].index, 2);
  EXPECT_EQ(r->changes[1].after, CellKnowledge::kBlocked);
}

void ExpectWeights(const Belief& b, std::vector<double> unnormalised) {
  double sum = 0;
  for (double u : unnormalised) sum += u;
  const BeliefSnapshot s = b.Snapshot();
  ASSERT_EQ(s.hypotheses.size(), unnormalised.size());
  for (std::size_t i = 0; i < unnormalised.size(); ++i)
    EXPECT_NEAR(s.hypotheses[i].weight, unnormalised[i] / sum, 1e-12) << "hypothesis " << i;
}

TEST(BeliefArithmetic, SoftDefaultByHand) {
  Belief b = Make(ThreeMaps(), kDefaultMismatchFactor);
  ObserveTwo(b);
  // w_i * 0.1^m * 0.9^k: 0.5 * 0.81, 0.3 * 0.01, 0.2 * 0.1 * 0.9.
  ExpectWeights(b, {0.405, 0.003, 0.018});
  const BeliefSnapshot s = b.Snapshot();
  EXPECT_TRUE(s.usable);
  EXPECT_EQ(s.known_cells, 2);
  EXPECT_EQ(s.hypotheses[0].wrong, 0);
  EXPECT_EQ(s.hypotheses[0].right, 2);
  EXPECT_TRUE(s.hypotheses[0].consistent);
  EXPECT_EQ(s.hypotheses[1].wrong, 2);
  EXPECT_EQ(s.hypotheses[1].right, 0);
  EXPECT_FALSE(s.hypotheses[1].consistent);
  EXPECT_EQ(s.hypotheses[2].wrong, 1);
  EXPECT_EQ(s.hypotheses[2].right, 1);
  EXPECT_NEAR(s.hypotheses[1].log_weight, std::log(0.3) + 2 * std::log(0.1), 1e-12);
}

TEST(BeliefArithmetic, HardEliminationByHand) {
  Belief b = Make(ThreeMaps(), 0.0);
  ObserveTwo(b);
  ExpectWeights(b, {0.5, 0, 0});
  const BeliefSnapshot s = b.Snapshot();
  EXPECT_TRUE(s.usable);
  EXPECT_TRUE(std::isinf(s.hypotheses[1].log_weight));
  EXPECT_TRUE(s.hypotheses[1].negligible);
  EXPECT_TRUE(s.hypotheses[2].negligible);
  EXPECT_FALSE(s.hypotheses[0].negligible);
}

TEST(BeliefArithmetic, ThirdFactorByHand) {
  Belief b = Make(ThreeMaps(), 0.3);
  ObserveTwo(b);
  // 0.5 * 0.7^2, 0.3 * 0.3^2, 0.2 * 0.3 * 0.7.
  ExpectWeights(b, {0.245, 0.027, 0.042});
}

TEST(BeliefArithmetic, SetMismatchFactorKeepsCounts) {
  Belief b = Make(ThreeMaps(), 0.1);
  ObserveTwo(b);
  const std::uint64_t g = b.generation();
  ASSERT_TRUE(b.SetMismatchFactor(0.3).ok());
  EXPECT_GT(b.generation(), g);
  ExpectWeights(b, {0.245, 0.027, 0.042});
  EXPECT_EQ(b.SetMismatchFactor(1.0).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(b.SetMismatchFactor(-0.1).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(b.SetMismatchFactor(std::nan("")).code(), StatusCode::kInvalidArgument);
  EXPECT_DOUBLE_EQ(b.mismatch_factor(), 0.3);
}

TEST(BeliefArithmetic, ReobservationReplacesTheEarlierValue) {
  Belief b = Make(ThreeMaps(), 0.1);
  ObserveTwo(b);
  Result<ObserveResult> r = b.Observe(FreeBlocked({{0, 2}, {0, 1}}, {}));
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->changes.size(), 1u);  // (0,1) was already free
  EXPECT_EQ(r->changes[0].index, 2);
  EXPECT_EQ(r->changes[0].before, CellKnowledge::kBlocked);
  EXPECT_EQ(b.known_cells(), 2);
  // Now (0,1) and (0,2) free: h0 one of each, h1 one of each, h2 right twice.
  ExpectWeights(b, {0.5 * 0.09, 0.3 * 0.09, 0.2 * 0.81});
}

TEST(BeliefArithmetic, PatchesCountLikeLists) {
  Belief a = Make(ThreeMaps(), 0.1);
  Belief b = Make(ThreeMaps(), 0.1);
  ObserveTwo(a);
  Observation o;
  o.patches.push_back({{0, 0}, {{-1, 0, 1}}});  // (0,0) not observed
  ASSERT_TRUE(b.Observe(o).ok());
  EXPECT_EQ(b.known_cells(), 2);
  EXPECT_EQ(a.overlay(), b.overlay());
  EXPECT_EQ(a.PosteriorWeights(), b.PosteriorWeights());
}

TEST(BeliefArithmetic, LongMissionsDoNotUnderflow) {
  // 100 x 100: h0 blocks row 0, h1 blocks rows 0 and 1. Observing everything free gives
  // m = 100 / 200: 0.1^100 underflows no double, but a direct product of thousands of cells
  // would; the posterior ratio is (0.1 / 0.9)^100 relative, i.e. h1 is negligible.
  std::vector<std::string> g0(100, std::string(100, '.')), g1 = g0, g2 = g0;
  g0[0] = std::string(100, '#');
  g1[0] = g1[1] = std::string(100, '#');
  g2[5] = std::string(100, '#');
  auto maps = Maps({g0, g1, g2}, {0.4, 0.4, 0.2});
  Belief b = Make(maps, 0.1);
  Observation o;
  for (int r = 0; r < 100; ++r)
    for (int c = 0; c < 100; ++c) o.free_cells.push_back({r, c});
  ASSERT_TRUE(b.Observe(o).ok());
  const BeliefSnapshot s = b.Snapshot();
  ASSERT_TRUE(s.usable);
  // h0 and h2 both got 100 cells wrong and 9900 right: 0.9^9900 ~ 1e-453 underflows a direct
  // product, yet their ratio is their prior ratio 2 : 1.
  EXPECT_NEAR(s.hypotheses[0].weight, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(s.hypotheses[2].weight, 1.0 / 3.0, 1e-12);
  EXPECT_TRUE(s.hypotheses[1].negligible);
  EXPECT_FALSE(s.hypotheses[0].negligible);
  for (const HypothesisBelief& h : s.hypotheses) EXPECT_TRUE(std::isfinite(h.weight));
}

TEST(BeliefArithmetic, NegligibleThresholdIsRelativeToTheBest) {
  // h1 wrong on n cells that h0 has right: relative weight (0.1 / 0.9)^n. n = 12: 3.5e-12
  // (kept), n = 13: 3.9e-13 (dropped), with equal priors.
  for (int n : {12, 13}) {
    std::vector<std::string> g0 = {std::string(20, '.')}, g1 = g0;
    for (int c = 0; c < n; ++c) g1[0][c] = '#';
    Belief b = Make(Maps({g0, g1}, {0.5, 0.5}), 0.1);
    Observation o;
    for (int c = 0; c < n; ++c) o.free_cells.push_back({0, c});
    ASSERT_TRUE(b.Observe(o).ok());
    const double rel = std::pow(0.1 / 0.9, n);
    EXPECT_EQ(b.Snapshot().hypotheses[1].negligible, rel < kNegligibleRelativeWeight) << n;
    EXPECT_NEAR(b.Snapshot().hypotheses[1].weight, rel / (1 + rel), 1e-20);
  }
}

// ------------------------------------------------------------------ rejected observations

void ExpectUnchanged(const Belief& before, const Belief& after) {
  EXPECT_EQ(before.overlay(), after.overlay());
  EXPECT_EQ(before.generation(), after.generation());
  EXPECT_EQ(before.known_cells(), after.known_cells());
  EXPECT_EQ(before.PosteriorWeights(), after.PosteriorWeights());
}

TEST(BeliefObserve, OutsideCellIsInvalidAndChangesNothing) {
  Belief b = Make(ThreeMaps(), 0.1);
  ObserveTwo(b);
  const Belief copy = b;
  // A valid cell first: validation must finish before anything is applied.
  Result<ObserveResult> r = b.Observe(FreeBlocked({{0, 0}}, {{0, 3}, {1, 0}}));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("blocked_cells[1] cell (row 1, col 0) is outside"),
            std::string::npos)
      << r.status().message();
  ExpectUnchanged(copy, b);
  Observation o;
  o.patches.push_back({{0, 2}, {{0, 0, 0}}});
  r = b.Observe(o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("(row 0, col 4)"), std::string::npos) << r.status().message();
  ExpectUnchanged(copy, b);
  // A patch reaching past INT_MAX names the cell as computed, not wrapped to a negative row.
  o.patches[0] = {{std::numeric_limits<int>::max(), 0}, {{-1}, {0}}};
  r = b.Observe(o);
  EXPECT_NE(r.status().message().find("row 1 value 0 (cell (row 2147483648, col 0)) is outside"),
            std::string::npos)
      << r.status().message();
  o.patches[0] = {{-1, 0}, {{0}}};
  EXPECT_EQ(b.Observe(o).status().code(), StatusCode::kInvalidArgument);
  o.patches[0] = {{0, 0}, {{2}}};
  r = b.Observe(o);
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("is 2"), std::string::npos) << r.status().message();
  ExpectUnchanged(copy, b);
}

TEST(BeliefObserve, ContradictionInOneCallIsInvalidAndNamesTheCell) {
  Belief b = Make(ThreeMaps(), 0.1);
  ObserveTwo(b);
  const Belief copy = b;
  Observation o = FreeBlocked({{0, 0}, {0, 3}}, {});
  o.patches.push_back({{0, 3}, {{1}}});
  Result<ObserveResult> r = b.Observe(o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("cell (row 0, col 3) is observed both free and blocked"),
            std::string::npos)
      << r.status().message();
  ExpectUnchanged(copy, b);
  // The same value twice is no contradiction.
  EXPECT_TRUE(b.Observe(FreeBlocked({{0, 3}, {0, 3}}, {})).ok());
}

TEST(BeliefObserve, CreateRejectsBadInput) {
  EXPECT_EQ(Belief::Create(nullptr).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Belief::Create(ThreeMaps(), 1.0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Belief::Create(ThreeMaps(), -0.5).status().code(), StatusCode::kInvalidArgument);
}

TEST(BeliefObserve, ResetRestoresThePrior) {
  Belief b = Make(ThreeMaps(), 0.1);
  ObserveTwo(b);
  const std::uint64_t g = b.generation();
  b.Reset();
  EXPECT_GT(b.generation(), g);
  EXPECT_EQ(b.known_cells(), 0);
  ExpectWeights(b, {0.5, 0.3, 0.2});
}

// ------------------------------------------------------------------ overlay and effective maps

// 3 x 5 worlds; (1,2) is a fixed obstacle, (0,2) a random one (blocked in h0 only).
std::shared_ptr<const MapSet> WallMaps() {
  return Maps({{"..#..", "..#..", "....."}, {".....", "..#..", "....."}}, {0.6, 0.4});
}

TEST(BeliefOverlay, ObservedCellsOverrideFixedAndRandomObstacles) {
  Belief b = Make(WallMaps(), 0.1);
  // The fixed obstacle (1,2) is seen free, the random (0,2) seen free, (2,2) seen blocked.
  ASSERT_TRUE(b.Observe(FreeBlocked({{1, 2}, {0, 2}}, {{2, 2}})).ok());
  for (int i = 0; i < 2; ++i) {
    const Grid g = EffectiveGrid(b, i);
    EXPECT_FALSE(g.Blocked(1, 2)) << i;
    EXPECT_FALSE(g.Blocked(0, 2)) << i;
    EXPECT_TRUE(g.Blocked(2, 2)) << i;
  }
  Result<BeliefMapSet> m = BuildBeliefMapSet(b, {1, 0}, {1, 4}, SearchOptions());
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  ASSERT_FALSE(m->fallback);
  ASSERT_EQ(m->maps->size(), 2);
  EXPECT_FALSE(m->maps->fixed().Blocked(1, 2));
  EXPECT_TRUE(m->maps->fixed().Blocked(2, 2));
  // Posterior: h0 has all three wrong (m0 = 3, k0 = 0); h1 has (0,2) right and the other two
  // wrong (m1 = 2, k1 = 1).
  const double u0 = 0.6 * std::pow(0.1, 3), u1 = 0.4 * 0.01 * 0.9;
  EXPECT_NEAR(m->maps->weight(0), u0 / (u0 + u1), 1e-12);
  // The known world keeps unobserved fixed obstacles only when asked.
  const Grid known = KnownWorld(b, true);
  EXPECT_FALSE(known.Blocked(1, 2));
  EXPECT_TRUE(known.Blocked(2, 2));
  EXPECT_FALSE(known.Blocked(0, 2));
}

TEST(BeliefOverlay, KnownWorldKeepsUnobservedFixedObstacles) {
  Belief b = Make(WallMaps(), 0.1);
  EXPECT_TRUE(KnownWorld(b, true).Blocked(1, 2));
  EXPECT_FALSE(KnownWorld(b, false).Blocked(1, 2));
  EXPECT_FALSE(KnownWorld(b, true).Blocked(0, 2));  // random obstacles are not known
}

TEST(BeliefOverlay, AllHypothesesEliminatedFallsBackToTheKnownWorld) {
  Belief b = Make(WallMaps(), 0.0);
  // (2,1) blocked contradicts both; (1,2) free contradicts both.
  ASSERT_TRUE(b.Observe(FreeBlocked({{1, 2}}, {{2, 1}})).ok());
  EXPECT_FALSE(b.Snapshot().usable);
  for (double w : b.PosteriorWeights()) EXPECT_EQ(w, 0.0);
  Result<BeliefMapSet> m = BuildBeliefMapSet(b, {2, 0}, {2, 4}, SearchOptions());
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_TRUE(m->fallback);
  EXPECT_NE(m->fallback_reason.find("eliminated"), std::string::npos);
  ASSERT_EQ(m->maps->size(), 1);
  EXPECT_EQ(m->maps->grid(0).data(), KnownWorld(b, true).data());
  for (MissionStrategyKind k : {MissionStrategyKind::kExact, MissionStrategyKind::kFused,
                                MissionStrategyKind::kAuto, MissionStrategyKind::kFreeSpace}) {
    Result<MissionPlan> p = PlanUnderBelief(b, {2, 0}, {2, 4}, {k, 1.0}, PlanOptions());
    ASSERT_TRUE(p.ok()) << p.status().ToString();
    EXPECT_TRUE(p->belief_fallback);
    EXPECT_TRUE(PathLegal(KnownWorld(b, true), p->path, SearchOptions()));
    EXPECT_FALSE(KnownWorld(b, true).Blocked(p->path[1]));
  }
}

TEST(BeliefOverlay, HypothesisWithGoalWalledOffIsDroppedNotFatal) {
  // h0's random wall at column 3 (rows 0-1) plus an observed blocked (2,3) walls the goal off
  // in h0 only; h1 stays usable.
  auto maps = Maps({{"...#.", "...#.", "....."}, {".....", ".....", "....."}}, {0.7, 0.3});
  Belief b = Make(maps, 0.1);
  ASSERT_TRUE(b.Observe(FreeBlocked({}, {{2, 3}})).ok());
  Result<BeliefMapSet> m = BuildBeliefMapSet(b, {1, 0}, {1, 4}, SearchOptions());
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_FALSE(m->fallback);
  ASSERT_EQ(m->use.size(), 2u);
  EXPECT_EQ(m->use[0], HypothesisUse::kGoalUnreachable);
  EXPECT_EQ(m->use[1], HypothesisUse::kUsed);
  ASSERT_EQ(m->source, std::vector<int>{1});
  EXPECT_DOUBLE_EQ(m->maps->weight(0), 1.0);
  // The same with precomputed fields.
  Result<BeliefFields> f = BeliefFields::Create(b, {1, 4}, SearchOptions());
  ASSERT_TRUE(f.ok());
  Result<BeliefMapSet> m2 = BuildBeliefMapSet(b, {1, 0}, {1, 4}, SearchOptions(), &*f);
  ASSERT_TRUE(m2.ok());
  EXPECT_EQ(m2->use, m->use);
}

// Every field of two map sets, bit for bit (weights compared as doubles with ==).
void ExpectSameMapSet(const MapSet& a, const MapSet& b) {
  ASSERT_EQ(a.size(), b.size());
  for (int i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.hypothesis(i).name, b.hypothesis(i).name);
    EXPECT_EQ(a.weight(i), b.weight(i)) << "hypothesis " << i;
    EXPECT_EQ(a.grid(i).data(), b.grid(i).data()) << "hypothesis " << i;
  }
  EXPECT_EQ(a.blocked_mask(), b.blocked_mask());
  EXPECT_EQ(a.fixed().data(), b.fixed().data());
  EXPECT_EQ(a.any_blocked().data(), b.any_blocked().data());
  EXPECT_EQ(a.all_mask(), b.all_mask());
}

// The effective map set the fields keep (changed in place by Update and by new weights) is, after
// every one of a seeded run of observations, the map set BuildBeliefMapSet builds without fields;
// and a map set a plan still holds is never changed under it.
TEST(BeliefOverlay, KeptEffectiveMapSetEqualsAFreshOne) {
  std::mt19937 rng(7);
  constexpr int kRows = 12, kCols = 12, kN = 5;
  std::vector<std::vector<std::string>> grids(kN, std::vector<std::string>(kRows));
  std::bernoulli_distribution wall(0.2);
  for (auto& g : grids)
    for (auto& row : g)
      for (int c = 0; c < kCols; ++c) row += wall(rng) ? '#' : '.';
  for (auto& g : grids) g[0][0] = g[kRows - 1][kCols - 1] = '.';
  Belief b = Make(Maps(grids, {0.3, 0.2, 0.2, 0.2, 0.1}), 0.1);
  const Cell goal{kRows - 1, kCols - 1};
  Result<BeliefFields> f = BeliefFields::Create(b, goal, SearchOptions());
  ASSERT_TRUE(f.ok());
  std::uniform_int_distribution<int> cell(0, kRows * kCols - 1);
  std::shared_ptr<const MapSet> held;
  MapSet held_copy;  // What `held` was when taken.
  int compared = 0, subsets = 0;
  std::vector<int> last_source;
  for (int step = 0; step < 80; ++step) {
    Observation o;
    for (int k = 0; k < 3; ++k) {
      const int c = cell(rng);
      if (c == goal.row * kCols + goal.col) continue;
      (wall(rng) ? o.blocked_cells : o.free_cells).push_back({c / kCols, c % kCols});
    }
    Result<ObserveResult> r = b.Observe(o);
    if (!r.ok()) continue;  // A contradiction within the call: the belief is unchanged.
    ASSERT_TRUE(f->Update(b, r->changes).ok());
    const Cell robot{0, 0};
    if (b.Known(0) == CellKnowledge::kBlocked) break;
    Result<BeliefMapSet> warm = BuildBeliefMapSet(b, robot, goal, SearchOptions(), &*f);
    Result<BeliefMapSet> cold = BuildBeliefMapSet(b, robot, goal, SearchOptions());
    ASSERT_EQ(warm.ok(), cold.ok());
    if (!warm.ok()) break;  // The goal is walled off in the known world.
    ASSERT_EQ(warm->source, cold->source);
    ASSERT_EQ(warm->fallback, cold->fallback);
    ExpectSameMapSet(*warm->maps, *cold->maps);
    if (held) ExpectSameMapSet(*held, held_copy);  // Held across updates: unchanged.
    subsets += step > 0 && warm->source != last_source;
    last_source = warm->source;
    ++compared;
    if (step % 7 == 0) {  // A plan that keeps its map set for a while.
      held = warm->maps;
      held_copy = *held;
    }
    if (step % 7 == 3) held.reset();
  }
  EXPECT_GT(compared, 40);
  EXPECT_GE(subsets, 1);  // The kept map set was also rebuilt for another subset.
}

TEST(BeliefOverlay, PlanRequestErrors) {
  Belief b = Make(WallMaps(), 0.1);
  ASSERT_TRUE(b.Observe(FreeBlocked({}, {{0, 4}})).ok());
  const SearchOptions o;
  EXPECT_EQ(BuildBeliefMapSet(b, {3, 0}, {0, 0}, o).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(BuildBeliefMapSet(b, {0, 0}, {0, 0}, o).status().code(), StatusCode::kInvalidArgument);
  Result<BeliefMapSet> r = BuildBeliefMapSet(b, {0, 0}, {0, 4}, o);
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("goal (row 0, col 4) is known blocked"), std::string::npos);
  MissionStrategy bad{MissionStrategyKind::kFused, 0.5};
  EXPECT_EQ(PlanUnderBelief(b, {0, 0}, {2, 4}, bad, PlanOptions()).status().code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace rescueplan
