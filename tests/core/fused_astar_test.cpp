// Tests of the improved (fused) multi-map A* (algorithms.md §4). Small cases are worked out by hand
// in the comments (expansion by expansion where the order matters); the larger ones are properties
// checked against traditional A* (algorithms.md §3) on seeded random grids.
#include "rescueplan/core/fused_astar.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/map_set.h"
#include "core_builders.h"
#include "test_numbers.h"

namespace rescueplan {
namespace {

using testing::kTol;

MapSet MakeMaps(const std::vector<std::vector<std::string>>& hyps, const std::vector<double>& w) {
  MapSetInput in;
  in.rows = int(hyps[0].size());
  in.cols = int(hyps[0][0].size());
  for (std::size_t k = 0; k < hyps.size(); ++k) {
    Hypothesis h;
    h.weight = w[k];
    h.grid = testing::TextGrid(hyps[k]);
    in.hypotheses.push_back(std::move(h));
  }
  return testing::Valid(MapSet::Create(std::move(in)));
}

int Idx(const MapSet& m, int r, int c) { return r * m.cols() + c; }

Path PathOf(const MapSet& m, const std::vector<Cell>& cells) {
  Path p;
  for (const Cell& c : cells) p.push_back(Idx(m, c.row, c.col));
  return p;
}

// Row-major free cells of a straight run of a row, for expected paths.
std::vector<Cell> RowRun(int row, int c0, int c1) {
  std::vector<Cell> out;
  for (int c = c0; c <= c1; ++c) out.push_back({row, c});
  return out;
}

// ------------------------------------------------------------------------ replacement and gamma

// Two hypotheses, w = (0.2, 0.8), 8-connected, no corner cutting:
//   row 0:  . . . . X . .      X = (0,4), blocked in H1 only
//   row 1:  . # # # # # .
//   row 2:  . . . . . . .
// start (0,0), goal (0,6). Direct route: row 0 (6 steps). The only other route goes down
// column 0, along row 2 and up column 6: (0,0),(1,0),(2,0),(2,1)..(2,6),(1,6),(0,6), length 10;
// the diagonals (1,0)->(2,1) and (2,5)->(1,6) cut a corner of the fixed wall and are legal in no
// hypothesis, so the fused search never considers them.
// On the direct route, p = (0,3), n = (0,4): legal in H0 (g0 = 4); in H1 n is blocked, so the
// replacement rule looks at n's neighbours at Chebyshev distance 2 from p: (-1,5) outside,
// (1,5) blocked (wall), (0,5) free -> r = (0,5), D(p, r) = 2, cand1 = gamma * (3 + 2) = 5 gamma.
// Then (0,5): (5, 5 gamma + 1), goal (0,6): (6, 5 gamma + 2), so
//   E_direct = 0.2 * 6 + 0.8 * (5 gamma + 2) = 2.8 + 4 gamma;  E_round = 10 (free in both).
// gamma = 1: E_direct = 6.8 < 10. Every cell of the round route has f >= 7.41 (at (1,0):
// E = 1, h = octile(1, 6) = 5 + sqrt 2), so the goal pops via the direct route first.
// gamma = 1.5: E_direct = 8.8 < 10, direct again, g1 = 9.5.
// gamma = 2: E_direct = 10.8 > 10. With a consistent h every round-route cell has f <= 10 while
// (0,4) has f = 8.8 + 2 = 10.8, so the goal pops via the round route with g = (10, 10).
class FusedGammaTest : public ::testing::Test {
 protected:
  MapSet maps_ =
      MakeMaps({{".......", ".#####.", "......."}, {"....#..", ".#####.", "......."}}, {0.2, 0.8});
  FusedAStar fused_;
  int start_ = Idx(maps_, 0, 0), goal_ = Idx(maps_, 0, 6);
};

TEST_F(FusedGammaTest, ReplacementLetsThePathCrossARandomObstacle) {
  auto r = fused_.Search(maps_, start_, goal_, SearchOptions{}, 1.0);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->planning_path, PathOf(maps_, RowRun(0, 0, 6)));
  ASSERT_EQ(r->g.size(), 2u);
  EXPECT_NEAR(r->g[0], 6.0, kTol);
  EXPECT_NEAR(r->g[1], 7.0, kTol);
  EXPECT_NEAR(r->expected_g, 6.8, kTol);
  EXPECT_GT(r->expansions, 0u);
}

TEST_F(FusedGammaTest, GammaScalesTheWholeSubstitutedValue) {
  auto r = fused_.Search(maps_, start_, goal_, SearchOptions{}, 1.5);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->planning_path, PathOf(maps_, RowRun(0, 0, 6)));
  EXPECT_NEAR(r->g[0], 6.0, kTol);
  EXPECT_NEAR(r->g[1], 9.5, kTol);  // 1.5 * (3 + 2) + 2
  EXPECT_NEAR(r->expected_g, 8.8, kTol);
}

TEST_F(FusedGammaTest, LargeGammaAvoidsTheRandomObstacle) {
  auto r = fused_.Search(maps_, start_, goal_, SearchOptions{}, 2.0);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  std::vector<Cell> round = {{0, 0}, {1, 0}};
  for (Cell c : RowRun(2, 0, 6)) round.push_back(c);
  round.push_back({1, 6});
  round.push_back({0, 6});
  EXPECT_EQ(r->planning_path, PathOf(maps_, round));
  EXPECT_NEAR(r->g[0], 10.0, kTol);
  EXPECT_NEAR(r->g[1], 10.0, kTol);
  EXPECT_NEAR(r->expected_g, 10.0, kTol);
}

// No replacement cell -> +inf. The same grid with H1 blocking (0,3) and (0,4): for p = (0,2),
// n = (0,3) the candidates are (-1,4) outside, (1,4) fixed and (0,4), blocked in H1 too, so
// cand1 = +inf and the move is dropped; (0,4) cannot be reached from (0,3) either. Even at
// gamma = 1 the search must take the round route: g = (10, 10).
TEST_F(FusedGammaTest, NoReplacementCellMakesTheMoveInfinite) {
  MapSet thick =
      MakeMaps({{".......", ".#####.", "......."}, {"...##..", ".#####.", "......."}}, {0.2, 0.8});
  auto r = fused_.Search(thick, start_, goal_, SearchOptions{}, 1.0);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->planning_path.size(), 11u);  // (0,0) (1,0) (2,0)..(2,6) (1,6) (0,6)
  EXPECT_EQ(r->planning_path[1], Idx(thick, 1, 0));
  EXPECT_NEAR(r->g[0], 10.0, kTol);
  EXPECT_NEAR(r->g[1], 10.0, kTol);
}

// Three hypotheses on a 1 x 6 corridor, w = (0.5, 0.3, 0.2); H1 blocks (0,2), H2 blocks (0,3).
// The path is forced along the row; per step (p -> n), the replacement cell is the next corridor
// cell r = n + 1 (the only neighbour of n at Chebyshev distance 2 from p), D(p, r) = 2:
//   (0,1): (1, 1, 1)
//   (0,2): H0 2; H1 blocked -> gamma (1 + 2); H2 2
//   (0,3): H0 3; H1 legal 3 gamma + 1; H2 blocked -> gamma (2 + 2)
//   (0,5): H0 5; H1 3 gamma + 3; H2 4 gamma + 2.
// gamma = 1: (5, 6, 6), E = 2.5 + 1.8 + 1.2 = 5.5. gamma = 1.2: (5, 6.6, 6.8), E = 5.84.
TEST(FusedAStarTest, ThreeHypothesesCorridorHandComputed) {
  MapSet maps = MakeMaps({{"......"}, {"..#..."}, {"...#.."}}, {0.5, 0.3, 0.2});
  FusedAStar fused;
  auto r = fused.Search(maps, 0, 5, SearchOptions{}, 1.0);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->planning_path, (Path{0, 1, 2, 3, 4, 5}));
  ASSERT_EQ(r->g.size(), 3u);
  EXPECT_NEAR(r->g[0], 5.0, kTol);
  EXPECT_NEAR(r->g[1], 6.0, kTol);
  EXPECT_NEAR(r->g[2], 6.0, kTol);
  EXPECT_NEAR(r->expected_g, 5.5, kTol);

  auto r12 = fused.Search(maps, 0, 5, SearchOptions{}, 1.2);
  ASSERT_TRUE(r12.ok()) << r12.status().ToString();
  EXPECT_NEAR(r12->g[0], 5.0, kTol);
  EXPECT_NEAR(r12->g[1], 6.6, kTol);
  EXPECT_NEAR(r12->g[2], 6.8, kTol);
  EXPECT_NEAR(r12->expected_g, 0.5 * 5 + 0.3 * 6.6 + 0.2 * 6.8, kTol);
}

// Four hypotheses share one replacement walk, each getting its own cell. Grid (# fixed):
//   row 0:  # # . #
//   row 1:  . . . .
//   row 2:  # # . #
// H0 free as drawn; H1 also blocks (1,1); H2 blocks (1,1), (1,2); H3 blocks (1,1), (1,2), (0,2).
// w = (0.4, 0.3, 0.2, 0.1); start (1,0), goal (1,3). Fused::Search does not run the algorithms.md
// §2 request checks (ValidateRequest does), so H2 and H3 need not have a path for the rule to
// apply. Expand (1,0): only E (1,1) is not a fixed obstacle. H0 legal: 1. For H1-H3 the candidate
// cells r (neighbours of (1,1) at Chebyshev distance 2 from (1,0)) in (h, index) order are (1,2)
// h=1, (0,2) h=sqrt2 index 2, (2,2) h=sqrt2 index 10:
//   (1,2) is free in H1 only -> H1: 1 * (0 + D(0,2)) = 2;
//   (0,2) is free in H2 (not H3) -> H2: D(-1,2) = 1 + sqrt2;  (2,2) -> H3: 1 + sqrt2.
// Expand (1,1): E (1,2) legal in H0, H1 (2, 3); H2, H3 blocked: r = (1,3) (the only candidate
// not fixed), D = 2 -> 3 + sqrt2 each. Diagonals from (1,1) cut fixed corners: skipped.
// Expand (1,2): N (0,2) needs a replacement in H3 but all its candidates are outside the grid
// (+inf), so it is not reached; E (1,3) legal everywhere: g = (3, 4, 4 + sqrt2, 4 + sqrt2),
// f = E = 1.2 + 1.2 + 0.3 (4 + sqrt2) = 4.0243 < f(2,2) = 5.44, so the goal pops next.
//
// This and the next test: the fused search (1,0) -> (1,3) on these four hypotheses under `o`
// goes straight along row 1 and ends with these g and E_g.
void ExpectReplacementWalk(const SearchOptions& o, const std::vector<double>& g,
                           double expected_g) {
  MapSet maps = MakeMaps({{"##.#", "....", "##.#"},
                          {"##.#", ".#..", "##.#"},
                          {"##.#", ".##.", "##.#"},
                          {"####", ".##.", "##.#"}},
                         {0.4, 0.3, 0.2, 0.1});
  FusedAStar fused;
  auto r = fused.Search(maps, Idx(maps, 1, 0), Idx(maps, 1, 3), o, 1.0);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->planning_path, PathOf(maps, RowRun(1, 0, 3)));
  ASSERT_EQ(r->g.size(), g.size());
  for (std::size_t i = 0; i < g.size(); ++i) EXPECT_NEAR(r->g[i], g[i], kTol) << "hypothesis " << i;
  EXPECT_NEAR(r->expected_g, expected_g, kTol);
}

TEST(FusedAStarTest, OneReplacementWalkServesEveryHypothesis) {
  ExpectReplacementWalk(SearchOptions{}, {3.0, 4.0, 4.0 + kSqrt2, 4.0 + kSqrt2},
                        1.2 + 1.2 + 0.3 * (4.0 + kSqrt2));
}

// The same grid, 4-connected: D is Manhattan, the neighbour order is unchanged (h Manhattan:
// (1,2) 1, (0,2) 2, (2,2) 2), and the candidate cells are still n's 8 neighbours.
//   (1,1): (1, 2, 3, 3);  (1,2): (2, 3, 5, 5);  goal: (3, 4, 6, 6), E = 1.2 + 1.2 + 1.8 = 4.2.
TEST(FusedAStarTest, FourConnectedReplacementUsesManhattanDistance) {
  SearchOptions four;
  four.connectivity = Connectivity::kFour;
  ExpectReplacementWalk(four, {3.0, 4.0, 6.0, 6.0}, 4.2);
}

// ------------------------------------------------------------------------------- corner rule

// 2 x 2, w = (0.5, 0.5), start (1,0), goal (0,1); H1 blocks (0,0).
// Expand (1,0): N (0,0) is blocked in H1 and its neighbours (0,1), (1,1) are in p's
// neighbourhood -> no replacement, +inf, not reached. E (1,1): (1, 1), f = 1 + 1 = 2.
// NE (0,1): n free in both; in H1 exactly one side cell ((1,1)) is free -> corner-only conflict,
// cand1 = gamma (0 + 1 + 1) = 2 gamma; H0 legal sqrt2. gamma = 1: E = 0.5 sqrt2 + 1 = 1.707 < 2,
// so the goal pops first: path (1,0),(0,1), g = (sqrt2, 2).
// gamma = 1.5: E = 0.707 + 1.5 = 2.207 > f(1,1) = 2; expanding (1,1) gives the goal
// E = 2 < 2.207 - 1e-9, so the path goes round: (1,0),(1,1),(0,1), g = (2, 2).
TEST(FusedAStarTest, CornerOnlyConflictCostsTheTwoStepWayRound) {
  MapSet maps = MakeMaps({{"..", ".."}, {"#.", ".."}}, {0.5, 0.5});
  FusedAStar fused;
  const int start = Idx(maps, 1, 0), goal = Idx(maps, 0, 1);
  auto r = fused.Search(maps, start, goal, SearchOptions{}, 1.0);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->planning_path, (Path{start, goal}));
  EXPECT_NEAR(r->g[0], kSqrt2, kTol);
  EXPECT_NEAR(r->g[1], 2.0, kTol);
  EXPECT_NEAR(r->expected_g, 0.5 * kSqrt2 + 1.0, kTol);

  auto r15 = fused.Search(maps, start, goal, SearchOptions{}, 1.5);
  ASSERT_TRUE(r15.ok()) << r15.status().ToString();
  EXPECT_EQ(r15->planning_path, (Path{start, Idx(maps, 1, 1), goal}));
  EXPECT_NEAR(r15->g[0], 2.0, kTol);
  EXPECT_NEAR(r15->g[1], 2.0, kTol);
}

// With corner cutting allowed a diagonal is legal wherever its target is free: g = (sqrt2, sqrt2).
TEST(FusedAStarTest, CornerCuttingAllowedMakesTheDiagonalLegal) {
  MapSet maps = MakeMaps({{"..", ".."}, {"#.", ".."}}, {0.5, 0.5});
  SearchOptions cut;
  cut.allow_corner_cutting = true;
  FusedAStar fused;
  const int start = Idx(maps, 1, 0), goal = Idx(maps, 0, 1);
  auto r = fused.Search(maps, start, goal, cut, 1.5);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->planning_path, (Path{start, goal}));
  EXPECT_NEAR(r->g[0], kSqrt2, kTol);
  EXPECT_NEAR(r->g[1], kSqrt2, kTol);
}

// A diagonal that cuts a corner in every hypothesis (here a fixed obstacle) is legal in none and
// is not considered at all, even as a corner-only conflict: the path goes round, g = (2, 2).
TEST(FusedAStarTest, MoveIllegalInEveryHypothesisIsNotConsidered) {
  MapSet maps = MakeMaps({{"#.", ".."}, {"#.", ".."}}, {0.5, 0.5});
  FusedAStar fused;
  const int start = Idx(maps, 1, 0), goal = Idx(maps, 0, 1);
  auto r = fused.Search(maps, start, goal, SearchOptions{}, 1.0);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->planning_path, (Path{start, Idx(maps, 1, 1), goal}));
  EXPECT_NEAR(r->expected_g, 2.0, kTol);
}

// ------------------------------------------------------------------------------ no fused path

// algorithms.md §4.5. Two corridors between the left and right columns:
//   row 0: . . . . . .   H1 blocks (0,2), (0,3)
//   row 1: . # # # # .
//   row 2: . # # # # .
//   row 3: . . . . . .   H0 blocks (3,2), (3,3)
// H0 has the way over row 0, H1 the way over row 3. In the fused search the step (0,1) -> (0,2)
// needs a replacement in H1, but the only candidate (0,3) (the others are outside or fixed) is
// blocked there too: +inf. Row 3 is the mirror image for H0. Nothing else leads right, so the open
// list empties: kNotFound, with a message that says so.
TEST(FusedAStarTest, TwoCellThickRandomObstacleMeansNoFusedPath) {
  MapSet maps =
      MakeMaps({{"......", ".####.", ".####.", "..##.."}, {"..##..", ".####.", ".####.", "......"}},
               {0.5, 0.5});
  const int start = Idx(maps, 1, 0), goal = Idx(maps, 1, 5);
  AStar astar;
  for (int i = 0; i < 2; ++i)
    ASSERT_TRUE(astar.Search(maps.grid(i), start, goal, SearchOptions{}).ok())
        << "hypothesis " << i;
  FusedAStar fused;
  auto r = fused.Search(maps, start, goal, SearchOptions{}, 1.0);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
  EXPECT_NE(r.status().message().find("no fused planning path"), std::string::npos)
      << r.status().message();
  EXPECT_NE(r.status().message().find("(row 1, col 0)"), std::string::npos) << r.status().message();

  // One cell thick in H1 is passable through the replacement (control case).
  MapSet thin =
      MakeMaps({{"......", ".####.", ".####.", "..##.."}, {"..#...", ".####.", ".####.", "......"}},
               {0.5, 0.5});
  EXPECT_TRUE(fused.Search(thin, start, goal, SearchOptions{}, 1.0).ok());
}

// ------------------------------------------------------------------------------- bad input

TEST(FusedAStarTest, RejectsBadGammaAndCells) {
  MapSet maps = MakeMaps({{"...."}}, {1.0});
  FusedAStar fused;
  for (double gamma : {0.5, 0.999, std::nan(""), HUGE_VAL, -1.0}) {
    auto r = fused.Search(maps, 0, 3, SearchOptions{}, gamma);
    ASSERT_FALSE(r.ok()) << gamma;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(r.status().message().find("gamma"), std::string::npos);
  }
  auto bad_start = fused.Search(maps, -1, 3, SearchOptions{}, 1.0);
  EXPECT_EQ(bad_start.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad_start.status().message().find("start"), std::string::npos);
  auto bad_goal = fused.Search(maps, 0, 4, SearchOptions{}, 1.0);
  EXPECT_EQ(bad_goal.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad_goal.status().message().find("goal"), std::string::npos);
  // The workspace still works after the rejections.
  auto ok = fused.Search(maps, 0, 3, SearchOptions{}, 1.0);
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(ok->planning_path, (Path{0, 1, 2, 3}));
}

TEST(FusedAStarTest, StopCheckStatusIsReturned) {
  MapSet maps = MakeMaps({{"...."}}, {1.0});
  FusedAStar fused;
  auto r = fused.Search(maps, 0, 3, SearchOptions{}, 1.0,
                        [] { return Status::Cancelled("caller went away"); });
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kCancelled);
}

TEST(FusedAStarTest, EmptyStopCheckNeverStops) {
  MapSet maps = MakeMaps({{"....", ".#..", "...."}, {"....", "..#.", "...."}}, {0.5, 0.5});
  FusedAStar fused;
  auto with_never = fused.Search(maps, 0, 11, SearchOptions{}, 1.0, NeverStop());
  ASSERT_TRUE(with_never.ok()) << with_never.status().ToString();
  auto with_empty = fused.Search(maps, 0, 11, SearchOptions{}, 1.0, StopCheck{});
  ASSERT_TRUE(with_empty.ok()) << with_empty.status().ToString();
  EXPECT_EQ(with_empty->planning_path, with_never->planning_path);
  EXPECT_EQ(with_empty->expected_g, with_never->expected_g);
}

// ------------------------------------------------------------------- properties, random grids

struct RandomCase {
  MapSet maps;
  int start = 0, goal = 0;
};

// Fixed obstacles plus per-hypothesis random cells and rectangles (algorithms.md §8 style objects),
// with start and goal free in every hypothesis. Weights are random and normalised.
RandomCase MakeRandomCase(std::mt19937& rng, int n_hyp, bool identical) {
  std::uniform_int_distribution<int> size(6, 28);
  const int rows = size(rng), cols = size(rng);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Grid fixed(rows, cols);
  const double fixed_density = 0.1 + 0.2 * u(rng);
  for (int i = 0; i < rows * cols; ++i) fixed.SetBlocked(i, u(rng) < fixed_density);
  MapSetInput in;
  in.rows = rows;
  in.cols = cols;
  in.normalise_weights = true;
  for (int k = 0; k < n_hyp; ++k) {
    Hypothesis h;
    h.weight = 0.1 + u(rng);
    h.grid = fixed;
    if (!identical) {
      for (int i = 0; i < rows * cols; ++i)
        if (u(rng) < 0.08) h.grid.SetBlocked(i, true);
      const int rects = int(u(rng) * 3);
      for (int q = 0; q < rects; ++q) {
        const int r0 = int(u(rng) * rows), c0 = int(u(rng) * cols);
        const int hr = 1 + int(u(rng) * 3), hc = 1 + int(u(rng) * 3);
        for (int r = r0; r < std::min(rows, r0 + hr); ++r)
          for (int c = c0; c < std::min(cols, c0 + hc); ++c) h.grid.SetBlocked(r, c, true);
      }
    }
    in.hypotheses.push_back(std::move(h));
  }
  std::uniform_int_distribution<int> cell(0, rows * cols - 1);
  int start = cell(rng), goal = cell(rng);
  while (goal == start) goal = cell(rng);
  for (auto& h : in.hypotheses) {
    h.grid.SetBlocked(start, false);
    h.grid.SetBlocked(goal, false);
  }
  return {testing::Valid(MapSet::Create(std::move(in))), start, goal};
}

// With one hypothesis the fused search is traditional A*: same tie rule, same neighbour order,
// E_g = g. So it must find the same path (hence the optimal length) or also report no path.
TEST(FusedAStarPropertyTest, OneHypothesisEqualsAStar) {
  std::mt19937 rng(20240601);
  FusedAStar fused;
  AStar astar;
  int found = 0, same_path = 0;
  for (int t = 0; t < 300; ++t) {
    RandomCase rc = MakeRandomCase(rng, 1, false);
    for (SearchOptions o : {SearchOptions{}, SearchOptions{Connectivity::kFour, false, {}},
                            SearchOptions{Connectivity::kEight, true, {}}}) {
      auto a = astar.Search(rc.maps.grid(0), rc.start, rc.goal, o);
      auto f = fused.Search(rc.maps, rc.start, rc.goal, o, 1.0);
      ASSERT_EQ(a.ok(), f.ok()) << "case " << t << ": " << a.status().ToString() << " / "
                                << f.status().ToString();
      if (!a.ok()) {
        EXPECT_EQ(f.status().code(), StatusCode::kNotFound);
        continue;
      }
      ++found;
      EXPECT_NEAR(f->expected_g, a->length, 1e-9) << "case " << t;
      // A* breaks ties between equal-length paths exactly (algorithms.md §3: step counts), the
      // fused search on its floating-point E_g (algorithms.md §4: a weighted sum in the documented
      // order), so among several optimal paths the two may pick different ones (docs/decisions.md,
      // "Fused search"). The fused path must be a legal path of exactly the optimal length.
      EXPECT_NEAR(PathLengthCells(f->planning_path, rc.maps.cols()), a->length, 1e-9)
          << "case " << t;
      EXPECT_TRUE(PathLegal(rc.maps.grid(0), f->planning_path, o)) << "case " << t;
      EXPECT_EQ(f->planning_path.front(), a->path.front());
      EXPECT_EQ(f->planning_path.back(), a->path.back());
      if (f->planning_path == a->path) ++same_path;
    }
  }
  EXPECT_GT(found, 300);  // most cases have a path, so the comparison is not vacuous
  // Rounding decides only true ties: most searches still return A*'s very path.
  EXPECT_GT(same_path, found * 3 / 4) << same_path << " of " << found;
}

// N identical hypotheses: every move is legal in all or none, so E_g is the common g and the
// planning path has the optimal length of that grid.
TEST(FusedAStarPropertyTest, IdenticalHypothesesGiveAnOptimalPath) {
  std::mt19937 rng(777);
  FusedAStar fused;
  AStar astar;
  int found = 0;
  for (int t = 0; t < 200; ++t) {
    const int n = 2 + t % 7;
    RandomCase rc = MakeRandomCase(rng, n, true);
    auto a = astar.Search(rc.maps.grid(0), rc.start, rc.goal, SearchOptions{});
    auto f = fused.Search(rc.maps, rc.start, rc.goal, SearchOptions{}, 1.3);  // gamma unused
    ASSERT_EQ(a.ok(), f.ok()) << "case " << t;
    if (!a.ok()) continue;
    ++found;
    EXPECT_NEAR(PathLengthCells(f->planning_path, rc.maps.cols()), a->length, 1e-9) << t;
    for (int i = 0; i < n; ++i) EXPECT_NEAR(f->g[i], a->length, 1e-9) << t;
    EXPECT_TRUE(PathLegal(rc.maps.grid(0), f->planning_path, SearchOptions{})) << t;
  }
  EXPECT_GT(found, 100);
}

// On random map sets the planning path starts at start, ends at goal, is a chain of moves each
// legal in at least one hypothesis, and never enters a fixed obstacle; E_g(goal) = sum w_i g_i.
// The same input twice (also on a fresh workspace) gives the same result (determinism).
TEST(FusedAStarPropertyTest, PlanningPathIsAChainAvoidingFixedObstacles) {
  std::mt19937 rng(4242);
  FusedAStar fused;
  int found = 0;
  for (int t = 0; t < 400; ++t) {
    const int n = 1 + t % 6;
    RandomCase rc = MakeRandomCase(rng, n, false);
    SearchOptions o;
    if (t % 5 == 3) o.connectivity = Connectivity::kFour;
    if (t % 7 == 2) o.allow_corner_cutting = true;
    const double gamma = 1.0 + 0.2 * (t % 3);
    auto f = fused.Search(rc.maps, rc.start, rc.goal, o, gamma);
    if (!f.ok()) {
      EXPECT_EQ(f.status().code(), StatusCode::kNotFound) << f.status().ToString();
      continue;
    }
    ++found;
    const Path& p = f->planning_path;
    ASSERT_FALSE(p.empty());
    EXPECT_EQ(p.front(), rc.start);
    EXPECT_EQ(p.back(), rc.goal);
    const int cols = rc.maps.cols();
    for (std::size_t j = 0; j < p.size(); ++j) {
      EXPECT_FALSE(rc.maps.fixed().Blocked(p[j])) << "case " << t << " cell " << j;
      if (j == 0) continue;
      const int dr = p[j] / cols - p[j - 1] / cols, dc = p[j] % cols - p[j - 1] % cols;
      ASSERT_TRUE(std::abs(dr) <= 1 && std::abs(dc) <= 1 && (dr != 0 || dc != 0)) << t;
      if (o.connectivity == Connectivity::kFour) {
        EXPECT_TRUE(dr == 0 || dc == 0) << t;
      }
      bool legal_somewhere = false;
      for (int i = 0; i < n; ++i)
        legal_somewhere |= rc.maps.grid(i).MoveLegal(p[j - 1] / cols, p[j - 1] % cols, dr, dc,
                                                     o.allow_corner_cutting);
      EXPECT_TRUE(legal_somewhere) << "case " << t << " step " << j;
    }
    double e = 0;
    for (int i = 0; i < n; ++i) e += rc.maps.weight(i) * f->g[i];
    EXPECT_NEAR(f->expected_g, e, 1e-9 * (1 + e));

    auto again = fused.Search(rc.maps, rc.start, rc.goal, o, gamma);
    ASSERT_TRUE(again.ok());
    EXPECT_EQ(again->planning_path, p);
    EXPECT_EQ(again->g, f->g);
    FusedAStar fresh;
    auto other = fresh.Search(rc.maps, rc.start, rc.goal, o, gamma);
    ASSERT_TRUE(other.ok());
    EXPECT_EQ(other->planning_path, p);
    EXPECT_EQ(other->expansions, f->expansions);
  }
  EXPECT_GT(found, 150);
}

// ------------------------------------------------------------------------ the weight cut

// H1 walls the straight route off with a random obstacle three cells thick, which the replacement
// rule cannot cross (every candidate cost inside it is +inf). With the paper's rule (no cut) H1
// vetoes the straight route whatever its weight, so fused goes round the wall's end (29.5); with
// the cut, a hypothesis below min_relative_weight x the heaviest takes no part and fused runs
// straight (22), while one above the cut still vetoes.
TEST(FusedWeightCut, ALightHypothesisNoLongerVetoesAMove) {
  std::vector<std::string> open(21, std::string(23, '.'));
  std::vector<std::string> walled = open;
  for (int r = 1; r <= 19; ++r) walled[r][10] = walled[r][11] = walled[r][12] = '#';
  const SearchOptions o;
  FusedAStar fused;
  const MapSet light = MakeMaps({open, walled}, {1.0 - 1e-9, 1e-9});
  const int start = Idx(light, 10, 0), goal = Idx(light, 10, 22);
  Result<FusedResult> paper = fused.Search(light, start, goal, o, 1.0);
  ASSERT_TRUE(paper.ok()) << paper.status().ToString();
  EXPECT_GT(PathLengthCells(paper->planning_path, light.cols()), 29.0);
  Result<FusedResult> cut = fused.Search(light, start, goal, o, 1.0, NeverStop(), 1e-3);
  ASSERT_TRUE(cut.ok()) << cut.status().ToString();
  EXPECT_EQ(cut->planning_path, PathOf(light, RowRun(10, 0, 22)));
  EXPECT_NEAR(cut->expected_g, 22.0, kTol);  // H0's weight renormalised to 1
  EXPECT_NEAR(cut->g[0], 22.0, kTol);
  EXPECT_TRUE(std::isnan(cut->g[1]));
  // Above the cut the paper's rule stands: the wall vetoes the straight route again.
  const MapSet heavy = MakeMaps({open, walled}, {0.99, 0.01});
  Result<FusedResult> kept = fused.Search(heavy, start, goal, o, 1.0, NeverStop(), 1e-3);
  ASSERT_TRUE(kept.ok());
  EXPECT_GT(PathLengthCells(kept->planning_path, heavy.cols()), 29.0);
  EXPECT_TRUE(std::isfinite(kept->g[1]));
  // A cut of 0 is the paper's search, bit for bit.
  Result<FusedResult> zero = fused.Search(light, start, goal, o, 1.0, NeverStop(), 0.0);
  ASSERT_TRUE(zero.ok());
  EXPECT_EQ(zero->planning_path, paper->planning_path);
  EXPECT_EQ(zero->g, paper->g);
  EXPECT_EQ(fused.Search(light, start, goal, o, 1.0, NeverStop(), 1.5).status().code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace rescueplan
