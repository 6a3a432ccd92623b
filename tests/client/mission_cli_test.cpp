// End-to-end tests of `rescueplan simulate`, `observe` and `render --mission-json` against a real
// rescueplan-server on 127.0.0.1:0 and in --local mode.
//
// The small example (tests/client/data/small, 5 x 7) has "open" (w 0.5), "wall_top" (0.25, column
// 3 blocked in rows 0..3) and "wall_bottom" (0.25, rows 1..4). With the truth wall_top the
// optimum from (2,0) to (2,6) is 4 sqrt 2 + 2 (via (4,3), by hand, see cli_test.cpp). A second
// truth, "gap", blocks column 3 except row 2: none of the hypotheses, optimum 6 (straight).
//
// Observe by hand (eps 0.1): robot (2,2) (recorded free) and (2,3) observed blocked: open has
// one cell wrong and one right, each wall two right, so w ~ 0.5 * 0.1 * 0.9 = 0.045 and
// 0.25 * 0.9^2 = 0.2025: posteriors 0.1, 0.45, 0.45. With eps 0 open's posterior is 0 and the
// walls get 0.5 each.
#include <gtest/gtest.h>

#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <cstdlib>

#include "cli_fixture.h"
#include "rescueplan/v1/planner.pb.h"

namespace rescueplan::client {
namespace {

using testing::Cli;
using testing::ExpectOneErrorLine;
using testing::kManifest;
using testing::kSmall;
using testing::kWallOpt;
using testing::LineCount;
using testing::RunResult;
using testing::Slurp;
using testing::TempDir;
using testing::WriteFile;
namespace pb = rescueplan::v1;

const std::string kWallTop = kSmall + "/wall_top.txt";

template <typename M>
M Parse(const std::string& json) {
  M m;
  const auto s = google::protobuf::util::JsonStringToMessage(json, &m);
  EXPECT_TRUE(s.ok()) << s.message() << "\n" << json;
  return m;
}

std::vector<std::string> Rows(const std::string& path) {
  std::vector<std::string> rows;
  std::string line;
  for (char c : Slurp(path)) {
    if (c == '\n') {
      if (!line.empty()) rows.push_back(line);
      line.clear();
    } else {
      line += c;
    }
  }
  if (!line.empty()) rows.push_back(line);
  return rows;
}

bool Blocked(const std::vector<std::string>& rows, int r, int c) { return rows[r][c] == '#'; }

// Every move one step, inside, onto a free cell, no corner cut (written here, not the core's).
void ExpectLegalIn(const std::vector<std::string>& rows, const pb::SimulateMissionResponse& m) {
  const int nr = int(rows.size()), nc = int(rows[0].size());
  ASSERT_GT(m.driven_path_size(), 0);
  for (int k = 0; k < m.driven_path_size(); ++k) {
    const pb::Cell& c = m.driven_path(k);
    ASSERT_TRUE(c.row() >= 0 && c.col() >= 0 && c.row() < nr && c.col() < nc);
    EXPECT_FALSE(Blocked(rows, c.row(), c.col())) << "step " << k;
    if (k == 0) continue;
    const pb::Cell& p = m.driven_path(k - 1);
    const int dr = c.row() - p.row(), dc = c.col() - p.col();
    EXPECT_TRUE(std::abs(dr) <= 1 && std::abs(dc) <= 1 && (dr || dc)) << "step " << k;
    if (dr && dc) {
      EXPECT_FALSE(Blocked(rows, p.row() + dr, p.col())) << "corner cut at step " << k;
      EXPECT_FALSE(Blocked(rows, p.row(), p.col() + dc)) << "corner cut at step " << k;
    }
  }
}

double Length(const pb::SimulateMissionResponse& m) {
  double len = 0;
  for (int k = 1; k < m.driven_path_size(); ++k) {
    const bool diag = m.driven_path(k).row() != m.driven_path(k - 1).row() &&
                      m.driven_path(k).col() != m.driven_path(k - 1).col();
    len += diag ? std::sqrt(2.0) : 1.0;
  }
  return len;
}

std::string GapTruth() {
  const std::string path = TempDir() + "/gap.txt";
  WriteFile(path, "...#...\n...#...\n.......\n...#...\n...#...\n");
  return path;
}

void ExpectReachedLegally(const pb::SimulateMissionResponse& m, const std::string& truth,
                          double optimum) {
  EXPECT_TRUE(m.reached_goal());
  EXPECT_FALSE(m.step_bound_hit());
  ExpectLegalIn(Rows(truth), m);
  ASSERT_GT(m.driven_path_size(), 0);
  EXPECT_EQ(m.driven_path(0).row(), 2);
  EXPECT_EQ(m.driven_path(0).col(), 0);
  EXPECT_EQ(m.driven_path(m.driven_path_size() - 1).row(), 2);
  EXPECT_EQ(m.driven_path(m.driven_path_size() - 1).col(), 6);
  EXPECT_EQ(m.steps(), m.driven_path_size() - 1);
  EXPECT_NEAR(m.driven_length(), Length(m), 1e-9);
  EXPECT_NEAR(m.optimal_length(), optimum, 1e-9);
  EXPECT_NEAR(m.ratio(), m.driven_length() / optimum, 1e-9);
  EXPECT_GE(m.ratio(), 1 - 1e-12);
}

// ------------------------------------------------------------------------------------------
// simulate --local

TEST(SimulateLocalTest, EveryStrategyDrivesLegallyToTheGoal) {
  for (const char* strategy :
       {"freespace", "most-likely", "pessimistic", "fused", "exact", "auto"}) {
    RunResult r = Cli({"simulate", "--local", "--manifest", kManifest, "--truth", kWallTop,
                       "--strategy", strategy, "--json"});
    ASSERT_EQ(r.exit_code, 0) << strategy << ": " << r.err;
    const auto m = Parse<pb::SimulateMissionResponse>(r.out);
    ExpectReachedLegally(m, kWallTop, kWallOpt);
    EXPECT_EQ(m.final_weights_size(), 3);
    // The truth is wall_top: "open" is contradicted once the robot sees the wall (it must, to
    // detour), so open is among the dead and wall_top never is.
    bool open_died = false;
    for (const pb::HypothesisDeath& d : m.deaths()) {
      open_died |= d.name() == "open";
      EXPECT_NE(d.name(), "wall_top");
    }
    EXPECT_TRUE(open_died) << strategy;
  }
}

TEST(SimulateLocalTest, FreshTruthAndSensorRadius) {
  const std::string gap = GapTruth();
  for (const char* radius : {"1", "4"}) {
    RunResult r =
        Cli({"simulate", "--local", "--manifest", kManifest, "--truth", gap, "--start", "2,0",
             "--goal", "2,6", "--sensor-radius", radius, "--strategy", "exact", "--json"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto m = Parse<pb::SimulateMissionResponse>(r.out);
    ExpectReachedLegally(m, gap, 6.0);
    // Soft belief: every hypothesis is wrong somewhere, yet the weights stay a distribution.
    double sum = 0;
    for (double w : m.final_weights()) sum += w;
    EXPECT_NEAR(sum, 1.0, 1e-9);
  }
}

TEST(SimulateLocalTest, TextReportAndStepBound) {
  RunResult r = Cli({"simulate", "--local", "--manifest", kManifest, "--truth", kWallTop,
                     "--strategy", "freespace"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("reached goal: yes"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("optimal " + std::string("7.66") + " m"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("driven path: 2,0 "), std::string::npos) << r.out;
  RunResult bound = Cli({"simulate", "--local", "--manifest", kManifest, "--truth", kWallTop,
                         "--max-steps", "2", "--json"});
  ASSERT_EQ(bound.exit_code, 0) << bound.err;
  const auto m = Parse<pb::SimulateMissionResponse>(bound.out);
  EXPECT_FALSE(m.reached_goal());
  EXPECT_TRUE(m.step_bound_hit());
  EXPECT_EQ(m.steps(), 2);
  EXPECT_EQ(m.driven_path_size(), 3);
  ExpectLegalIn(Rows(kWallTop), m);
}

TEST(SimulateLocalTest, HardEliminationFallsBackWhenEveryHypothesisDies) {
  // In "gap" every hypothesis is wrong somewhere the robot sees ((2,3) is free, open has (0,3)
  // free...): with eps 0 and radius 4 all three die and the plans fall back to the known world.
  RunResult r = Cli({"simulate", "--local", "--manifest", kManifest, "--truth", GapTruth(),
                     "--sensor-radius", "4", "--eps", "0", "--strategy", "most-likely", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto m = Parse<pb::SimulateMissionResponse>(r.out);
  EXPECT_TRUE(m.reached_goal());
  EXPECT_EQ(m.deaths_size(), 3);
  EXPECT_GT(m.belief_fallback_plans(), 0);
}

TEST(SimulateLocalTest, BadInputsAreOneLine) {
  ExpectOneErrorLine(Cli({"simulate", "--local", "--manifest", kManifest, "--truth", kWallTop,
                          "--strategy", "bogus"}),
                     "simulate", "INVALID_ARGUMENT");
  const std::string small = TempDir() + "/small.txt";
  WriteFile(small, "...\n...\n");
  RunResult size = Cli({"simulate", "--local", "--manifest", kManifest, "--truth", small});
  ExpectOneErrorLine(size, "simulate", "INVALID_ARGUMENT");
  RunResult start = Cli({"simulate", "--local", "--manifest", kManifest, "--truth", kWallTop,
                         "--start", "0,3", "--goal", "2,6"});
  EXPECT_NE(start.exit_code, 0);
  EXPECT_EQ(LineCount(start.err), 1) << start.err;
  EXPECT_NE(start.err.find("(row 0, col 3)"), std::string::npos) << start.err;
  ExpectOneErrorLine(
      Cli({"simulate", "--local", "--manifest", kManifest, "--truth", kSmall + "/missing.txt"}),
      "simulate", "NOT_FOUND");
}

TEST(SimulateLocalTest, SvgAndRenderFromTheSavedJson) {
  const std::string dir = TempDir();
  RunResult r = Cli({"simulate", "--local", "--manifest", kManifest, "--truth", kWallTop,
                     "--strategy", "most-likely", "--json", "--svg", dir + "/m.svg"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string svg = Slurp(dir + "/m.svg");
  ASSERT_EQ(svg.rfind("<svg", 0), 0u) << svg.substr(0, 200);
  EXPECT_NE(svg.find("class=\"driven\""), std::string::npos);
  EXPECT_NE(svg.find("class=\"hypothesis-obstacle\""), std::string::npos);
  const auto m = Parse<pb::SimulateMissionResponse>(r.out);
  std::size_t deaths = 0;
  for (std::size_t p = svg.find("class=\"death\""); p != std::string::npos;
       p = svg.find("class=\"death\"", p + 1))
    ++deaths;
  EXPECT_EQ(int(deaths), m.deaths_size());
  WriteFile(dir + "/m.json", r.out);
  RunResult again = Cli({"render", "--mission-json", dir + "/m.json", "--truth", kWallTop,
                         "--local", "--manifest", kManifest, "-o", dir + "/again.svg"});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(Slurp(dir + "/again.svg"), svg);
  // Without hypotheses, and in another (wrong-size) truth: a clear error.
  RunResult bare = Cli(
      {"render", "--mission-json", dir + "/m.json", "--truth", kWallTop, "-o", dir + "/bare.svg"});
  ASSERT_EQ(bare.exit_code, 0) << bare.err;
  EXPECT_EQ(Slurp(dir + "/bare.svg").find("hypothesis-obstacle"), std::string::npos);
  const std::string tiny = dir + "/tiny.txt";
  WriteFile(tiny, "..\n..\n");
  ExpectOneErrorLine(
      Cli({"render", "--mission-json", dir + "/m.json", "--truth", tiny, "-o", dir + "/x.svg"}),
      "render", "INVALID_ARGUMENT");
}

TEST(ExperimentMissionsTest, CommandWritesTheSectionAndTheFigure) {
  const std::string dir = TempDir();
  RunResult r = Cli({"experiment", "missions", "--count", "2", "--seed", "5", "--threads", "2",
                     "--figure", dir + "/f.svg"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("## Missions", 0), 0u) << r.out.substr(0, 200);
  EXPECT_NE(r.out.find("2 scenarios, mission seed 5"), std::string::npos);
  EXPECT_NE(r.out.find("![A mission](f.svg)"), std::string::npos);
  EXPECT_EQ(Slurp(dir + "/f.svg").rfind("<svg", 0), 0u);
  ExpectOneErrorLine(Cli({"experiment", "missions", "--count", "0"}), "experiment missions",
                     "INVALID_ARGUMENT");
}

// ------------------------------------------------------------------------------------------
// observe --local

TEST(ObserveLocalTest, PosteriorAsDerivedByHand) {
  RunResult r = Cli({"observe", "--local", "--manifest", kManifest, "--robot", "2,2", "--blocked",
                     "2,3", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto o = Parse<pb::ObserveResponse>(r.out);
  EXPECT_EQ(o.observed_cells(), 2);
  ASSERT_EQ(o.belief().hypotheses_size(), 3);
  EXPECT_EQ(o.belief().known_cells(), 2);
  EXPECT_NEAR(o.belief().hypotheses(0).weight(), 0.1, 1e-9);
  EXPECT_NEAR(o.belief().hypotheses(1).weight(), 0.45, 1e-9);
  EXPECT_NEAR(o.belief().hypotheses(2).weight(), 0.45, 1e-9);
  EXPECT_FALSE(o.belief().hypotheses(0).consistent());
  EXPECT_EQ(o.belief().hypotheses(0).wrong_cells(), 1);
  EXPECT_EQ(o.belief().hypotheses(1).right_cells(), 2);
  EXPECT_FALSE(o.has_plan());

  RunResult hard = Cli({"observe", "--local", "--manifest", kManifest, "--robot", "2,2",
                        "--blocked", "2,3", "--eps", "0", "--goal", "2,6", "--strategy", "exact"});
  ASSERT_EQ(hard.exit_code, 0) << hard.err;
  EXPECT_NE(hard.out.find("eps 0.000"), std::string::npos) << hard.out;
  EXPECT_NE(hard.out.find("0.500000"), std::string::npos) << hard.out;
  EXPECT_NE(hard.out.find("plan: "), std::string::npos) << hard.out;
  EXPECT_NE(hard.out.find("path: 2,2 "), std::string::npos) << hard.out;
}

TEST(ObserveLocalTest, PatchAndErrors) {
  // A patch: row 1 and 2 of column 3 blocked, (0,3) not observed; top-left (1,2).
  RunResult r = Cli({"observe", "--local", "--manifest", kManifest, "--robot", "2,1", "--patch-at",
                     "1,2", "--patch-row", ".#", "--patch-row", ".#", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto o = Parse<pb::ObserveResponse>(r.out);
  EXPECT_EQ(o.belief().known_blocked_cells(), 2);
  EXPECT_EQ(o.belief().known_cells(), 5);  // 4 patch cells and the robot's.
  EXPECT_EQ(o.belief().hypotheses(0).wrong_cells(), 2);
  ExpectOneErrorLine(
      Cli({"observe", "--local", "--manifest", kManifest, "--robot", "2,2", "--blocked", "9,9"}),
      "observe", "INVALID_ARGUMENT");
  RunResult contra = Cli({"observe", "--local", "--manifest", kManifest, "--robot", "2,2",
                          "--blocked", "1,1", "--free", "1,1"});
  ExpectOneErrorLine(contra, "observe", "INVALID_ARGUMENT");
  EXPECT_NE(contra.err.find("(row 1, col 1)"), std::string::npos) << contra.err;
  ExpectOneErrorLine(
      Cli({"observe", "--local", "--manifest", kManifest, "--robot", "2,2", "--patch-row", "..#"}),
      "observe", "INVALID_ARGUMENT");
}

// ------------------------------------------------------------------------------------------
// Against a real server

class MissionServerTest : public testing::CliServerTest {};

void ClearVolatile(pb::SimulateMissionResponse* m) {
  m->clear_session_id();
  m->clear_planning_seconds();
  m->clear_seconds();
}

TEST_F(MissionServerTest, SimulateEqualsLocal) {
  const std::string id = Upload();
  const std::string gap = GapTruth();
  for (const char* strategy : {"freespace", "exact", "fused"}) {
    RunResult remote =
        Cli({"simulate", "--address", Address(), "--session", id, "--truth", gap, "--start", "2,0",
             "--goal", "2,6", "--strategy", strategy, "--sensor-radius", "4", "--json"});
    RunResult local =
        Cli({"simulate", "--local", "--manifest", kManifest, "--truth", gap, "--start", "2,0",
             "--goal", "2,6", "--strategy", strategy, "--sensor-radius", "4", "--json"});
    ASSERT_EQ(remote.exit_code, 0) << remote.err;
    ASSERT_EQ(local.exit_code, 0) << local.err;
    auto a = Parse<pb::SimulateMissionResponse>(remote.out);
    auto b = Parse<pb::SimulateMissionResponse>(local.out);
    EXPECT_EQ(a.session_id(), id);
    ExpectReachedLegally(a, gap, 6.0);
    ClearVolatile(&a);
    ClearVolatile(&b);
    a.clear_session_generation();
    b.clear_session_generation();
    EXPECT_EQ(a.SerializeAsString(), b.SerializeAsString()) << strategy;
  }
}

TEST_F(MissionServerTest, ObserveAccumulatesOnTheSessionAndErrorsChangeNothing) {
  const std::string id = Upload();
  RunResult first = Cli({"observe", "--address", Address(), "--session", id, "--robot", "2,2",
                         "--blocked", "2,3", "--json"});
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const auto a = Parse<pb::ObserveResponse>(first.out);
  EXPECT_NEAR(a.belief().hypotheses(0).weight(), 0.1, 1e-9);
  EXPECT_EQ(a.belief().known_cells(), 2);
  // A contradictory call fails and leaves the session as it was.
  RunResult bad = Cli({"observe", "--address", Address(), "--session", id, "--robot", "2,2",
                       "--blocked", "0,0", "--free", "0,0"});
  ExpectOneErrorLine(bad, "observe", "INVALID_ARGUMENT");
  // The second observation adds the robot's (1,2) free and (0,3) blocked, which wall_bottom has
  // free: open now has 2 wrong / 2 right, wall_top 0 / 4, wall_bottom 1 / 3, so
  // w ~ 0.5 * 0.1^2 * 0.9^2, 0.25 * 0.9^4, 0.25 * 0.1 * 0.9^3.
  RunResult second =
      Cli({"observe", "--address", Address(), "--session", id, "--robot", "1,2", "--blocked", "0,3",
           "--goal", "2,6", "--strategy", "most-likely", "--json"});
  ASSERT_EQ(second.exit_code, 0) << second.err;
  const auto b = Parse<pb::ObserveResponse>(second.out);
  EXPECT_EQ(b.belief().known_cells(), 4);  // (2,2), (2,3), (1,2), (0,3): the bad call added none.
  EXPECT_GT(b.belief().generation(), a.belief().generation());
  const double wo = 0.5 * 0.01 * 0.81, wt = 0.25 * 0.6561, wb = 0.25 * 0.1 * 0.729;
  EXPECT_NEAR(b.belief().hypotheses(0).weight(), wo / (wo + wt + wb), 1e-9);
  EXPECT_NEAR(b.belief().hypotheses(1).weight(), wt / (wo + wt + wb), 1e-9);
  EXPECT_NEAR(b.belief().hypotheses(2).weight(), wb / (wo + wt + wb), 1e-9);
  ASSERT_TRUE(b.has_plan());
  const pb::StrategyReport& p = b.plan().primary();
  ASSERT_GT(p.planning_path_size(), 1);
  EXPECT_EQ(p.planning_path(0).row(), 1);
  EXPECT_EQ(p.planning_path(0).col(), 2);
  // Most likely is wall_top: its path is legal in wall_top and ends at the goal.
  const auto rows = Rows(kWallTop);
  for (const pb::Cell& c : p.planning_path()) EXPECT_FALSE(Blocked(rows, c.row(), c.col()));
  EXPECT_EQ(p.planning_path(p.planning_path_size() - 1).col(), 6);
}

TEST_F(MissionServerTest, UnknownSessionIsNotFound) {
  ExpectOneErrorLine(
      Cli({"simulate", "--address", Address(), "--session", "ffffffffffffffffffffffffffffffff",
           "--truth", kWallTop, "--start", "2,0", "--goal", "2,6"}),
      "simulate", "NOT_FOUND");
  ExpectOneErrorLine(Cli({"observe", "--address", Address(), "--session",
                          "ffffffffffffffffffffffffffffffff", "--robot", "2,2"}),
                     "observe", "NOT_FOUND");
}

}  // namespace
}  // namespace rescueplan::client
