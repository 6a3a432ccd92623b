// End-to-end tests of the `rescueplan` binary: every subcommand against a real rescueplan-server
// on 127.0.0.1:0 and in --local mode, checking exit codes, stdout and the single stderr line.
//
// The small example (tests/client/data/small, 5 x 7 cells, 1 m) has three hypotheses: "open"
// (w 0.5, no obstacle), "wall_top" (w 0.25, column 3 blocked in rows 0..3) and "wall_bottom"
// (w 0.25, column 3 blocked in rows 1..4). From (2,0) to (2,6), by hand:
// - opt lengths: open 6 (straight); wall_top must pass (4,3): (2,0)->(4,2) two diagonals, then
//   (4,3), (4,4) straight (diagonals there would cut the wall's corner), then two diagonals up to
//   (2,6): 4 sqrt 2 + 2 = 7.657; wall_bottom the same via (0,3). B = 0.5*6 + 0.5*7.657 = 6.828.
// - the straight path along row 2, repaired locally in wall_top: conflict at (2,2)->(2,3),
//   t = (2,4), A* detour (2,2) (3,2) (4,2) (4,3) (4,4) (3,4) (2,4) = 6 m, so obs = 2 + 6 + 2 = 10
//   (same in wall_bottom via row 0); L_w = 0.5*6 + 0.25*10 + 0.25*10 = 8, R = (8-6)/6 = 33.33 %,
//   G = (8 - 6.828)/6.828 = 17.16 %.
#include <gtest/gtest.h>

#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <regex>

#include "cli_fixture.h"
#include "rescueplan/v1/planner.pb.h"

namespace rescueplan::client {
namespace {

using testing::Cli;
using testing::ExpectOneErrorLine;
using testing::kBinary;
using testing::kManifest;
using testing::kMovingAi;
using testing::kSmall;
using testing::kWallOpt;
using testing::LineCount;
using testing::Run;
using testing::RunResult;
using testing::Slurp;
using testing::TempDir;
using testing::WriteFile;
namespace pb = rescueplan::v1;

const double kBound = 0.5 * 6 + 0.5 * kWallOpt;

pb::PlanResponse ParsePlan(const std::string& json) {
  pb::PlanResponse r;
  const auto s = google::protobuf::util::JsonStringToMessage(json, &r);
  EXPECT_TRUE(s.ok()) << s.message() << "\n" << json;
  return r;
}

// Clears what legitimately differs between two runs: ids and wall times.
void ClearVolatile(pb::PlanResponse* r) {
  r->clear_session_id();
  r->clear_seconds();
  r->clear_server_seconds();
  r->mutable_primary()->clear_seconds();
  for (auto& b : *r->mutable_baselines()) b.clear_seconds();
}

class ServerTest : public testing::CliServerTest {};

// ------------------------------------------------------------------------------------------
// Command line

TEST(CliTest, HelpOnEverySubcommand) {
  RunResult top = Cli({"--help"});
  EXPECT_EQ(top.exit_code, 0) << top.err;
  for (const char* sub : {"upload", "plan", "evaluate", "render", "health", "scen"}) {
    EXPECT_NE(top.out.find(sub), std::string::npos) << sub;
    RunResult r = Cli({sub, "--help"});
    EXPECT_EQ(r.exit_code, 0) << sub << ": " << r.err;
    EXPECT_NE(r.out.find("--"), std::string::npos) << sub;
    EXPECT_TRUE(r.err.empty()) << r.err;
  }
}

// Both binaries print the one version project(VERSION) sets in CMakeLists.txt.
TEST(CliTest, BothBinariesPrintTheProjectVersion) {
  RunResult client = Cli({"--version"});
  EXPECT_EQ(client.exit_code, 0) << client.err;
  EXPECT_EQ(client.out, "rescueplan " RESCUEPLAN_PROJECT_VERSION "\n");
  RunResult server = client::testing::Run({RESCUEPLAN_SERVER_BINARY, "--version"});
  EXPECT_EQ(server.exit_code, 0) << server.err;
  EXPECT_EQ(server.out, "rescueplan-server " RESCUEPLAN_PROJECT_VERSION "\n");
}

TEST(CliTest, UsageErrorsAreOneLine) {
  RunResult unknown = Cli({"plan", "--no-such-flag"});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_EQ(LineCount(unknown.err), 1) << unknown.err;
  RunResult none = Cli({});
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_EQ(LineCount(none.err), 1) << none.err;
  RunResult bad_cell =
      Cli({"plan", "--local", "--manifest", kManifest, "--start", "2;0", "--goal", "2,6"});
  ExpectOneErrorLine(bad_cell, "plan", "INVALID_ARGUMENT");
  EXPECT_NE(bad_cell.err.find("--start must be ROW,COL"), std::string::npos) << bad_cell.err;
  RunResult no_maps = Cli({"plan", "--local", "--start", "2,0", "--goal", "2,6"});
  ExpectOneErrorLine(no_maps, "plan", "INVALID_ARGUMENT");
  EXPECT_EQ(no_maps.exit_code, 2);
}

// ------------------------------------------------------------------------------------------
// plan --local

TEST(LocalPlanTest, TableShowsHandDerivedFigures) {
  RunResult r = Cli({"plan", "--local", "--manifest", kManifest});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  EXPECT_NE(r.out.find("opt lengths: open 6.00 wall_top 7.66 wall_bottom 7.66"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("clairvoyant bound B 6.83 m"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("start (row 2, col 0)"), std::string::npos);
  EXPECT_NE(r.out.find("strategy fused(1.0)"), std::string::npos) << r.out;
}

TEST(LocalPlanTest, JsonIsAPlanResponseWithLegalPaths) {
  RunResult r = Cli({"plan", "--local", "--manifest", kManifest, "--json", "--baselines"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  pb::PlanResponse p = ParsePlan(r.out);
  ASSERT_EQ(p.hypotheses_size(), 3);
  EXPECT_NEAR(p.hypotheses(0).opt_length(), 6.0, 1e-9);
  EXPECT_NEAR(p.hypotheses(1).opt_length(), kWallOpt, 1e-9);
  EXPECT_NEAR(p.hypotheses(2).opt_length(), kWallOpt, 1e-9);
  EXPECT_NEAR(p.clairvoyant_bound(), kBound, 1e-9);
  EXPECT_EQ(p.start().row(), 2);
  EXPECT_EQ(p.goal().col(), 6);
  // Every obs path runs start -> goal; no plan fixed in advance beats B (algorithms.md §6).
  ASSERT_TRUE(p.primary().has_path());
  for (const auto& h : p.primary().hypotheses()) {
    ASSERT_GE(h.obs_path_size(), 2);
    EXPECT_EQ(h.obs_path(0).col(), 0);
    EXPECT_EQ(h.obs_path(h.obs_path_size() - 1).col(), 6);
    EXPECT_GE(h.obs_length() + 1e-9, h.opt_length());
  }
  EXPECT_GE(p.primary().summary().weighted_length() + 1e-9, kBound);
  EXPECT_GT(p.baselines_size(),
            3);  // fused variants, map1..3, optimistic, pessimistic, exact, auto
}

TEST(LocalPlanTest, CsvHasOneRowPerStrategyAndHypothesis) {
  RunResult r = Cli({"plan", "--local", "--manifest", kManifest, "--csv", "--strategy", "map:2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(LineCount(r.out), 1 + 3) << r.out;
  EXPECT_EQ(r.out.rfind("strategy,has_path,planning_length_m", 0), 0u) << r.out;
  // map2 is traditional A* on wall_top: its planning length is wall_top's optimum.
  EXPECT_NE(r.out.find("\nmap2,true," + std::string("7.656854")), std::string::npos) << r.out;
}

TEST(LocalPlanTest, WorldCoordinatesGiveTheSameCells) {
  // Cell (2, 0) has its centre at x = 0.5, y = 5 - 2 - 0.5 = 2.5 (origin 0, y up); (2, 6) at 6.5.
  RunResult r = Cli({"plan", "--local", "--manifest", kManifest, "--world", "--start", "0.5,2.5",
                     "--goal", "6.5,2.5", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  pb::PlanResponse p = ParsePlan(r.out);
  EXPECT_EQ(p.start().row(), 2);
  EXPECT_EQ(p.start().col(), 0);
  EXPECT_EQ(p.goal().row(), 2);
  EXPECT_EQ(p.goal().col(), 6);
}

TEST(LocalPlanTest, PlannerErrorsAreOneLineWithTheCode) {
  // (0, 3) is blocked in wall_top.
  RunResult blocked =
      Cli({"plan", "--local", "--manifest", kManifest, "--start", "0,3", "--goal", "2,6"});
  ExpectOneErrorLine(blocked, "plan", "FAILED_PRECONDITION");
  EXPECT_EQ(blocked.exit_code, 1);
  RunResult same =
      Cli({"plan", "--local", "--manifest", kManifest, "--start", "2,0", "--goal", "2,0"});
  ExpectOneErrorLine(same, "plan", "INVALID_ARGUMENT");
  RunResult gamma = Cli({"plan", "--local", "--manifest", kManifest, "--gamma", "0.5"});
  ExpectOneErrorLine(gamma, "plan", "INVALID_ARGUMENT");
  EXPECT_NE(gamma.err.find("gamma"), std::string::npos);
  RunResult missing = Cli({"plan", "--local", "--manifest", kSmall + "/nope.json"});
  ExpectOneErrorLine(missing, "plan", "NOT_FOUND");
  EXPECT_NE(missing.err.find("nope.json"), std::string::npos);
}

TEST(LocalPlanTest, MapFlagsWithWeights) {
  RunResult r = Cli({"plan", "--local", "--map", kSmall + "/open.txt", "--weight", "0.5", "--map",
                     kSmall + "/wall_top.txt", "--weight", "0.5", "--start", "2,0", "--goal", "2,6",
                     "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  pb::PlanResponse p = ParsePlan(r.out);
  ASSERT_EQ(p.hypotheses_size(), 2);
  EXPECT_NEAR(p.clairvoyant_bound(), 0.5 * 6 + 0.5 * kWallOpt, 1e-9);
  RunResult bad =
      Cli({"plan", "--local", "--map", kSmall + "/open.txt", "--weight", "0.7", "--map",
           kSmall + "/wall_top.txt", "--weight", "0.5", "--start", "2,0", "--goal", "2,6"});
  ExpectOneErrorLine(bad, "plan", "INVALID_ARGUMENT");
  EXPECT_NE(bad.err.find("sum"), std::string::npos) << bad.err;
}

TEST(LocalPlanTest, FixedLayerIsOredIntoEveryHypothesis) {
  // Two open rooms plus the fixed layer wall_top: both become wall_top, so B = 7.657.
  RunResult r = Cli({"plan", "--local", "--map", kSmall + "/open.txt", "--weight", "0.5", "--map",
                     kSmall + "/open.txt", "--weight", "0.5", "--fixed", kSmall + "/wall_top.txt",
                     "--start", "2,0", "--goal", "2,6", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NEAR(ParsePlan(r.out).clairvoyant_bound(), kWallOpt, 1e-9);
  // With a manifest, --fixed would be ignored: refused instead.
  RunResult both =
      Cli({"plan", "--local", "--manifest", kManifest, "--fixed", kSmall + "/wall_top.txt"});
  ExpectOneErrorLine(both, "plan", "INVALID_ARGUMENT");
  EXPECT_NE(both.err.find("fixed_layer_file"), std::string::npos) << both.err;
}

// ------------------------------------------------------------------------------------------
// evaluate

TEST(EvaluateTest, StraightPathScoresAsDerivedByHand) {
  const std::string dir = TempDir();
  WriteFile(dir + "/path.txt", "# row col\n2 0\n2 1\n2,2\n2 3\n2 4\n2 5\n2 6\n");
  RunResult r = Cli({"evaluate", "--local", "--manifest", kManifest, "--path", dir + "/path.txt"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("L_p 6.00 m"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("L_w 8.00 m   R 33.33 %   G 17.16 %"), std::string::npos) << r.out;
  // JSON form of the same path gives the same figures.
  WriteFile(dir + "/path.json", R"([{"row":2,"col":0},{"row":2,"col":1},{"row":2,"col":2},
    {"row":2,"col":3},{"row":2,"col":4},{"row":2,"col":5},{"row":2,"col":6}])");
  RunResult j =
      Cli({"evaluate", "--local", "--manifest", kManifest, "--path", dir + "/path.json", "--json"});
  ASSERT_EQ(j.exit_code, 0) << j.err;
  pb::EvaluatePathResponse e;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(j.out, &e).ok()) << j.out;
  EXPECT_NEAR(e.evaluation().summary().weighted_length(), 8.0, 1e-9);
  ASSERT_EQ(e.evaluation().hypotheses_size(), 3);
  EXPECT_NEAR(e.evaluation().hypotheses(1).obs_length(), 10.0, 1e-9);
  EXPECT_NEAR(e.evaluation().hypotheses(1).opt_length(), kWallOpt, 1e-9);
  EXPECT_NEAR(e.evaluation().summary().clairvoyant_bound(), kBound, 1e-9);
}

TEST(EvaluateTest, BadPathFilesNameTheLine) {
  const std::string dir = TempDir();
  WriteFile(dir + "/bad.txt", "2 0\n2 x\n");
  RunResult r = Cli({"evaluate", "--local", "--manifest", kManifest, "--path", dir + "/bad.txt"});
  ExpectOneErrorLine(r, "evaluate", "INVALID_ARGUMENT");
  EXPECT_NE(r.err.find("bad.txt:2:"), std::string::npos) << r.err;
  // A jump of two cells is not a move.
  WriteFile(dir + "/jump.txt", "2 0\n2 2\n2 3\n2 4\n2 5\n2 6\n");
  RunResult jump =
      Cli({"evaluate", "--local", "--manifest", kManifest, "--path", dir + "/jump.txt"});
  ExpectOneErrorLine(jump, "evaluate", "INVALID_ARGUMENT");
}

// ------------------------------------------------------------------------------------------
// render

int CountPanels(const std::string& svg) {
  int n = 0;
  for (std::size_t at = svg.find("class=\"panel\""); at != std::string::npos;
       at = svg.find("class=\"panel\"", at + 1))
    ++n;
  return n;
}

bool HaveRsvg() { return std::system("command -v rsvg-convert >/dev/null 2>&1") == 0; }

void ExpectRendersWithRsvg(const std::string& svg_path) {
  if (!HaveRsvg()) {
    std::cout << "[ SKIPPED  ] rsvg-convert is not installed; SVG not checked with a renderer\n";
    return;
  }
  RunResult r = Run({"/bin/sh", "-c", "rsvg-convert -o '" + svg_path + ".png' '" + svg_path + "'"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const std::string png = Slurp(svg_path + ".png");
  ASSERT_GE(png.size(), 8u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
}

TEST(RenderTest, LocalSvgHasOnePanelPerHypothesisAndRenders) {
  const std::string dir = TempDir();
  RunResult r = Cli({"render", "--local", "--manifest", kManifest, "-o", dir + "/plan.svg"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string svg = Slurp(dir + "/plan.svg");
  EXPECT_EQ(CountPanels(svg), 3);
  EXPECT_NE(svg.find("class=\"planning-path\""), std::string::npos);
  EXPECT_NE(svg.find("class=\"obs-path\""), std::string::npos);
  EXPECT_NE(svg.find("class=\"opt-path\""), std::string::npos);
  EXPECT_NE(svg.find("class=\"legend\""), std::string::npos);
  EXPECT_NE(svg.find("wall_top  (w = 0.250)"), std::string::npos);
  ExpectRendersWithRsvg(dir + "/plan.svg");
}

TEST(RenderTest, PngOutput) {
  if (!HaveRsvg()) GTEST_SKIP() << "rsvg-convert is not installed";
  const std::string dir = TempDir();
  RunResult r = Cli({"render", "--local", "--manifest", kManifest, "-o", dir + "/plan.png"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Slurp(dir + "/plan.png").substr(1, 3), "PNG");
}

TEST(RenderTest, MapsOnlyOfALargeMovingAiMap) {
  const std::string dir = TempDir();
  RunResult r = Cli({"render", "--local", "--map", kMovingAi + "/den312d.map", "--weight", "1",
                     "--maps-only", "-o", dir + "/den.svg"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(CountPanels(Slurp(dir + "/den.svg")), 1);
  ExpectRendersWithRsvg(dir + "/den.svg");
}

// ------------------------------------------------------------------------------------------
// scen --local

TEST(ScenTest, Den312dFully) {
  RunResult r = Cli(
      {"scen", "--local", "--quiet", kMovingAi + "/den312d.map", kMovingAi + "/den312d.map.scen"});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find(" 0 mismatches"), std::string::npos) << r.out;
}

TEST(ScenTest, BerlinAndArenaFully) {
  // Berlin's file used sqrt(2) = 1.414213562; its lengths match only through our step counts.
  for (const char* name : {"Berlin_1_256", "arena2"}) {
    const std::string map = kMovingAi + "/" + name + ".map";
    RunResult r = Cli({"scen", "--local", "--quiet", map, map + ".scen"});
    EXPECT_EQ(r.exit_code, 0) << name << "\n" << r.out << r.err;
    EXPECT_NE(r.out.find(" 0 mismatches"), std::string::npos) << name << ": " << r.out;
  }
}

TEST(ScenTest, OtherMapsPartially) {
  for (const char* name : {"random512-10-0", "maze512-1-0", "16room_000"}) {
    const std::string map = kMovingAi + "/" + name + ".map";
    RunResult r =
        Cli({"scen", "--local", "--quiet", "--stride", "97", "--limit", "25", map, map + ".scen"});
    EXPECT_EQ(r.exit_code, 0) << name << "\n" << r.out << r.err;
    EXPECT_NE(r.out.find(" 0 mismatches"), std::string::npos) << name << ": " << r.out;
  }
}

TEST(ScenTest, PrintsFileLengthOursAndVerdict) {
  RunResult r = Cli({"scen", "--local", "--limit", "3", kMovingAi + "/den312d.map",
                     kMovingAi + "/den312d.map.scen"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("verdict"), std::string::npos);
  EXPECT_EQ(LineCount(r.out), 2 + 3 + 1) << r.out;  // header, rule, 3 rows, summary
}

TEST(ScenTest, AWrongLengthIsAMismatch) {
  const std::string dir = TempDir();
  const std::string map = kMovingAi + "/den312d.map";
  // Copy the first rows of the real scen and add 0.01 to one optimal length (printed with 8
  // decimals, so 1e6 units off).
  std::string scen = Slurp(map + ".scen");
  std::vector<std::string> lines;
  std::size_t pos = 0;
  while (pos < scen.size() && lines.size() < 6) {
    std::size_t nl = scen.find('\n', pos);
    if (nl == std::string::npos) nl = scen.size();
    lines.push_back(scen.substr(pos, nl - pos));
    pos = nl + 1;
  }
  ASSERT_GE(lines.size(), 6u);
  std::string& victim = lines[5];
  const std::size_t tab = victim.find_last_of('\t');
  ASSERT_NE(tab, std::string::npos);
  const double length = std::stod(victim.substr(tab + 1));
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.8f", length + 0.01);
  victim = victim.substr(0, tab + 1) + buf;
  std::string text;
  for (const std::string& l : lines) text += l + "\n";
  WriteFile(dir + "/bad.scen", text);
  RunResult r = Cli({"scen", "--local", map, dir + "/bad.scen"});
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
  ExpectOneErrorLine(r, "scen", "MISMATCH");
  EXPECT_NE(r.out.find("MISMATCH"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("1 mismatches"), std::string::npos) << r.out;
}

TEST(ScenTest, BrokenScenFileIsOneLine) {
  const std::string dir = TempDir();
  WriteFile(dir + "/broken.scen", "version 1\n0\tden312d.map\t65\t81\tx\t1\t2\t3\t4.0\n");
  RunResult r = Cli({"scen", "--local", kMovingAi + "/den312d.map", dir + "/broken.scen"});
  ExpectOneErrorLine(r, "scen", "INVALID_ARGUMENT");
  EXPECT_NE(r.err.find("broken.scen"), std::string::npos) << r.err;
}

// ------------------------------------------------------------------------------------------
// Against a real server

TEST_F(ServerTest, HealthServing) {
  RunResult r = Cli({"health", "--address", Address()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "SERVING\n");
  // The address also comes from RESCUEPLAN_ADDRESS.
  RunResult env = Cli({"health"}, {"RESCUEPLAN_ADDRESS=" + Address()});
  EXPECT_EQ(env.exit_code, 0) << env.err;
}

TEST(HealthTest, NoServerIsUnavailable) {
  // Port 1 on loopback: nothing listens there.
  RunResult r = Cli({"health", "--address", "127.0.0.1:1", "--timeout", "2"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_TRUE(r.err.find("rescueplan health: UNAVAILABLE: ") != std::string::npos ||
              r.err.find("rescueplan health: DEADLINE_EXCEEDED: ") != std::string::npos)
      << r.err;
}

TEST_F(ServerTest, UploadPrintsASessionId) {
  const std::string id = Upload();
  EXPECT_TRUE(std::regex_match(id, std::regex("[0-9a-f]{32}"))) << id;
}

TEST_F(ServerTest, ServerPlanEqualsLocalPlan) {
  const std::string id = Upload();
  RunResult remote = Cli({"plan", "--address", Address(), "--session", id, "--start", "2,0",
                          "--goal", "2,6", "--baselines", "--json"});
  ASSERT_EQ(remote.exit_code, 0) << remote.err;
  RunResult local = Cli({"plan", "--local", "--manifest", kManifest, "--baselines", "--json"});
  ASSERT_EQ(local.exit_code, 0) << local.err;
  pb::PlanResponse a = ParsePlan(remote.out), b = ParsePlan(local.out);
  EXPECT_EQ(a.session_id(), id);
  EXPECT_EQ(b.session_id(), "local");
  EXPECT_EQ(a.session_generation(), 1u);
  ClearVolatile(&a);
  ClearVolatile(&b);
  b.set_session_generation(a.session_generation());
  EXPECT_EQ(a.SerializeAsString(), b.SerializeAsString()) << "remote:\n"
                                                          << remote.out << "\nlocal:\n"
                                                          << local.out;
}

TEST_F(ServerTest, PlanUploadsAManifestWhenNoSessionIsGiven) {
  RunResult r = Cli({"plan", "--address", Address(), "--manifest", kManifest});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("clairvoyant bound B 6.83 m"), std::string::npos) << r.out;
}

TEST_F(ServerTest, UploadRosAndMovingAiMapsWithWeights) {
  // A ROS map equal to wall_top (0 black occupied, 254 free), uploaded beside the text map.
  const std::string dir = TempDir();
  std::string pgm = "P2\n7 5\n255\n";
  const char* rows[] = {"...#...", "...#...", "...#...", "...#...", "......."};
  for (const char* row : rows) {
    for (int c = 0; c < 7; ++c)
      pgm += std::string(row[c] == '#' ? "0" : "254") + (c < 6 ? " " : "\n");
  }
  WriteFile(dir + "/wall.pgm", pgm);
  WriteFile(dir + "/wall.yaml",
            "image: wall.pgm\nresolution: 1.0\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n");
  RunResult up =
      Cli({"upload", "--address", Address(), "--map", kSmall + "/open.txt", "--weight", "0.5",
           "--map", dir + "/wall.yaml", "--weight", "0.5", "--name", "open", "--name", "ros_wall"});
  ASSERT_EQ(up.exit_code, 0) << up.err;
  std::string id = up.out.substr(0, up.out.find('\n'));
  RunResult plan = Cli({"plan", "--address", Address(), "--session", id, "--start", "2,0", "--goal",
                        "2,6", "--json"});
  ASSERT_EQ(plan.exit_code, 0) << plan.err;
  pb::PlanResponse p = ParsePlan(plan.out);
  ASSERT_EQ(p.hypotheses_size(), 2);
  EXPECT_EQ(p.hypotheses(1).name(), "ros_wall");
  EXPECT_NEAR(p.hypotheses(1).opt_length(), kWallOpt, 1e-9);
}

TEST_F(ServerTest, ServerErrorsAreOneLineWithTheGrpcCode) {
  RunResult unknown = Cli({"plan", "--address", Address(), "--session",
                           "0123456789abcdef0123456789abcdef", "--start", "2,0", "--goal", "2,6"});
  ExpectOneErrorLine(unknown, "plan", "NOT_FOUND");
  const std::string id = Upload();
  RunResult blocked =
      Cli({"plan", "--address", Address(), "--session", id, "--start", "0,3", "--goal", "2,6"});
  ExpectOneErrorLine(blocked, "plan", "FAILED_PRECONDITION");
  RunResult outside =
      Cli({"plan", "--address", Address(), "--session", id, "--start", "9,9", "--goal", "2,6"});
  ExpectOneErrorLine(outside, "plan", "INVALID_ARGUMENT");
  RunResult bad_upload =
      Cli({"upload", "--address", Address(), "--map", kSmall + "/open.txt", "--weight", "-1"});
  ExpectOneErrorLine(bad_upload, "upload", "INVALID_ARGUMENT");
}

TEST_F(ServerTest, EvaluateOnTheServerMatchesLocal) {
  const std::string id = Upload();
  const std::string dir = TempDir();
  WriteFile(dir + "/path.txt", "2 0\n2 1\n2 2\n2 3\n2 4\n2 5\n2 6\n");
  RunResult r =
      Cli({"evaluate", "--address", Address(), "--session", id, "--path", dir + "/path.txt"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("L_w 8.00 m   R 33.33 %   G 17.16 %"), std::string::npos) << r.out;
  RunResult csv = Cli(
      {"evaluate", "--address", Address(), "--session", id, "--path", dir + "/path.txt", "--csv"});
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  EXPECT_EQ(LineCount(csv.out), 4) << csv.out;
}

TEST_F(ServerTest, RenderFromTheServerSession) {
  const std::string id = Upload();
  const std::string dir = TempDir();
  RunResult r = Cli({"render", "--address", Address(), "--session", id, "--start", "2,0", "--goal",
                     "2,6", "-o", dir + "/server.svg"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string svg = Slurp(dir + "/server.svg");
  EXPECT_EQ(CountPanels(svg), 3);
  ExpectRendersWithRsvg(dir + "/server.svg");
  // A saved plan draws the same panels.
  RunResult json = Cli({"plan", "--address", Address(), "--session", id, "--start", "2,0", "--goal",
                        "2,6", "--json"});
  ASSERT_EQ(json.exit_code, 0);
  WriteFile(dir + "/plan.json", json.out);
  RunResult saved = Cli({"render", "--address", Address(), "--session", id, "--plan-json",
                         dir + "/plan.json", "-o", dir + "/saved.svg"});
  ASSERT_EQ(saved.exit_code, 0) << saved.err;
  EXPECT_EQ(CountPanels(Slurp(dir + "/saved.svg")), 3);
}

TEST_F(ServerTest, ScenOnTheServer) {
  RunResult r = Cli({"scen", "--address", Address(), "--quiet", "--limit", "40", "--stride", "7",
                     kMovingAi + "/den312d.map", kMovingAi + "/den312d.map.scen"});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("40 queries checked (server session"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" 0 mismatches"), std::string::npos) << r.out;
}

TEST_F(ServerTest, LargeMapStreamsInChunks) {
  // 512 x 512 = 262144 cells per hypothesis; two hypotheses stream in several messages. No
  // progress bar when stderr is not a terminal.
  const std::string map = kMovingAi + "/random512-10-0.map";
  RunResult r = Cli({"upload", "--address", Address(), "--map", map, "--weight", "0.5", "--map",
                     map, "--weight", "0.5"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  EXPECT_EQ(LineCount(r.out), 1);
}

TEST_F(ServerTest, ProgressBarOnlyOnATerminal) {
  // util-linux `script` runs the upload on a pseudo-terminal, where the bar must appear.
  if (std::system("command -v script >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "util-linux script is not installed";
  const std::string map = kMovingAi + "/random512-10-0.map";
  const std::string command =
      kBinary + " upload --address " + Address() + " --map '" + map + "' --weight 1";
  RunResult tty = testing::Run({"/usr/bin/script", "-qec", command, "/dev/null"});
  EXPECT_EQ(tty.exit_code, 0) << tty.out << tty.err;
  EXPECT_NE(tty.out.find("] 100% hypothesis 1/1"), std::string::npos) << tty.out;
  // Piped: no bar, only the id.
  RunResult piped = Cli({"upload", "--address", Address(), "--map", map, "--weight", "1"});
  EXPECT_EQ(piped.exit_code, 0) << piped.err;
  EXPECT_EQ(piped.out.find('%'), std::string::npos);
  EXPECT_TRUE(piped.err.empty()) << piped.err;
}

}  // namespace
}  // namespace rescueplan::client
