// Tests of the repair of a planning path into obs_path_i (algorithms.md §5), both rules. Hand cases
// are worked out in the comments; the property test checks, on seeded random map sets, what
// algorithms.md §5 promises of every obs_path (legal in its hypothesis, start to goal, no shorter
// than optimal, replan length = driven length + distance to goal from the discovery point).
#include "rescueplan/core/repair.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/fused_astar.h"
#include "rescueplan/core/map_set.h"
#include "core_builders.h"
#include "test_numbers.h"

namespace rescueplan {
namespace {

using testing::kTol;

using testing::TextGrid;

Path P(const Grid& g, const std::vector<Cell>& cells) {
  Path p;
  for (const Cell& c : cells) p.push_back(g.Index(c));
  return p;
}

const RepairRule kBothRules[] = {RepairRule::kLocal, RepairRule::kReplan};

// Repairs `plan` in g under both rules: each must give the obs_path `obs`, legal in g, of length
// `length`, with `conflicts` conflicts, the first at step `first_conflict` (-1: none).
void ExpectBothRulesGive(const Grid& g, const Path& plan, const Path& obs, double length,
                         int conflicts, int first_conflict) {
  AStar ws;
  for (RepairRule rule : kBothRules) {
    SCOPED_TRACE(RepairRuleName(rule));
    auto r = RepairPath(g, plan, rule, SearchOptions{}, ws);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(r->obs_path, obs);
    EXPECT_NEAR(r->length, length, kTol);
    EXPECT_EQ(r->conflicts, conflicts);
    EXPECT_EQ(r->first_conflict, first_conflict);
    EXPECT_TRUE(PathLegal(g, r->obs_path, SearchOptions{}));
  }
}

// A legal path comes back unchanged under both rules, with no conflict.
TEST(RepairTest, PathWithoutConflictIsUnchanged) {
  Grid g = TextGrid({"....", ".#..", "...."});
  Path plan = P(g, {{0, 0}, {0, 1}, {0, 2}, {1, 3}, {2, 3}});
  ExpectBothRulesGive(g, plan, plan, 3 + kSqrt2, 0, -1);
}

// An empty stop check means "never stop", under both rules and through the detour searches.
TEST(RepairTest, EmptyStopCheckNeverStops) {
  Grid g = TextGrid({"....", ".##.", "...."});
  // Straight through the wall: a conflict, so both rules also run A* with the stop check.
  Path plan = P(g, {{0, 0}, {1, 1}, {2, 2}, {2, 3}});
  AStar ws;
  for (RepairRule rule : kBothRules) {
    auto never = RepairPath(g, plan, rule, SearchOptions{}, ws, nullptr, NeverStop());
    ASSERT_TRUE(never.ok()) << never.status().ToString();
    auto empty = RepairPath(g, plan, rule, SearchOptions{}, ws, nullptr, StopCheck{});
    ASSERT_TRUE(empty.ok()) << empty.status().ToString();
    EXPECT_EQ(empty->obs_path, never->obs_path);
    EXPECT_EQ(empty->conflicts, 1);
  }
}

// The detour goes back along the driven part, and the revisit is kept (algorithms.md §5: never cut
// before s).
//   row 0:  . . . # .       planning path (0,0) (0,1) (0,2) (0,3) (0,4); (0,3) is blocked here.
//   row 1:  . # # # .
//   row 2:  . . . . .
// Conflict at step j = 3: s = (0,2), t = (0,4). The only way from s to t: back (0,1), (0,0), down
// column 0 (the diagonals (1,0)->(2,1) and (2,3)->(1,4) cut blocked corners), along row 2 and up
// column 4: 10 steps. Spliced: (0,0) (0,1) | (0,2) (0,1) (0,0) (1,0) (2,0) .. (2,4) (1,4) (0,4).
// From s on no cell repeats ((0,1) and (0,0) repeat cells before s, which are not cut), so the
// obs_path is that, of length 2 + 10 = 12. Replan finds the same way from s: also 12, and
// DistanceField(s) = 10.
TEST(RepairTest, DetourBackAlongTheDrivenPartKeepsTheRevisit) {
  Grid g = TextGrid({"...#.", ".###.", "....."});
  Path plan = P(g, {{0, 0}, {0, 1}, {0, 2}, {0, 3}, {0, 4}});
  const std::vector<Cell> obs = {
      {0, 0}, {0, 1}, {0, 2}, {0, 1}, {0, 0}, {1, 0}, {2, 0},
      {2, 1}, {2, 2}, {2, 3}, {2, 4}, {1, 4}, {0, 4},
  };
  const Path expected = P(g, obs);
  auto dist = DistanceField(g, g.Index(0, 4), SearchOptions{});
  ASSERT_TRUE(dist.ok());
  EXPECT_NEAR((*dist)[g.Index(0, 2)], 10.0, kTol);
  ExpectBothRulesGive(g, plan, expected, 12.0, 1, 3);
  AStar ws;
  auto with_field = RepairPath(g, plan, RepairRule::kReplan, SearchOptions{}, ws, &dist.value());
  ASSERT_TRUE(with_field.ok()) << with_field.status().ToString();
  EXPECT_NEAR(with_field->length, 2.0 + (*dist)[g.Index(0, 2)], kTol);
  EXPECT_EQ(with_field->obs_path, expected);
}

// Loops after s are cut.
//   row 0:  . . # . .      planning path (0,0) (0,1) (0,2) (0,3) (1,3) (1,4); (0,2) blocked.
//   row 1:  . . . . .
// Conflict at j = 2: s = (0,1), t = (0,3). A* s -> t: the diagonals (0,1)->(1,2) and
// (1,2)->(0,3) cut the blocked corner (0,2), so the only 4-step way is (0,1) (1,1) (1,2) (1,3)
// (0,3). Spliced: (0,0) | (0,1) (1,1) (1,2) (1,3) (0,3) | (1,3) (1,4). Scanning from s, (1,3)
// appears again: drop (0,3) and the repeat -> (0,0) (0,1) (1,1) (1,2) (1,3) (1,4), length 5.
// Replan (no loop cutting) never makes that loop: A* (0,1) -> (1,4) cannot take the diagonal
// (0,1) -> (1,2), so it is (0,1) (1,1) (1,2) (1,3) (1,4), the same cells, length 1 + 4 = 5.
TEST(RepairTest, LoopsAfterTheDiscoveryPointAreCut) {
  Grid g = TextGrid({"..#..", "....."});
  Path plan = P(g, {{0, 0}, {0, 1}, {0, 2}, {0, 3}, {1, 3}, {1, 4}});
  ExpectBothRulesGive(g, plan, P(g, {{0, 0}, {0, 1}, {1, 1}, {1, 2}, {1, 3}, {1, 4}}), 5.0, 1, 2);
}

// Loop cutting undoes a detour that the rest of the planning path retraces.
//   row 0:  . . . # . .    planning (0,0) (0,1) (0,2) (0,3) (0,4) (0,5) (1,5) (2,5);
//   row 1:  . # # # # .    (0,3) blocked; goal (2,5).
//   row 2:  . . . . . .
// Conflict at j = 3, s = (0,2), t = (0,4) (free).
// Local: A* s -> t = back (0,1) (0,0), down to (2,0), row 2 to (2,5), up (1,5), (0,5), left (0,4):
//   12 steps, forced (every diagonal on the way cuts a blocked corner); the tail after t is (0,5)
//   (1,5) (2,5), which repeats cells of the detour: scanning from s, (0,5) appears again -> drop
//   (0,4) and the repeat; (1,5) again -> drop (0,5) and it; (2,5) again -> drop (1,5) and it.
//   Result: (0,0) (0,1) (0,2) (0,1) (0,0) (1,0) (2,0) .. (2,5), length 2 + 2 + 2 + 5 = 11.
// Replan: A* s -> goal = (0,2) (0,1) (0,0) (1,0) (2,0) .. (2,5): 9 steps, length 2 + 9 = 11 too.
TEST(RepairTest, LocalAndReplanAgreeAfterLoopCuttingOfATailThatTheDetourCovers) {
  Grid g = TextGrid({"...#..", ".####.", "......"});
  Path plan = P(g, {{0, 0}, {0, 1}, {0, 2}, {0, 3}, {0, 4}, {0, 5}, {1, 5}, {2, 5}});
  const std::vector<Cell> obs = {
      {0, 0}, {0, 1}, {0, 2}, {0, 1}, {0, 0}, {1, 0},
      {2, 0}, {2, 1}, {2, 2}, {2, 3}, {2, 4}, {2, 5},
  };
  ExpectBothRulesGive(g, plan, P(g, obs), 11.0, 1, 3);
}

// t walled off from s: A* s -> t fails, so the repair plans s -> goal and drops the rest.
//   row 0:  . . # . #      planning (0,0) (0,1) (0,2) (0,3) (1,4); (0,2) blocked; goal (1,4).
//   row 1:  . . # # .      (0,3) is free but enclosed: its only exit, the diagonal to (1,4),
//   row 2:  . . . . .      cuts the blocked corners (0,4) and (1,3).
// Conflict at j = 2: s = (0,1), t = (0,3), no way. A* (0,1) -> (1,4): (1,1) (2,1) (2,2) (2,3)
// (2,4) (1,4) -- (1,1)->(2,2) and (2,3)->(1,4) cut blocked corners, the way by (1,0) is longer --
// so the obs_path is (0,0) (0,1) (1,1) (2,1) (2,2) (2,3) (2,4) (1,4), length 7.
TEST(RepairTest, WalledOffTargetFallsBackToTheGoal) {
  Grid g = TextGrid({"..#.#", "..##.", "....."});
  Path plan = P(g, {{0, 0}, {0, 1}, {0, 2}, {0, 3}, {1, 4}});
  Path expected = P(g, {{0, 0}, {0, 1}, {1, 1}, {2, 1}, {2, 2}, {2, 3}, {2, 4}, {1, 4}});
  AStar ws;
  auto r = RepairPath(g, plan, RepairRule::kLocal, SearchOptions{}, ws);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->obs_path, expected);
  EXPECT_NEAR(r->length, 7.0, kTol);
  EXPECT_EQ(r->conflicts, 1);
  EXPECT_EQ(r->first_conflict, 2);
  EXPECT_TRUE(PathLegal(g, r->obs_path, SearchOptions{}));
}

// A corner-only conflict: (1,0) -> (0,1) cuts the blocked corner (0,0). Local: t = c_j = (0,1)
// itself, A* (1,0) -> (0,1) = (1,0) (1,1) (0,1), then the rest (0,2): length 3. Replan: A*
// (1,0) -> (0,2) = (1,0) (1,1) (0,2) (that diagonal's side cells (0,1), (1,2) are free): 1 + sqrt2.
// With corner cutting allowed there is no conflict.
TEST(RepairTest, CornerOnlyConflictDetoursToTheSameCell) {
  Grid g = TextGrid({"#..", "..."});
  Path plan = P(g, {{1, 0}, {0, 1}, {0, 2}});
  AStar ws;
  auto local = RepairPath(g, plan, RepairRule::kLocal, SearchOptions{}, ws);
  ASSERT_TRUE(local.ok()) << local.status().ToString();
  EXPECT_EQ(local->obs_path, P(g, {{1, 0}, {1, 1}, {0, 1}, {0, 2}}));
  EXPECT_NEAR(local->length, 3.0, kTol);
  EXPECT_EQ(local->first_conflict, 1);
  auto replan = RepairPath(g, plan, RepairRule::kReplan, SearchOptions{}, ws);
  ASSERT_TRUE(replan.ok()) << replan.status().ToString();
  EXPECT_EQ(replan->obs_path, P(g, {{1, 0}, {1, 1}, {0, 2}}));
  EXPECT_NEAR(replan->length, 1.0 + kSqrt2, kTol);
  EXPECT_EQ(replan->first_conflict, 1);
  SearchOptions cut;
  cut.allow_corner_cutting = true;
  auto r = RepairPath(g, plan, RepairRule::kLocal, cut, ws);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->obs_path, plan);
  EXPECT_EQ(r->conflicts, 0);
}

// Two separate conflicts under local: both are repaired, the second scan starts from the new s,
// and the second detour's revisit of a cell driven before that s is kept.
//   row 0:  . # . # .      planning along row 0; (0,1) and (0,3) blocked.
//   row 1:  . . . . .
// Conflict 1 at j = 1: s = (0,0), t = (0,2). Every diagonal next to (0,1) cuts it, so A* gives
// the only 4-step way (0,0) (1,0) (1,1) (1,2) (0,2). Conflict 2 at (0,2) -> (0,3): s = (0,2),
// t = (0,4), A* (0,2) (1,2) (1,3) (1,4) (0,4) (diagonals cut (0,3)). (1,2) was driven before this
// s, so nothing is cut: obs = (0,0) (1,0) (1,1) (1,2) (0,2) (1,2) (1,3) (1,4) (0,4), length 8.
// Replan: at the first conflict A* (0,0) -> (0,4) = (0,0) (1,0) .. (1,4) (0,4), length 6.
TEST(RepairTest, TwoConflictsAreBothRepaired) {
  Grid g = TextGrid({".#.#.", "....."});
  Path plan = P(g, {{0, 0}, {0, 1}, {0, 2}, {0, 3}, {0, 4}});
  AStar ws;
  auto local = RepairPath(g, plan, RepairRule::kLocal, SearchOptions{}, ws);
  ASSERT_TRUE(local.ok()) << local.status().ToString();
  EXPECT_EQ(local->obs_path,
            P(g, {{0, 0}, {1, 0}, {1, 1}, {1, 2}, {0, 2}, {1, 2}, {1, 3}, {1, 4}, {0, 4}}));
  EXPECT_EQ(local->conflicts, 2);
  EXPECT_EQ(local->first_conflict, 1);
  EXPECT_NEAR(local->length, 8.0, kTol);
  EXPECT_TRUE(PathLegal(g, local->obs_path, SearchOptions{}));
  auto replan = RepairPath(g, plan, RepairRule::kReplan, SearchOptions{}, ws);
  ASSERT_TRUE(replan.ok());
  EXPECT_EQ(replan->obs_path, P(g, {{0, 0}, {1, 0}, {1, 1}, {1, 2}, {1, 3}, {1, 4}, {0, 4}}));
  EXPECT_EQ(replan->conflicts, 1);
  EXPECT_NEAR(replan->length, 6.0, kTol);
}

TEST(RepairTest, BrokenPlanningPathsAreInternalErrors) {
  Grid g = TextGrid({"#...", "...."});
  AStar ws;
  struct Bad {
    Path path;
    const char* why;
  };
  const Bad bad[] = {
      {{}, "empty"},
      {P(g, {{0, 0}, {0, 1}}), "starts blocked"},
      {P(g, {{0, 1}, {0, 3}}), "jump of two cells"},
      {P(g, {{0, 1}, {0, 1}, {0, 2}}), "zero step"},
      {Path{1, 99}, "outside"},
  };
  for (const Bad& b : bad) {
    for (RepairRule rule : kBothRules) {
      auto r = RepairPath(g, b.path, rule, SearchOptions{}, ws);
      ASSERT_FALSE(r.ok()) << b.why;
      EXPECT_EQ(r.status().code(), StatusCode::kInternal) << b.why;
    }
  }
  SearchOptions four;
  four.connectivity = Connectivity::kFour;
  auto diag = RepairPath(g, P(g, {{0, 1}, {1, 2}}), RepairRule::kLocal, four, ws);
  EXPECT_EQ(diag.status().code(), StatusCode::kInternal);
  std::vector<double> short_field(3, 0.0);
  auto field =
      RepairPath(g, P(g, {{0, 1}, {0, 2}}), RepairRule::kReplan, SearchOptions{}, ws, &short_field);
  EXPECT_EQ(field.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(field.status().message().find("distance_to_goal"), std::string::npos);
}

// ------------------------------------------------------------------------------- property

// Random map sets (fixed obstacles plus per-hypothesis random cells), start and goal free and
// connected in every hypothesis. Planning paths: the fused path (when it exists) and every map-k
// A* path. For every hypothesis and both rules the obs_path is legal there, runs start -> goal,
// has the length it reports, and is no shorter than the optimum; under replan its length is the
// driven length up to s plus DistanceField(s), and it follows the planning path up to s.
TEST(RepairPropertyTest, ObsPathsAreLegalAndNoShorterThanOptimal) {
  std::mt19937 rng(99173);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  AStar ws;
  FusedAStar fused;
  int checked = 0, conflicted = 0;
  for (int t = 0; t < 250; ++t) {
    const int rows = 6 + int(u(rng) * 20), cols = 6 + int(u(rng) * 20), n = 1 + t % 5;
    SearchOptions o;
    if (t % 4 == 1) o.connectivity = Connectivity::kFour;
    if (t % 6 == 5) o.allow_corner_cutting = true;
    MapSetInput in;
    in.rows = rows;
    in.cols = cols;
    in.normalise_weights = true;
    Grid fixed(rows, cols);
    for (int c = 0; c < rows * cols; ++c) fixed.SetBlocked(c, u(rng) < 0.15);
    const int start = int(u(rng) * rows * cols);
    int goal = int(u(rng) * rows * cols);
    if (goal == start) goal = (start + 1) % (rows * cols);
    for (int k = 0; k < n; ++k) {
      Hypothesis h;
      h.weight = 0.2 + u(rng);
      h.grid = fixed;
      for (int c = 0; c < rows * cols; ++c)
        if (u(rng) < 0.12) h.grid.SetBlocked(c, true);
      h.grid.SetBlocked(start, false);
      h.grid.SetBlocked(goal, false);
      in.hypotheses.push_back(std::move(h));
    }
    auto maps_or = MapSet::Create(std::move(in));
    ASSERT_TRUE(maps_or.ok());
    const MapSet& maps = *maps_or;
    if (!ValidateRequest(maps, maps.grid(0).CellOf(start), maps.grid(0).CellOf(goal), o).ok())
      continue;  // goal unreachable in some hypothesis: not a valid request

    std::vector<Path> plans;
    auto f = fused.Search(maps, start, goal, o, 1.0 + 0.2 * (t % 3));
    if (f.ok()) plans.push_back(f->planning_path);
    for (int k = 0; k < n; ++k) {
      auto a = ws.Search(maps.grid(k), start, goal, o);
      ASSERT_TRUE(a.ok());
      plans.push_back(a->path);
    }
    for (int i = 0; i < n; ++i) {
      const Grid& g = maps.grid(i);
      auto opt = ws.Search(g, start, goal, o);
      ASSERT_TRUE(opt.ok());
      auto dist = DistanceField(g, goal, o);
      ASSERT_TRUE(dist.ok());
      for (const Path& plan : plans) {
        for (RepairRule rule : kBothRules) {
          const std::vector<double>* field =
              (t % 2 == 0 && rule == RepairRule::kReplan) ? &dist.value() : nullptr;
          auto r = RepairPath(g, plan, rule, o, ws, field);
          ASSERT_TRUE(r.ok()) << "case " << t << ": " << r.status().ToString();
          const Path& obs = r->obs_path;
          ++checked;
          ASSERT_FALSE(obs.empty());
          EXPECT_EQ(obs.front(), start) << t;
          EXPECT_EQ(obs.back(), goal) << t;
          EXPECT_TRUE(PathLegal(g, obs, o)) << "case " << t << " hypothesis " << i;
          EXPECT_NEAR(r->length, PathLengthCells(obs, cols), 1e-9 * (1 + r->length)) << t;
          EXPECT_GE(r->length, opt->length - 1e-9) << t;
          if (r->conflicts == 0) {
            EXPECT_EQ(obs, plan);
            EXPECT_EQ(r->first_conflict, -1);
            continue;
          }
          ++conflicted;
          const int j = r->first_conflict;
          ASSERT_GE(j, 1);
          // Up to s = c_{j-1} the robot drove the planning path unchanged, under both rules.
          ASSERT_GE(obs.size(), std::size_t(j));
          EXPECT_TRUE(std::equal(plan.begin(), plan.begin() + j, obs.begin())) << t;
          if (rule == RepairRule::kReplan) {
            const double driven = PathLengthCells(Path(plan.begin(), plan.begin() + j), cols);
            EXPECT_NEAR(r->length, driven + (*dist)[plan[j - 1]], 1e-9 * (1 + r->length)) << t;
            EXPECT_EQ(r->conflicts, 1);
          }
        }
      }
    }
  }
  EXPECT_GT(checked, 1000);
  EXPECT_GT(conflicted, 200);  // the property is exercised on real conflicts
}

}  // namespace
}  // namespace rescueplan
