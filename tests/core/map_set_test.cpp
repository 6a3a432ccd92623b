// MapSet::Create (every validation error names its field or hypothesis; derived layers), the
// world frame of CellAt / CellCentre, and ValidateRequest's checks in their documented order.
#include "rescueplan/core/map_set.h"
#include "core_builders.h"
#include "test_numbers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace rescueplan {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using testing::kInf;

using testing::TextGrid;

Hypothesis H(Grid grid, double weight, std::string name = "") {
  Hypothesis h;
  h.grid = std::move(grid);
  h.weight = weight;
  h.name = std::move(name);
  return h;
}

MapSetInput ThreeByThree() {
  MapSetInput in;
  in.rows = 3;
  in.cols = 3;
  in.hypotheses.push_back(H(TextGrid({"...", ".#.", "..."}), 0.5, "a"));
  in.hypotheses.push_back(H(TextGrid({"#..", ".#.", "..."}), 0.3, "b"));
  in.hypotheses.push_back(H(TextGrid({"...", ".##", "..."}), 0.2));
  return in;
}

void ExpectError(const MapSetInput& in, StatusCode code, const std::vector<std::string>& words) {
  Result<MapSet> m = MapSet::Create(in);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), code) << m.status().ToString();
  for (const std::string& w : words)
    EXPECT_NE(m.status().message().find(w), std::string::npos)
        << "'" << w << "' not in: " << m.status().message();
}

TEST(MapSetCreateTest, ValidInputDerivesLayers) {
  Result<MapSet> m = MapSet::Create(ThreeByThree());
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->size(), 3);
  EXPECT_EQ(m->rows(), 3);
  EXPECT_EQ(m->cols(), 3);
  EXPECT_EQ(m->cells(), 9u);
  EXPECT_EQ(m->hypothesis(0).name, "a");
  EXPECT_EQ(m->hypothesis(1).name, "b");
  EXPECT_EQ(m->hypothesis(2).name, "map3");  // empty names become map<k>, 1-based
  // Centre (1,1) is blocked in all three: fixed. (0,0) only in b, (1,2) only in the third.
  EXPECT_EQ(m->fixed().ToText(), "...\n.#.\n...\n");
  EXPECT_EQ(m->any_blocked().ToText(), "#..\n.##\n...\n");
  EXPECT_EQ(m->all_mask(), 0b111u);
  EXPECT_EQ(m->blocked_mask()[4], 0b111u);
  EXPECT_EQ(m->blocked_mask()[0], 0b010u);
  EXPECT_EQ(m->blocked_mask()[5], 0b100u);
  EXPECT_EQ(m->blocked_mask()[8], 0u);
  EXPECT_TRUE(m->IsRandomObstacle(0));
  EXPECT_FALSE(m->IsRandomObstacle(4));
  EXPECT_FALSE(m->IsRandomObstacle(8));
  EXPECT_DOUBLE_EQ(m->weight(1), 0.3);
  EXPECT_GE(m->MemoryBytes(), 3 * 9 + 9 * 8u);
}

TEST(MapSetCreateTest, FixedLayerIsOredIntoEveryHypothesis) {
  MapSetInput in = ThreeByThree();
  in.fixed_layer = TextGrid({"..#", "...", "..."});
  Result<MapSet> m = MapSet::Create(in);
  ASSERT_TRUE(m.ok());
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(m->grid(i).Blocked(0, 2)) << i;
  EXPECT_TRUE(m->fixed().Blocked(0, 2));
  EXPECT_EQ(m->blocked_mask()[2], 0b111u);
}

TEST(MapSetCreateTest, NonZeroCellValuesAreStoredAsOne) {
  MapSetInput in;
  in.rows = 1;
  in.cols = 2;
  Grid g(1, 2);
  g.data()[1] = 7;
  in.hypotheses.push_back(H(g, 1.0));
  Result<MapSet> m = MapSet::Create(in);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->grid(0).data()[1], 1);
  EXPECT_TRUE(m->fixed().Blocked(0, 1));
}

TEST(MapSetCreateTest, SixtyFourHypothesesAndTheMask) {
  MapSetInput in;
  in.rows = 1;
  in.cols = 1;
  for (int i = 0; i < 64; ++i) in.hypotheses.push_back(H(Grid(1, 1), 1.0 / 64));
  Result<MapSet> m = MapSet::Create(in);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->all_mask(), ~std::uint64_t(0));
  EXPECT_EQ(m->hypothesis(63).name, "map64");
  in.hypotheses.push_back(H(Grid(1, 1), 1.0 / 64));
  ExpectError(in, StatusCode::kInvalidArgument, {"hypotheses", "64", "65"});
}

TEST(MapSetCreateTest, BadSizes) {
  MapSetInput in = ThreeByThree();
  in.rows = 0;
  ExpectError(in, StatusCode::kInvalidArgument, {"rows"});
  in = ThreeByThree();
  in.cols = -2;
  ExpectError(in, StatusCode::kInvalidArgument, {"cols"});
  in = ThreeByThree();
  in.rows = 100000;
  in.cols = 100000;
  ExpectError(in, StatusCode::kResourceExhausted, {"100000 x 100000"});
}

TEST(MapSetCreateTest, HypothesisOfAnotherSizeIsNamed) {
  MapSetInput in = ThreeByThree();
  in.hypotheses[1].grid = TextGrid({"...", "..."});
  ExpectError(in, StatusCode::kInvalidArgument, {"hypothesis 1 'b'", "2 x 3", "3 x 3"});
  in = ThreeByThree();
  in.hypotheses[2].grid = TextGrid({"....", "....", "...."});
  ExpectError(in, StatusCode::kInvalidArgument, {"hypothesis 2 'map3'", "3 x 4"});
}

TEST(MapSetCreateTest, BadWeights) {
  for (double bad : {0.0, -0.3, kNaN, kInf}) {
    MapSetInput in = ThreeByThree();
    in.hypotheses[1].weight = bad;
    ExpectError(in, StatusCode::kInvalidArgument, {"weight", "hypothesis 1 'b'"});
  }
  MapSetInput in = ThreeByThree();
  in.hypotheses[0].weight = 0.4;  // sum 0.9
  ExpectError(in, StatusCode::kInvalidArgument, {"weights", "sum", "0.9"});
  in.hypotheses[0].weight = 0.5 + 5e-7;  // within 1e-6
  EXPECT_TRUE(MapSet::Create(in).ok());
  in.hypotheses[0].weight = 0.5 + 2e-6;
  ExpectError(in, StatusCode::kInvalidArgument, {"weights"});
}

TEST(MapSetCreateTest, NormaliseWeights) {
  MapSetInput in = ThreeByThree();
  in.hypotheses[0].weight = 2;
  in.hypotheses[1].weight = 1;
  in.hypotheses[2].weight = 1;
  ExpectError(in, StatusCode::kInvalidArgument, {"weights"});
  in.normalise_weights = true;
  Result<MapSet> m = MapSet::Create(in);
  ASSERT_TRUE(m.ok());
  EXPECT_DOUBLE_EQ(m->weight(0), 0.5);
  EXPECT_DOUBLE_EQ(m->weight(1), 0.25);
  EXPECT_DOUBLE_EQ(m->weight(2), 0.25);
  // Normalising does not excuse a bad weight.
  in.hypotheses[2].weight = -1;
  ExpectError(in, StatusCode::kInvalidArgument, {"hypothesis 2 'map3'"});
}

TEST(MapSetCreateTest, NoHypotheses) {
  MapSetInput in = ThreeByThree();
  in.hypotheses.clear();
  ExpectError(in, StatusCode::kInvalidArgument, {"hypotheses", "at least one"});
}

TEST(MapSetCreateTest, BadResolutionAndOrigin) {
  for (double bad : {0.0, -1.0, kNaN, kInf}) {
    MapSetInput in = ThreeByThree();
    in.resolution = bad;
    ExpectError(in, StatusCode::kInvalidArgument, {"resolution"});
  }
  MapSetInput in = ThreeByThree();
  in.origin_x = kNaN;
  ExpectError(in, StatusCode::kInvalidArgument, {"origin_x"});
  in = ThreeByThree();
  in.origin_y = -kInf;
  ExpectError(in, StatusCode::kInvalidArgument, {"origin_y"});
}

TEST(MapSetCreateTest, FixedLayerOfWrongSize) {
  MapSetInput in = ThreeByThree();
  in.fixed_layer = TextGrid({"...", "..."});
  ExpectError(in, StatusCode::kInvalidArgument, {"fixed_layer", "2 x 3"});
}

// 3 rows x 4 cols, 0.5 m cells, origin (10, 20) = lower-left corner of the grid.
// Cell (2,0) is the bottom-left one: x in [10, 10.5), y in [20, 20.5), centre (10.25, 20.25).
// Cell (0,3) is the top-right one: x in [11.5, 12), y in [21, 21.5), centre (11.75, 21.25).
TEST(MapSetFrameTest, CellAtAndCellCentre) {
  MapSetInput in;
  in.rows = 3;
  in.cols = 4;
  in.resolution = 0.5;
  in.origin_x = 10;
  in.origin_y = 20;
  in.hypotheses.push_back(H(Grid(3, 4), 1.0));
  Result<MapSet> m = MapSet::Create(in);
  ASSERT_TRUE(m.ok());
  double x = 0, y = 0;
  m->CellCentre({2, 0}, &x, &y);
  EXPECT_DOUBLE_EQ(x, 10.25);
  EXPECT_DOUBLE_EQ(y, 20.25);
  m->CellCentre({0, 3}, &x, &y);
  EXPECT_DOUBLE_EQ(x, 11.75);
  EXPECT_DOUBLE_EQ(y, 21.25);
  Cell c{-1, -1};
  ASSERT_TRUE(m->CellAt(10.0, 20.0, &c));  // the origin belongs to the bottom-left cell
  EXPECT_EQ(c, (Cell{2, 0}));
  ASSERT_TRUE(m->CellAt(11.99, 21.49, &c));
  EXPECT_EQ(c, (Cell{0, 3}));
  ASSERT_TRUE(m->CellAt(10.5, 20.5, &c));  // a shared corner goes right and up
  EXPECT_EQ(c, (Cell{1, 1}));
  EXPECT_FALSE(m->CellAt(12.0, 20.0, &c));  // right edge
  EXPECT_FALSE(m->CellAt(10.0, 21.5, &c));  // top edge
  EXPECT_FALSE(m->CellAt(9.999, 20.0, &c));
  EXPECT_FALSE(m->CellAt(10.0, 19.999, &c));
  EXPECT_FALSE(m->CellAt(kNaN, 20.0, &c));
  // Every centre maps back to its own cell.
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 4; ++k) {
      m->CellCentre({r, k}, &x, &y);
      ASSERT_TRUE(m->CellAt(x, y, &c));
      EXPECT_EQ(c, (Cell{r, k}));
    }
}

// The paper's 50x50 set-up: start (44,4), goal (5,48), three hypotheses named by default.
// Hypothesis 2 ('map3') walls the goal in with a ring of blocked cells around it.
MapSet PaperLike() {
  MapSetInput in;
  in.rows = 50;
  in.cols = 50;
  Grid open(50, 50);
  Grid walled(50, 50);
  for (int r = 3; r <= 7; ++r)
    for (int c = 46; c <= 49; ++c)
      if (r == 3 || r == 7 || c == 46) walled.SetBlocked(r, c, true);
  Grid start_blocked(50, 50);
  in.hypotheses.push_back(H(open, 0.4));
  in.hypotheses.push_back(H(open, 0.3));
  in.hypotheses.push_back(H(walled, 0.3));
  return testing::Valid(MapSet::Create(in));
}

TEST(ValidateRequestTest, UnreachableGoalNamesHypothesisAndCells) {
  const MapSet m = PaperLike();
  const Status s = ValidateRequest(m, {44, 4}, {5, 48}, SearchOptions());
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(
      s.message(),
      "goal (row 5, col 48) is not reachable from start (row 44, col 4) in hypothesis 2 'map3'");
  // Outside the ring the request is fine.
  EXPECT_TRUE(ValidateRequest(m, {44, 4}, {10, 40}, SearchOptions()).ok());
}

TEST(ValidateRequestTest, ChecksInTheDocumentedOrder) {
  MapSetInput in;
  in.rows = 4;
  in.cols = 5;
  in.hypotheses.push_back(H(TextGrid({".....", ".....", ".....", "....."}), 0.5));
  in.hypotheses.push_back(H(TextGrid({"#....", ".....", "###..", "..#.#"}), 0.25, "rubble"));
  in.hypotheses.push_back(H(TextGrid({"#....", ".....", ".....", "....#"}), 0.25));
  Result<MapSet> made = MapSet::Create(in);
  ASSERT_TRUE(made.ok());
  const MapSet& m = *made;
  const SearchOptions o;
  auto check = [&](Cell s, Cell g, StatusCode code, const std::string& message) {
    const Status st = ValidateRequest(m, s, g, o);
    EXPECT_EQ(st.code(), code) << st.ToString();
    EXPECT_EQ(st.message(), message);
  };
  // 1. Outside (start first, then goal), before anything else.
  check({-1, 0}, {-1, 0}, StatusCode::kInvalidArgument,
        "start (row -1, col 0) is outside the 4 x 5 grid");
  check({0, 1}, {4, 0}, StatusCode::kInvalidArgument,
        "goal (row 4, col 0) is outside the 4 x 5 grid");
  check({0, 1}, {0, 5}, StatusCode::kInvalidArgument,
        "goal (row 0, col 5) is outside the 4 x 5 grid");
  // 2. start == goal, even on a blocked cell.
  check({0, 0}, {0, 0}, StatusCode::kInvalidArgument,
        "start and goal are the same cell (row 0, col 0)");
  // 3. Blocked: the lowest-index hypothesis is named; start before goal.
  check({0, 0}, {3, 4}, StatusCode::kFailedPrecondition,
        "start (row 0, col 0) is blocked in hypothesis 1 'rubble'");
  check({1, 1}, {3, 4}, StatusCode::kFailedPrecondition,
        "goal (row 3, col 4) is blocked in hypothesis 1 'rubble'");
  // 4. Reachability: (3,0) is cut off in 'rubble' (row 2 blocked at 0..2, (3,2) blocked, and
  //    the diagonal (2,3)->(3,2)... is into a blocked cell): from (3,0) only (3,1) is reachable.
  check({3, 0}, {0, 4}, StatusCode::kFailedPrecondition,
        "goal (row 0, col 4) is not reachable from start (row 3, col 0) in hypothesis 1 'rubble'");
  EXPECT_TRUE(ValidateRequest(m, {1, 0}, {3, 3}, o).ok());
}

TEST(ValidateRequestTest, StopCheckIsHonoured) {
  const MapSet m = PaperLike();
  const Status s = ValidateRequest(m, {44, 4}, {10, 40}, SearchOptions(),
                                   [] { return Status::Cancelled("client went away"); });
  EXPECT_EQ(s.code(), StatusCode::kCancelled);
  EXPECT_EQ(s.message(), "client went away");
}

TEST(ValidateRequestTest, EmptyMapSet) {
  const MapSet empty;
  EXPECT_EQ(ValidateRequest(empty, {0, 0}, {0, 1}, SearchOptions()).code(),
            StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace rescueplan
