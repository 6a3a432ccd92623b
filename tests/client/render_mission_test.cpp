// The mission drawing (render_mission.h) in-process: what it draws for a hand-made mission, and
// its input errors. Also the mission CLI helpers (mission_cli.h) that need no server.
#include <gtest/gtest.h>

#include <string>

#include "rescueplan/client/mission_cli.h"
#include "rescueplan/client/render_mission.h"

namespace rescueplan::client {
namespace {

namespace pb = rescueplan::v1;

std::size_t Occurrences(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

Grid FromRows(const std::vector<std::string>& rows) {
  Result<Grid> g = Grid::FromText(rows);
  EXPECT_TRUE(g.ok());
  return *g;
}

MissionDrawing Small() {
  MissionDrawing d;
  d.truth = FromRows({"...#.", ".....", "...#."});
  d.hypotheses = {FromRows({".....", ".....", "....."}), FromRows({"...#.", "...#.", "...#."})};
  d.names = {"open", "wall"};
  d.start = {1, 0};
  d.goal = {1, 4};
  d.driven = {5, 6, 7, 8, 9};  // Row 1 straight across.
  HypothesisDeath death;
  death.hypothesis = 1;
  death.step = 2;
  death.robot = {1, 2};
  death.cell = {1, 3};
  d.deaths = {death};
  d.title = "a <small> mission";
  return d;
}

TEST(RenderMission, DrawsEveryPart) {
  Result<std::string> svg = RenderMissionSvg(Small());
  ASSERT_TRUE(svg.ok()) << svg.status().ToString();
  EXPECT_EQ(svg->rfind("<svg", 0), 0u);
  // Truth obstacles: two one-cell runs ((0,3) and (2,3)).
  EXPECT_EQ(Occurrences(*svg, "class=\"truth-obstacle\""), 2u);
  // Hypotheses: column 3 is blocked in one of two hypotheses in each row: three runs.
  EXPECT_EQ(Occurrences(*svg, "class=\"hypothesis-obstacle\""), 3u);
  EXPECT_EQ(Occurrences(*svg, "class=\"driven\""), 1u);
  EXPECT_EQ(Occurrences(*svg, "class=\"start\""), 1u);
  EXPECT_EQ(Occurrences(*svg, "class=\"goal\""), 1u);
  EXPECT_EQ(Occurrences(*svg, "class=\"death\""), 1u);
  EXPECT_NE(svg->find("wall @2"), std::string::npos);
  EXPECT_NE(svg->find("a &lt;small&gt; mission"), std::string::npos);
  // Five driven cells: five "x,y" points in the polyline.
  const std::size_t p = svg->find("class=\"driven\"");
  const std::size_t q = svg->find("points=\"", p) + 8;
  const std::string points = svg->substr(q, svg->find('"', q) - q);
  EXPECT_EQ(Occurrences(points, ","), 5u) << points;
}

TEST(RenderMission, RejectsBadInput) {
  MissionDrawing d = Small();
  d.driven.push_back(15);
  EXPECT_EQ(RenderMissionSvg(d).status().code(), StatusCode::kInvalidArgument);
  d = Small();
  d.hypotheses.push_back(Grid(2, 2));
  EXPECT_EQ(RenderMissionSvg(d).status().code(), StatusCode::kInvalidArgument);
  d = Small();
  d.goal = {3, 0};
  Result<std::string> r = RenderMissionSvg(d);
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("goal (row 3, col 0)"), std::string::npos)
      << r.status().message();
  d = Small();
  d.truth = Grid();
  EXPECT_EQ(RenderMissionSvg(d).status().code(), StatusCode::kInvalidArgument);
}

TEST(MissionCli, StrategyNames) {
  EXPECT_EQ(*ParseMissionStrategy("freespace"), pb::STRATEGY_FREESPACE);
  EXPECT_EQ(*ParseMissionStrategy("most-likely"), pb::STRATEGY_MOST_LIKELY);
  EXPECT_EQ(*ParseMissionStrategy("most_likely"), pb::STRATEGY_MOST_LIKELY);
  EXPECT_EQ(*ParseMissionStrategy("exact"), pb::STRATEGY_EXACT);
  EXPECT_EQ(*ParseMissionStrategy("auto"), pb::STRATEGY_AUTO);
  Result<pb::Strategy> bad = ParseMissionStrategy("map:1");
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("'map:1'"), std::string::npos);
  EXPECT_EQ(ParseReplanRule("every-step").status().code(), StatusCode::kOk);
  EXPECT_EQ(ParseReplanRule("sometimes").status().code(), StatusCode::kInvalidArgument);
}

TEST(MissionCli, ObservedCellsAndCellLayer) {
  pb::ObserveRequest r;
  ASSERT_TRUE(AddObservedCells({"1,2"}, {"3,4", "0,0"}, "2,1", {".#?", "#"}, &r).ok());
  ASSERT_EQ(r.free_cells_size(), 1);
  EXPECT_EQ(r.free_cells(0).col(), 2);
  ASSERT_EQ(r.blocked_cells_size(), 2);
  EXPECT_EQ(r.blocked_cells(0).row(), 3);
  ASSERT_EQ(r.patches_size(), 1);
  EXPECT_EQ(r.patches(0).top_left().row(), 2);
  EXPECT_EQ(r.patches(0).rows(1), "#");
  pb::ObserveRequest e;
  EXPECT_FALSE(AddObservedCells({"1;2"}, {}, "", {}, &e).ok());
  EXPECT_FALSE(AddObservedCells({}, {}, "", {"..."}, &e).ok());  // A patch needs --patch-at.
  EXPECT_FALSE(AddObservedCells({}, {}, "1,1", {}, &e).ok());    // --patch-at needs rows.
  const Grid g = FromRows({"#.", ".#"});
  const pb::CellLayer layer = ToCellLayer(g);
  ASSERT_EQ(layer.cells().size(), 4u);
  EXPECT_EQ(layer.cells()[0], 1);
  EXPECT_EQ(layer.cells()[1], 0);
  EXPECT_EQ(layer.cells()[3], 1);
}

TEST(MissionCli, DrawingOfAResponseChecksItsCells) {
  pb::SimulateMissionResponse r;
  r.set_strategy_label("exact");
  r.mutable_start()->set_row(1);
  r.mutable_goal()->set_row(1);
  r.mutable_goal()->set_col(4);
  for (int c = 0; c < 5; ++c) {
    pb::Cell* x = r.add_driven_path();
    x->set_row(1);
    x->set_col(c);
  }
  const Grid truth = FromRows({"...#.", ".....", "...#."});
  Result<MissionDrawing> d = DrawingOfResponse(r, truth, nullptr);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  EXPECT_EQ(d->driven, (Path{5, 6, 7, 8, 9}));
  r.mutable_driven_path(2)->set_row(7);
  Result<MissionDrawing> bad = DrawingOfResponse(r, truth, nullptr);
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("(row 7, col 2)"), std::string::npos)
      << bad.status().message();
}

}  // namespace
}  // namespace rescueplan::client
