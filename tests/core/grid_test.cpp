// Grid: text round trip and its errors, the move rule (Grid::MoveLegal), PathLengthCells and
// PathLegal on hand-made paths.
#include "rescueplan/core/grid.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace rescueplan {
namespace {

TEST(GridTest, TextRoundTrip) {
  const std::vector<std::string> rows = {"..#.", "#...", "...#"};
  Result<Grid> g = Grid::FromText(rows);
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  EXPECT_EQ(g->rows(), 3);
  EXPECT_EQ(g->cols(), 4);
  EXPECT_TRUE(g->Blocked(0, 2));
  EXPECT_TRUE(g->Blocked(1, 0));
  EXPECT_TRUE(g->Blocked(2, 3));
  EXPECT_FALSE(g->Blocked(0, 0));
  EXPECT_EQ(g->ToText(), "..#.\n#...\n...#\n");
}

TEST(GridTest, FromTextAcceptsMovingAiCharactersAndCrLf) {
  Result<Grid> g = Grid::FromText({".GS@\r", "OTW.\r"});
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  EXPECT_EQ(g->cols(), 4);
  EXPECT_EQ(g->ToText(), "...#\n###.\n");
}

TEST(GridTest, FromTextErrorsNameTheRow) {
  Result<Grid> ragged = Grid::FromText({"...", "..", "..."});
  ASSERT_FALSE(ragged.ok());
  EXPECT_EQ(ragged.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(ragged.status().message().find("row 1"), std::string::npos)
      << ragged.status().message();
  EXPECT_NE(ragged.status().message().find("expected 3"), std::string::npos);

  Result<Grid> bad_char = Grid::FromText({"...", ".x."});
  ASSERT_FALSE(bad_char.ok());
  EXPECT_EQ(bad_char.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad_char.status().message().find("row 1, column 1"), std::string::npos)
      << bad_char.status().message();
  EXPECT_NE(bad_char.status().message().find("'x'"), std::string::npos);

  EXPECT_EQ(Grid::FromText({}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Grid::FromText({""}).status().code(), StatusCode::kInvalidArgument);
}

// . . .
// . # .      MoveLegal from (0,0): E and S legal; SE into the blocked centre illegal.
// . . .      From (1,0): NE to (0,1) has side cell (1,1) blocked: illegal unless cutting.
TEST(GridTest, MoveLegalFollowsTheCornerRule) {
  Result<Grid> g = Grid::FromText({"...", ".#.", "..."});
  ASSERT_TRUE(g.ok());
  EXPECT_TRUE(g->MoveLegal(0, 0, 0, 1, false));
  EXPECT_TRUE(g->MoveLegal(0, 0, 1, 0, false));
  EXPECT_FALSE(g->MoveLegal(0, 0, 1, 1, false));
  EXPECT_FALSE(g->MoveLegal(0, 0, 1, 1, true));    // the target itself is blocked
  EXPECT_FALSE(g->MoveLegal(1, 0, -1, 1, false));  // side cell (1,1) blocked
  EXPECT_TRUE(g->MoveLegal(1, 0, -1, 1, true));
  EXPECT_FALSE(g->MoveLegal(0, 0, -1, 0, false));  // outside
  EXPECT_FALSE(g->MoveLegal(0, 0, 0, -1, true));
  // The source cell is not checked: from the blocked centre every straight move is legal.
  EXPECT_TRUE(g->MoveLegal(1, 1, -1, 0, false));
}

TEST(GridTest, HeuristicsByHand) {
  // (3, 5) apart: octile = 5 - 3 + 3*sqrt(2); Manhattan 8; Euclidean sqrt(34).
  EXPECT_DOUBLE_EQ(MoveDistance(3, -5, Connectivity::kEight), 2 + 3 * kSqrt2);
  EXPECT_DOUBLE_EQ(MoveDistance(-3, 5, Connectivity::kFour), 8);
  SearchOptions o;
  o.heuristic = Heuristic::kEuclidean;
  EXPECT_DOUBLE_EQ(HeuristicDistance(3, 5, o), std::sqrt(34.0));
}

TEST(GridTest, PathLengthCells) {
  // On a 4-column grid: 0 -> 1 (straight) -> 6 (diagonal: row 1, col 2) -> 10 (straight down)
  // = 1 + sqrt(2) + 1.
  EXPECT_DOUBLE_EQ(PathLengthCells({0, 1, 6, 10}, 4), 2 + kSqrt2);
  EXPECT_EQ(PathLengthCells({5}, 4), 0.0);
  EXPECT_EQ(PathLengthCells({}, 4), 0.0);
  // A path may revisit cells (SPEC 5): 0 -> 1 -> 0 is 2.
  EXPECT_DOUBLE_EQ(PathLengthCells({0, 1, 0}, 4), 2.0);
}

TEST(GridTest, PathLegal) {
  Result<Grid> g = Grid::FromText({"....", ".#..", "...."});
  ASSERT_TRUE(g.ok());
  SearchOptions eight;
  SearchOptions cut;
  cut.allow_corner_cutting = true;
  SearchOptions four;
  four.connectivity = Connectivity::kFour;
  // (0,0) (0,1) (0,2) (1,3): the diagonal (0,2)->(1,3) has sides (0,3) and (1,2), both free.
  const Path ok = {0, 1, 2, 7};
  EXPECT_TRUE(PathLegal(*g, ok, eight));
  EXPECT_FALSE(PathLegal(*g, ok, four));  // no diagonals when 4-connected
  // (1,0) -> (0,1): side (1,1) blocked: a corner cut.
  const Path corner = {4, 1};
  EXPECT_FALSE(PathLegal(*g, corner, eight));
  EXPECT_TRUE(PathLegal(*g, corner, cut));
  EXPECT_FALSE(PathLegal(*g, {0, 5}, cut));     // into the blocked cell
  EXPECT_FALSE(PathLegal(*g, {5, 6}, eight));   // starts on a blocked cell
  EXPECT_FALSE(PathLegal(*g, {3, 4}, eight));   // (0,3) -> (1,0) is index+1 but a wrap, not a move
  EXPECT_FALSE(PathLegal(*g, {0, 2}, eight));   // two cells apart
  EXPECT_FALSE(PathLegal(*g, {0, 0}, eight));   // a step that does not move
  EXPECT_FALSE(PathLegal(*g, {0, 12}, eight));  // outside the grid
  EXPECT_FALSE(PathLegal(*g, {}, eight));
  EXPECT_TRUE(PathLegal(*g, {0}, eight));
}

}  // namespace
}  // namespace rescueplan
