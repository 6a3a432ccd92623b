// Tests of EvaluatePath: a caller's path equal to a strategy's planning path gets that strategy's
// figures, and every malformed path is rejected with kInvalidArgument naming the step or cell.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "rescueplan/core/map_set.h"
#include "rescueplan/core/strategies.h"
#include "core_builders.h"

namespace rescueplan {
namespace {

using testing::TextGrid;

// 5 x 5; (1,3) and (2,3) are fixed obstacles (blocked in both worlds); (3,1) is rubble in world
// "a" only. Start (2,0) = index 10, goal (2,4) = index 14.
MapSet Worlds() {
  MapSetInput in;
  in.rows = 5;
  in.cols = 5;
  Hypothesis a{"a", 0.6, TextGrid({".....", "...#.", "...#.", ".#...", "....."})};
  Hypothesis b{"b", 0.4, TextGrid({".....", "...#.", "...#.", ".....", "....."})};
  in.hypotheses = {a, b};
  return testing::Valid(MapSet::Create(std::move(in)));
}

void ExpectSameFigures(const StrategyResult& a, const StrategyResult& b) {
  EXPECT_EQ(a.planning_path, b.planning_path);
  EXPECT_DOUBLE_EQ(a.planning_length, b.planning_length);
  EXPECT_DOUBLE_EQ(a.weighted_length, b.weighted_length);
  EXPECT_DOUBLE_EQ(a.redundancy, b.redundancy);
  EXPECT_DOUBLE_EQ(a.gap, b.gap);
  EXPECT_DOUBLE_EQ(a.closeness_mean, b.closeness_mean);
  EXPECT_DOUBLE_EQ(a.closeness_std, b.closeness_std);
  EXPECT_EQ(a.planning_turns.turns, b.planning_turns.turns);
  ASSERT_EQ(a.per_hypothesis.size(), b.per_hypothesis.size());
  for (std::size_t i = 0; i < a.per_hypothesis.size(); ++i) {
    const HypothesisOutcome& x = a.per_hypothesis[i];
    const HypothesisOutcome& y = b.per_hypothesis[i];
    EXPECT_EQ(x.obs_path, y.obs_path) << i;
    EXPECT_DOUBLE_EQ(x.obs_length, y.obs_length);
    EXPECT_EQ(x.conflicts, y.conflicts);
    EXPECT_DOUBLE_EQ(x.closeness.c, y.closeness.c);
    EXPECT_DOUBLE_EQ(x.closeness.percent, y.closeness.percent);
    EXPECT_EQ(x.turns.turns, y.turns.turns);
    EXPECT_EQ(x.turns.sharp_turns, y.turns.sharp_turns);
    EXPECT_EQ(x.turns.consecutive_turns, y.turns.consecutive_turns);
  }
}

TEST(EvaluatePathTest, MapKPathGetsMapKFigures) {
  const MapSet maps = Worlds();
  for (RepairRule rule : {RepairRule::kLocal, RepairRule::kReplan}) {
    for (int k = 0; k < maps.size(); ++k) {
      PlanRequest req;
      req.start = {2, 0};
      req.goal = {2, 4};
      req.options.repair = rule;
      req.strategy.kind = StrategyKind::kMapK;
      req.strategy.map_index = k;
      Result<PlanReport> plan = Plan(maps, req);
      ASSERT_TRUE(plan.ok()) << plan.status().ToString();
      Result<StrategyResult> ev = EvaluatePath(maps, plan->primary.planning_path, req.options);
      ASSERT_TRUE(ev.ok()) << ev.status().ToString();
      EXPECT_EQ(ev->label, "evaluated");
      EXPECT_TRUE(ev->status.ok());
      ExpectSameFigures(*ev, plan->primary);
    }
  }
}

TEST(EvaluatePathTest, PathAcrossRubbleIsRepaired) {
  // (2,0) (3,1) (4,2) (4,3) (3,4) (2,4): legal by the fixed layer, but (3,1) is rubble in "a".
  const MapSet maps = Worlds();
  const Path p = {10, 16, 22, 23, 19, 14};
  Result<StrategyResult> ev = EvaluatePath(maps, p, PlanOptions());
  ASSERT_TRUE(ev.ok()) << ev.status().ToString();
  EXPECT_GE(ev->per_hypothesis[0].conflicts, 1);
  EXPECT_EQ(ev->per_hypothesis[1].conflicts, 0);
  EXPECT_EQ(ev->per_hypothesis[1].obs_path, p);
  EXPECT_NEAR(ev->planning_length, 2 + 3 * kSqrt2, 1e-9);
  EXPECT_GE(ev->gap, -1e-9);
  for (const HypothesisOutcome& h : ev->per_hypothesis) {
    EXPECT_GE(h.cev, 0.0);
    EXPECT_LE(h.cev, 1.0);
  }
}

void ExpectInvalid(const MapSet& maps, const Path& p, const std::string& part,
                   const PlanOptions& o = PlanOptions()) {
  Result<StrategyResult> ev = EvaluatePath(maps, p, o);
  EXPECT_EQ(ev.status().code(), StatusCode::kInvalidArgument) << ev.status().ToString();
  EXPECT_NE(ev.status().message().find(part), std::string::npos) << ev.status().ToString();
}

TEST(EvaluatePathTest, MalformedPathsNameTheStep) {
  const MapSet maps = Worlds();
  ExpectInvalid(maps, {}, "empty");
  ExpectInvalid(maps, {10}, "at least 2");
  // A gap: (2,0) -> (2,2) is two columns.
  ExpectInvalid(maps, {10, 11, 13, 14}, "step 2 (row 2, col 1) -> (row 2, col 3)");
  ExpectInvalid(maps, {10, 11, 11, 12}, "step 2");  // a repeated cell is no move
  // Outside the grid.
  ExpectInvalid(maps, {10, 25}, "path cell 1 (index 25) is outside");
  ExpectInvalid(maps, {-3, 10}, "path cell 0");
  // Into the fixed obstacle (1,3) from (1,2).
  ExpectInvalid(maps, {10, 6, 7, 8, 9, 14},
                "step 3 (row 1, col 2) -> (row 1, col 3) enters a fixed obstacle");
  // A diagonal in the 4-connected model.
  PlanOptions four;
  four.search.connectivity = Connectivity::kFour;
  ExpectInvalid(maps, {10, 16, 17, 18, 19, 14}, "step 1 (row 2, col 0) -> (row 3, col 1)", four);
}

TEST(EvaluatePathTest, CornerSqueezeBetweenFixedObstacles) {
  // Fixed obstacles at (0,1) and (1,0): the diagonal (0,0) -> (1,1) is illegal everywhere unless
  // corner cutting is allowed.
  MapSetInput in;
  in.rows = 3;
  in.cols = 3;
  in.hypotheses = {{"only", 1.0, TextGrid({".#.", "#..", "..."})}};
  Result<MapSet> m = MapSet::Create(std::move(in));
  ASSERT_TRUE(m.ok());
  ExpectInvalid(*m, {0, 4, 8}, "step 1 (row 0, col 0) -> (row 1, col 1)");
  PlanOptions cut;
  cut.search.allow_corner_cutting = true;
  Result<StrategyResult> ev = EvaluatePath(*m, {0, 4, 8}, cut);
  EXPECT_TRUE(ev.ok()) << ev.status().ToString();
}

TEST(EvaluatePathTest, RequestChecksApplyToItsEnds) {
  const MapSet maps = Worlds();
  // Ends on its start.
  Result<StrategyResult> loop = EvaluatePath(maps, {10, 11, 10}, PlanOptions());
  EXPECT_EQ(loop.status().code(), StatusCode::kInvalidArgument);
  // Starts on the rubble of world "a" (3,1).
  Result<StrategyResult> blocked = EvaluatePath(maps, {16, 17, 18}, PlanOptions());
  EXPECT_EQ(blocked.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(blocked.status().message().find("hypothesis 0 'a'"), std::string::npos)
      << blocked.status().ToString();
  // Bad options are named.
  PlanOptions bad;
  bad.exact_state_budget = 0;
  EXPECT_EQ(EvaluatePath(maps, {10, 11}, bad).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace rescueplan
