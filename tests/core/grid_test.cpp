// Grid: text round trip and its errors, the size limit of Grid::Create and the constructor, the
// move rule (Grid::MoveLegal, CornerRulePasses), PathLengthCells and PathLegal on hand-made paths.
#include "rescueplan/core/grid.h"

#include <gtest/gtest.h>

#include <cstdint>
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

TEST(GridTest, CreateRefusesGridsACellIndexCannotAddress) {
  Result<Grid> ok = Grid::Create(3, 4);
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_EQ(ok->size(), 12u);
  EXPECT_EQ(Grid::Create(0, 0)->size(), 0u);
  // 2^31 cells is exactly what a 32-bit index (0 .. 2^31 - 1) addresses; one row more is not.
  static_assert(kMaxAddressableCells == std::int64_t(1) << 31);
  Result<Grid> big = Grid::Create(65536, 32769);
  ASSERT_FALSE(big.ok());
  EXPECT_EQ(big.status().code(), StatusCode::kResourceExhausted);
  EXPECT_NE(big.status().message().find("65536 x 32769"), std::string::npos)
      << big.status().ToString();
  EXPECT_NE(big.status().message().find("32-bit cell index"), std::string::npos);
  Result<Grid> negative = Grid::Create(-1, 5);
  ASSERT_FALSE(negative.ok());
  EXPECT_EQ(negative.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(negative.status().message().find(">= 0"), std::string::npos);
}

TEST(GridDeathTest, ConstructorAbortsOnASizeTooLarge) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  // Checked before any allocation, so the death test allocates nothing large.
  EXPECT_DEATH(Grid(65536, 65536), "more cells than a 32-bit cell index can address");
  EXPECT_DEATH(Grid(-2, 3), "rows and cols must be >= 0");
}

TEST(GridTest, CornerRulePassesOnBoolsAndMasks) {
  // One world: without corner cutting both side cells must be free; with it, inside is enough.
  EXPECT_TRUE(CornerRulePasses(true, true, true, false));
  EXPECT_FALSE(CornerRulePasses(true, false, true, false));
  EXPECT_FALSE(CornerRulePasses(true, true, false, false));
  EXPECT_TRUE(CornerRulePasses(true, false, false, true));
  EXPECT_FALSE(CornerRulePasses(false, false, false, true));  // at the border: target outside
  // Per-hypothesis masks (bit i = hypothesis i): where both side cells are free, or all.
  const std::uint64_t all = 0b1111, row_free = 0b1010, col_free = 0b1100;
  EXPECT_EQ(CornerRulePasses(all, row_free, col_free, false), 0b1000u);
  EXPECT_EQ(CornerRulePasses(all, row_free, col_free, true), all);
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
  // A path may revisit cells (algorithms.md §5): 0 -> 1 -> 0 is 2.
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
