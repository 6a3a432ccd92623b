// Hand-built cases for traditional A* (algorithms.md §3) and the distance field: exact lengths and
// paths worked out by hand in the comments, the corner rule, 4-connectivity, the Euclidean
// heuristic, blocked starts, no-path and stop-check behaviour, determinism and workspace reuse.
#include "rescueplan/core/astar.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "rescueplan/core/grid.h"
#include "core_builders.h"

namespace rescueplan {
namespace {

constexpr double kTightTol = 1e-12;

using testing::TextGrid;

SearchOptions Opts(Connectivity c = Connectivity::kEight, bool cut = false,
                   Heuristic h = Heuristic::kMoveModel) {
  SearchOptions o;
  o.connectivity = c;
  o.allow_corner_cutting = cut;
  o.heuristic = h;
  return o;
}

Path Cells(const Grid& g, const std::vector<Cell>& cells) {
  Path p;
  for (const Cell& c : cells) p.push_back(g.Index(c));
  return p;
}

// Open 3x3, (0,0) -> (2,2): two diagonal steps through (1,1), 2*sqrt(2); every other path is
// longer, so the path is unique.
TEST(AStarTest, OpenGridDiagonal) {
  const Grid g = TextGrid({"...", "...", "..."});
  AStar astar;
  auto r = astar.Search(g, g.Index(0, 0), g.Index(2, 2), Opts());
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_NEAR(r->length, 2 * kSqrt2, kTightTol);
  EXPECT_EQ(r->path, Cells(g, {{0, 0}, {1, 1}, {2, 2}}));
  EXPECT_GE(r->expansions, 3u);
}

// . #      (0,0) -> (1,1): the diagonal's side cell (0,1) is blocked, so without corner cutting
// . .      the path is (0,0),(1,0),(1,1), length 2; with corner cutting the diagonal, sqrt(2).
TEST(AStarTest, BlockedCornerForbidsDiagonal) {
  const Grid g = TextGrid({".#", ".."});
  AStar astar;
  auto r = astar.Search(g, g.Index(0, 0), g.Index(1, 1), Opts());
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->length, 2.0, kTightTol);
  EXPECT_EQ(r->path, Cells(g, {{0, 0}, {1, 0}, {1, 1}}));

  auto cut = astar.Search(g, g.Index(0, 0), g.Index(1, 1), Opts(Connectivity::kEight, true));
  ASSERT_TRUE(cut.ok());
  EXPECT_NEAR(cut->length, kSqrt2, kTightTol);
  EXPECT_EQ(cut->path, Cells(g, {{0, 0}, {1, 1}}));
}

// . . . . .    (0,0) -> (2,0). Row 1 is a wall with a gap at (1,3). Without corner cutting the
// # # # . #    gap can only be entered from (0,3) and left to (2,3) (every diagonal into or out of
// . . . . .    it has a blocked side cell), so the path is 3 + 1 + 1 + 3 = 8.
// With corner cutting: (0,0),(0,1),(0,2) then diagonals (1,3),(2,2), then (2,1),(2,0):
// 2 + 2*sqrt(2) + 2 = 4 + 2*sqrt(2).
TEST(AStarTest, WallWithGap) {
  const Grid g = TextGrid({".....", "###.#", "....."});
  AStar astar;
  auto r = astar.Search(g, g.Index(0, 0), g.Index(2, 0), Opts());
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->length, 8.0, kTightTol);
  EXPECT_EQ(r->path,
            Cells(g, {{0, 0}, {0, 1}, {0, 2}, {0, 3}, {1, 3}, {2, 3}, {2, 2}, {2, 1}, {2, 0}}));
  auto cut = astar.Search(g, g.Index(0, 0), g.Index(2, 0), Opts(Connectivity::kEight, true));
  ASSERT_TRUE(cut.ok());
  EXPECT_NEAR(cut->length, 4 + 2 * kSqrt2, kTightTol);
  EXPECT_EQ(cut->path, Cells(g, {{0, 0}, {0, 1}, {0, 2}, {1, 3}, {2, 2}, {2, 1}, {2, 0}}));
  // 4-connected: same as the 8-connected route without corner cutting (it uses no diagonal).
  auto four = astar.Search(g, g.Index(0, 0), g.Index(2, 0), Opts(Connectivity::kFour));
  ASSERT_TRUE(four.ok());
  EXPECT_NEAR(four->length, 8.0, kTightTol);
}

// . . .    (0,0) -> (2,2) around a blocked centre. 8-connected without corner cutting every
// . # .    diagonal touches the centre as a side cell, except none that help: the path goes
// . . .    round the edge, 4 straight steps. With corner cutting: (0,0),(1,0) then the diagonal
// (2,1) (its side cell (1,1) is blocked but cutting is allowed), then (2,2): 2 + sqrt(2).
// 4-connected: Manhattan 4.
TEST(AStarTest, BlockedCentre) {
  const Grid g = TextGrid({"...", ".#.", "..."});
  AStar astar;
  auto r = astar.Search(g, g.Index(0, 0), g.Index(2, 2), Opts());
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->length, 4.0, kTightTol);
  EXPECT_TRUE(PathLegal(g, r->path, Opts()));
  auto cut = astar.Search(g, g.Index(0, 0), g.Index(2, 2), Opts(Connectivity::kEight, true));
  ASSERT_TRUE(cut.ok());
  EXPECT_NEAR(cut->length, 2 + kSqrt2, kTightTol);
  auto four = astar.Search(g, g.Index(0, 0), g.Index(2, 2), Opts(Connectivity::kFour));
  ASSERT_TRUE(four.ok());
  EXPECT_NEAR(four->length, 4.0, kTightTol);
  EXPECT_EQ(four->path.size(), 5u);
}

// Open 3x4, 4-connected, (0,0) -> (2,3): Manhattan distance 2 + 3 = 5, every step straight.
TEST(AStarTest, FourConnectedOpen) {
  const Grid g = TextGrid({"....", "....", "...."});
  AStar astar;
  auto r = astar.Search(g, g.Index(0, 0), g.Index(2, 3), Opts(Connectivity::kFour));
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->length, 5.0, kTightTol);
  ASSERT_EQ(r->path.size(), 6u);
  EXPECT_TRUE(PathLegal(g, r->path, Opts(Connectivity::kFour)));
}

// The tie rule, expansion by expansion. 2x3 open, (0,0) -> (1,2); two shortest paths of
// 1 + sqrt(2): via (0,1) or via (1,1).
// Expand (0,0): E (0,1) g=1 h=octile(1,1)=sqrt2 f=1+sqrt2; S (1,0) g=1 h=2 f=3;
//   SE (1,1) g=sqrt2 h=1 f=sqrt2+1 (the same double as 1+sqrt2).
// Pop: (0,1) and (1,1) tie on f; the smaller h, (1,1), goes first. Its E neighbour is the goal
// with g=sqrt2+1, h=0: same f, smaller h than (0,1), so the goal pops next.
// Path: (0,0),(1,1),(1,2).
TEST(AStarTest, TieRulePrefersSmallerH) {
  const Grid g = TextGrid({"...", "..."});
  AStar astar;
  auto r = astar.Search(g, g.Index(0, 0), g.Index(1, 2), Opts());
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->path, Cells(g, {{0, 0}, {1, 1}, {1, 2}}));
  EXPECT_EQ(r->expansions, 3u);  // (0,0), (1,1), goal
}

// Ties that rounding used to decide. 3x4 open, (0,0) -> (2,3), h = octile to the goal.
// Expand (0,0): E (0,1) g=1 h=2sqrt2; S (1,0) g=1 h=2+sqrt2; SE (1,1) g=sqrt2 h=1+sqrt2. (0,1)
//   and (1,1) both have f = 1+2sqrt2; (1,1) has the smaller h and pops.
// Expand (1,1): E (1,2) g=1+sqrt2 h=sqrt2, SE (2,2) g=2sqrt2 h=1, both f = 1+2sqrt2 (and
//   (0,1) still waits with f = 1+2sqrt2, h = 2sqrt2). Exactly, the smallest h is (2,2)'s 1, so
//   (2,2) pops and reaches the goal (g = 1+2sqrt2, h = 0), which pops next.
// Path (0,0),(1,1),(2,2),(2,3). Summed in doubles, (1+sqrt2)+sqrt2 and (sqrt2+sqrt2)+1 differ
// in the last bit, and a search comparing those sums popped (1,2) first and returned
// (0,0),(1,1),(1,2),(2,3): the same length, picked by rounding instead of the tie rule.
TEST(AStarTest, TieRuleDecidesTiesThatRoundingUsedTo) {
  const Grid g = TextGrid({"....", "....", "...."});
  AStar astar;
  auto r = astar.Search(g, g.Index(0, 0), g.Index(2, 3), Opts());
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->path, Cells(g, {{0, 0}, {1, 1}, {2, 2}, {2, 3}}));
  EXPECT_EQ(r->expansions, 4u);  // (0,0), (1,1), (2,2), goal
  EXPECT_EQ(r->length, PathLengthCells(r->path, g.cols()));
  EXPECT_NEAR(r->length, 1 + 2 * kSqrt2, kTightTol);
}

// The distance field holds exact step counts and rounds each once, a + b * kSqrt2: on an open
// 3x4 grid to (0,0), (2,3) is 1 straight + 2 diagonal steps whichever order they are summed in,
// and the field's value is exactly 1.0 + 2.0 * kSqrt2.
TEST(DistanceFieldTest, ValuesAreTheExactCountsRoundedOnce) {
  const Grid g = TextGrid({"....", "....", "...."});
  auto d = DistanceField(g, 0, Opts());
  ASSERT_TRUE(d.ok());
  EXPECT_EQ((*d)[g.Index(2, 3)], 1.0 + 2.0 * kSqrt2);
  EXPECT_EQ((*d)[g.Index(2, 2)], 2.0 * kSqrt2);
  EXPECT_EQ((*d)[g.Index(1, 3)], 2.0 + 1.0 * kSqrt2);
}

// 4-connected, 2x2 open, (0,0) -> (1,1): two paths of 2. Expand (0,0): E (0,1) g=1 h=1 f=2 and
// S (1,0) g=1 h=1 f=2: full tie on f and h, so the lower row-major index (0,1)=1 pops first and
// reaches the goal (f=2, h=0), which pops before (1,0). Path (0,0),(0,1),(1,1).
TEST(AStarTest, TieRuleLowerIndexLast) {
  const Grid g = TextGrid({"..", ".."});
  AStar astar;
  auto r = astar.Search(g, g.Index(0, 0), g.Index(1, 1), Opts(Connectivity::kFour));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->path, Cells(g, {{0, 0}, {0, 1}, {1, 1}}));
}

// The Euclidean heuristic is admissible too, so lengths stay optimal on the cases above.
TEST(AStarTest, EuclideanHeuristicStillOptimal) {
  AStar astar;
  const Grid wall = TextGrid({".....", "###.#", "....."});
  auto a = astar.Search(wall, wall.Index(0, 0), wall.Index(2, 0),
                        Opts(Connectivity::kEight, false, Heuristic::kEuclidean));
  ASSERT_TRUE(a.ok());
  EXPECT_NEAR(a->length, 8.0, kTightTol);
  auto b = astar.Search(wall, wall.Index(0, 0), wall.Index(2, 0),
                        Opts(Connectivity::kEight, true, Heuristic::kEuclidean));
  ASSERT_TRUE(b.ok());
  EXPECT_NEAR(b->length, 4 + 2 * kSqrt2, kTightTol);
  const Grid centre = TextGrid({"...", ".#.", "..."});
  auto c = astar.Search(centre, 0, 8, Opts(Connectivity::kFour, false, Heuristic::kEuclidean));
  ASSERT_TRUE(c.ok());
  EXPECT_NEAR(c->length, 4.0, kTightTol);
}

// # . .   The start may be blocked (the repair starts where the robot stands): only moves INTO
// . . .   cells are checked. (0,0) -> (0,2): 2. (0,0) -> (1,1): the diagonal's side cells (0,1)
//         and (1,0) are free, so sqrt(2).
TEST(AStarTest, BlockedStartIsAllowed) {
  const Grid g = TextGrid({"#..", "..."});
  AStar astar;
  auto r = astar.Search(g, g.Index(0, 0), g.Index(0, 2), Opts());
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_NEAR(r->length, 2.0, kTightTol);
  auto d = astar.Search(g, g.Index(0, 0), g.Index(1, 1), Opts());
  ASSERT_TRUE(d.ok());
  EXPECT_NEAR(d->length, kSqrt2, kTightTol);
  EXPECT_EQ(d->path, Cells(g, {{0, 0}, {1, 1}}));
}

TEST(AStarTest, StartEqualsGoalIsTheSingleCellPath) {
  const Grid g = TextGrid({"..", ".."});
  AStar astar;
  auto r = astar.Search(g, 3, 3, Opts());
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->path, Path{3});
  EXPECT_EQ(r->length, 0.0);
}

// . # .   (0,0) -> (0,2): column 1 is a full wall, no path. Diagonals through the wall would need
// . # .   a free side cell in it, and cutting corners does not help either (the targets in
//         column 1 are blocked).
TEST(AStarTest, NoPathIsNotFound) {
  const Grid g = TextGrid({".#.", ".#."});
  AStar astar;
  for (bool cut : {false, true}) {
    auto r = astar.Search(g, g.Index(0, 0), g.Index(0, 2), Opts(Connectivity::kEight, cut));
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
    EXPECT_NE(r.status().message().find("(row 0, col 2)"), std::string::npos)
        << r.status().message();
  }
  // A blocked goal is never reached.
  const Grid h = TextGrid({"..#"});
  auto r = astar.Search(h, 0, 2, Opts());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
  // Diagonal-only connection without corner cutting is no connection.
  const Grid diag = TextGrid({".#", "#."});
  auto d = astar.Search(diag, 0, 3, Opts());
  EXPECT_EQ(d.status().code(), StatusCode::kNotFound);
  auto dc = astar.Search(diag, 0, 3, Opts(Connectivity::kEight, true));
  ASSERT_TRUE(dc.ok());
  EXPECT_NEAR(dc->length, kSqrt2, kTightTol);
}

TEST(AStarTest, IndicesOutsideTheGridAreInvalid) {
  const Grid g = TextGrid({"..", ".."});
  AStar astar;
  EXPECT_EQ(astar.Search(g, -1, 3, Opts()).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(astar.Search(g, 0, 4, Opts()).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(DistanceField(g, 4, Opts()).status().code(), StatusCode::kInvalidArgument);
}

// A 120x120 open grid whose goal is walled in: the search must exhaust ~14,000 cells, i.e. pass
// 3 polls (one every kStopPollInterval = 4096 expansions) if it ran to the end.
Grid WalledGoalGrid() {
  std::vector<std::string> rows(120, std::string(120, '.'));
  rows[117][117] = rows[117][118] = rows[117][119] = '#';
  rows[118][117] = rows[119][117] = '#';
  return TextGrid(rows);
}

struct CountingStop {
  int calls = 0;
  StopCheck Check(Status fail_with, int fail_on_call) {
    return [this, fail_with, fail_on_call] {
      ++calls;
      return calls >= fail_on_call ? fail_with : Status::Ok();
    };
  }
};

TEST(AStarTest, StopCheckStopsTheSearch) {
  const Grid g = WalledGoalGrid();
  AStar astar;
  // Without a stop: exhausts and reports no path, having polled the check several times.
  {
    CountingStop counter;
    auto r = astar.Search(g, 0, g.Index(119, 119), Opts(), counter.Check(Status::Ok(), 1000));
    EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
    EXPECT_GE(counter.calls, 3);  // once before starting, then every 4096 expansions
  }
  for (StatusCode code : {StatusCode::kDeadlineExceeded, StatusCode::kCancelled}) {
    CountingStop counter;
    auto r =
        astar.Search(g, 0, g.Index(119, 119), Opts(), counter.Check(Status(code, "stop now"), 2));
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), code);
    EXPECT_EQ(r.status().message(), "stop now");
    EXPECT_EQ(counter.calls, 2);  // it stopped at the first poll that failed
  }
  // A check that fails at once stops before any work.
  CountingStop counter;
  auto r =
      astar.Search(g, 0, g.Index(119, 119), Opts(), counter.Check(Status::Cancelled("gone"), 1));
  EXPECT_EQ(r.status().code(), StatusCode::kCancelled);
  EXPECT_EQ(counter.calls, 1);
  // The workspace is still good afterwards.
  auto ok = astar.Search(g, 0, g.Index(0, 5), Opts());
  ASSERT_TRUE(ok.ok());
  EXPECT_NEAR(ok->length, 5.0, kTightTol);
}

TEST(AStarTest, StopCheckStopsTheDistanceField) {
  const Grid g = WalledGoalGrid();  // 14,391 free cells around the walled corner
  CountingStop counter;
  auto r = DistanceField(g, 0, Opts(), counter.Check(Status::DeadlineExceeded("late"), 2));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kDeadlineExceeded);
  EXPECT_EQ(counter.calls, 2);
}

TEST(AStarTest, SameQueryTwiceGivesTheSamePath) {
  std::vector<std::string> rows = {"..........", "..#.......", "..#..###..", "..#....#..",
                                   "......#...", ".####.#...", "..........", "...#..#...",
                                   "...#......", ".........."};
  const Grid g = TextGrid(rows);
  const Grid small = TextGrid({"...", "..."});
  AStar a, b;
  auto first = a.Search(g, g.Index(0, 0), g.Index(9, 9), Opts());
  ASSERT_TRUE(first.ok());
  // A search on another grid size in between resizes the workspace.
  ASSERT_TRUE(a.Search(small, 0, 5, Opts()).ok());
  auto second = a.Search(g, g.Index(0, 0), g.Index(9, 9), Opts());
  auto other = b.Search(g, g.Index(0, 0), g.Index(9, 9), Opts());
  ASSERT_TRUE(second.ok());
  ASSERT_TRUE(other.ok());
  EXPECT_EQ(first->path, second->path);
  EXPECT_EQ(first->path, other->path);
  EXPECT_EQ(first->length, second->length);
  EXPECT_EQ(first->expansions, second->expansions);
}

// Many searches on one workspace: generation stamps must not leak state between searches.
TEST(AStarTest, WorkspaceReuseAcrossManySearches) {
  const Grid g = TextGrid({".....", "###.#", "....."});
  AStar astar;
  for (int k = 0; k < 1000; ++k) {
    auto r = astar.Search(g, g.Index(0, 0), g.Index(2, 0), Opts());
    ASSERT_TRUE(r.ok());
    ASSERT_NEAR(r->length, 8.0, kTightTol);
    auto back = astar.Search(g, g.Index(2, 4), g.Index(0, 4), Opts());
    ASSERT_TRUE(back.ok());
    // (2,4) -> (2,3) -> (1,3) -> (0,3) -> (0,4): 4 (the diagonals touch blocked (1,4)).
    ASSERT_NEAR(back->length, 4.0, kTightTol);
  }
}

// Distances to (0,0) on the wall grid, by hand (no corner cutting):
//   row 0: 0 1 2 3 4;  (1,3): 4;  row 2: (2,3) 5, (2,2) 6, (2,1) 7, (2,0) 8, (2,4) 6.
TEST(DistanceFieldTest, HandComputed) {
  const Grid g = TextGrid({".....", "###.#", "....."});
  auto d = DistanceField(g, 0, Opts());
  ASSERT_TRUE(d.ok());
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> expected = {0, 1, 2, 3, 4, inf, inf, inf, 4, inf, 8, 7, 6, 5, 6};
  ASSERT_EQ(d->size(), expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k) {
    if (std::isinf(expected[k])) {
      EXPECT_TRUE(std::isinf((*d)[k])) << k;
    } else {
      EXPECT_NEAR((*d)[k], expected[k], kTightTol) << k;
    }
  }
  // A blocked goal: nothing can enter it, every distance is +inf.
  auto blocked = DistanceField(g, g.Index(1, 0), Opts());
  ASSERT_TRUE(blocked.ok());
  for (double v : *blocked) EXPECT_TRUE(std::isinf(v));
}

TEST(DistanceFieldTest, CornerCuttingAndFourConnected) {
  const Grid g = TextGrid({".#", ".."});
  // To (1,1): from (0,0) 2 without cutting (via (1,0)), sqrt(2) with it.
  auto plain = DistanceField(g, 3, Opts());
  auto cut = DistanceField(g, 3, Opts(Connectivity::kEight, true));
  auto four = DistanceField(g, 3, Opts(Connectivity::kFour));
  ASSERT_TRUE(plain.ok() && cut.ok() && four.ok());
  EXPECT_NEAR((*plain)[0], 2.0, kTightTol);
  EXPECT_NEAR((*cut)[0], kSqrt2, kTightTol);
  EXPECT_NEAR((*four)[0], 2.0, kTightTol);
  EXPECT_TRUE(std::isinf((*plain)[1]));  // blocked
}

}  // namespace
}  // namespace rescueplan
