// What the CLI prints and draws: `--json` is canonical proto3 JSON
// (lowerCamelCase, zeros printed), `--map` files name their hypotheses, `reset-belief` drops the
// belief and `render` draws the posterior weights, legends list only what is drawn, lines and
// markers stay visible on a 256 x 256 map, mission labels cover no marker, and long commands show
// progress on a terminal only.
#include <gtest/gtest.h>

#include <cstdlib>
#include <regex>
#include <string>
#include <vector>

#include "cli_fixture.h"
#include "cli_runner.h"
#include "rescueplan/client/common.h"
#include "rescueplan/client/render_mission.h"

namespace rescueplan::client {
namespace {

using testing::Cli;
using testing::kManifest;
using testing::kMovingAi;
using testing::kSmall;
using testing::RunResult;
using testing::Slurp;
using testing::TempDir;
using testing::WriteFile;

// One real rescueplan-server (127.0.0.1:0) for the suite.
class ResetBeliefTest : public testing::CliServerTest {};

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

// Every value of attribute `name` on elements whose tag starts with `tag` (e.g. "<circle").
std::vector<double> Attributes(const std::string& svg, const std::string& tag,
                               const std::string& name) {
  std::vector<double> out;
  const std::regex element(tag + "[^>]*>");
  const std::regex attribute(" " + name + "=\"([0-9.]+)\"");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), element);
       it != std::sregex_iterator(); ++it) {
    const std::string e = it->str();
    std::smatch m;
    if (std::regex_search(e, m, attribute)) out.push_back(std::stod(m[1]));
  }
  return out;
}

// A 256 x 256 text map, all free.
std::string OpenMap256(const std::string& dir) {
  std::string text;
  for (int r = 0; r < 256; ++r) text += std::string(256, '.') + "\n";
  WriteFile(dir + "/open256.txt", text);
  return dir + "/open256.txt";
}

// Runs `command` (a shell line) with stdout and stderr on a pseudo-terminal (util-linux script).
RunResult OnTerminal(const std::string& command) {
  return testing::Run({"/usr/bin/script", "-qec", command, "/dev/null"}, 300);
}

bool HaveScript() { return std::system("command -v script >/dev/null 2>&1") == 0; }

// --- item 3: one JSON ------------------------------------------------------------------------

TEST(CliJsonTest, PlanJsonIsCanonicalProto3) {
  RunResult r = Cli({"plan", "--local", "--manifest", kManifest, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"sessionId\""), std::string::npos) << r.out.substr(0, 400);
  EXPECT_NE(r.out.find("\"clairvoyantBound\""), std::string::npos);
  EXPECT_NE(r.out.find("\"planningPath\""), std::string::npos);
  EXPECT_EQ(r.out.find("\"session_id\""), std::string::npos);
  EXPECT_EQ(r.out.find("\"clairvoyant_bound\""), std::string::npos);
  // Zeros are printed: the first hypothesis has index 0.
  EXPECT_NE(r.out.find("\"index\": 0"), std::string::npos) << r.out.substr(0, 2000);
  EXPECT_NE(r.out.find("\"allowCornerCutting\": false"), std::string::npos);
}

TEST(CliJsonTest, SavedCamelCaseJsonReadsBack) {
  const std::string dir = TempDir();
  RunResult plan = Cli({"plan", "--local", "--manifest", kManifest, "--json"});
  ASSERT_EQ(plan.exit_code, 0) << plan.err;
  WriteFile(dir + "/plan.json", plan.out);
  RunResult eval =
      Cli({"evaluate", "--local", "--manifest", kManifest, "--path", dir + "/plan.json", "--json"});
  EXPECT_EQ(eval.exit_code, 0) << eval.err;
  EXPECT_NE(eval.out.find("\"sessionId\""), std::string::npos);
  RunResult render = Cli({"render", "--local", "--manifest", kManifest, "--plan-json",
                          dir + "/plan.json", "-o", dir + "/p.svg"});
  EXPECT_EQ(render.exit_code, 0) << render.err;
  RunResult sim =
      Cli({"simulate", "--local", "--manifest", kManifest, "--truth", kSmall + "/wall_top.txt",
           "--start", "2,0", "--goal", "2,6", "--strategy", "most-likely", "--json"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  EXPECT_NE(sim.out.find("\"reachedGoal\""), std::string::npos) << sim.out.substr(0, 400);
  WriteFile(dir + "/m.json", sim.out);
  RunResult mission = Cli({"render", "--mission-json", dir + "/m.json", "--truth",
                           kSmall + "/wall_top.txt", "-o", dir + "/m.svg"});
  EXPECT_EQ(mission.exit_code, 0) << mission.err;
}

// --- item 2: names, reset-belief, posterior weights, legend ----------------------------------

TEST(CliNamesTest, MapFilesNameTheirHypotheses) {
  RunResult r =
      Cli({"plan", "--local", "--map", kSmall + "/open.txt", "--weight", "0.5", "--map",
           kSmall + "/wall_top.txt", "--weight", "0.5", "--start", "2,0", "--goal", "2,6"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("opt lengths: open 6.00 wall_top 7.66"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("map1"), std::string::npos) << r.out;
  // --name still wins.
  RunResult named = Cli({"plan", "--local", "--map", kSmall + "/open.txt", "--weight", "1",
                         "--name", "room", "--start", "2,0", "--goal", "2,6"});
  ASSERT_EQ(named.exit_code, 0) << named.err;
  EXPECT_NE(named.out.find("opt lengths: room 6.00"), std::string::npos) << named.out;
}

TEST(CliNamesTest, RepeatedFileNamesAreNumbered) {
  EXPECT_EQ(NamesFromFiles({"a/open.txt", "b/wall.map", "c/open.txt", "noext"}),
            (std::vector<std::string>{"open_1", "wall", "open_2", "noext"}));
}

TEST(RenderLegendTest, ListsOnlyWhatItDraws) {
  const std::string dir = TempDir();
  RunResult maps =
      Cli({"render", "--local", "--manifest", kManifest, "--maps-only", "-o", dir + "/maps.svg"});
  ASSERT_EQ(maps.exit_code, 0) << maps.err;
  const std::string only = Slurp(dir + "/maps.svg");
  // No plan: no start, goal or path entries; the small set has no fixed layer.
  EXPECT_EQ(only.find(">start<"), std::string::npos);
  EXPECT_EQ(only.find(">goal<"), std::string::npos);
  EXPECT_EQ(only.find("obs_path"), std::string::npos);
  EXPECT_EQ(only.find(">fixed obstacle<"), std::string::npos);
  EXPECT_NE(only.find(">random obstacle<"), std::string::npos);

  RunResult plan = Cli({"render", "--local", "--manifest", kManifest, "-o", dir + "/plan.svg"});
  ASSERT_EQ(plan.exit_code, 0) << plan.err;
  const std::string svg = Slurp(dir + "/plan.svg");
  EXPECT_NE(svg.find(">start<"), std::string::npos);
  // One legend entry per drawn obs and opt path.
  EXPECT_EQ(Count(svg, ">obs_path "), Count(svg, "class=\"obs-path\""));
  EXPECT_EQ(Count(svg, ">opt_path "), Count(svg, "class=\"opt-path\""));
  // open's opt path is drawn; a legend never names a path no panel shows.
  EXPECT_GT(Count(svg, "class=\"opt-path\""), 0);
}

TEST_F(ResetBeliefTest, ResetDropsTheBeliefAndRenderShowsPosteriorWeights) {
  const std::string id = Upload();
  ASSERT_FALSE(id.empty());
  // Column 3 of row 0 blocked: wall_top (and wall_bottom? no: it is free there) gains weight.
  RunResult observe = Cli({"observe", "--address", Address(), "--session", id, "--robot", "1,2",
                           "--blocked", "0,3", "--eps", "0", "--json"});
  ASSERT_EQ(observe.exit_code, 0) << observe.err;
  EXPECT_NE(observe.out.find("\"active\": true"), std::string::npos) << observe.out;

  const std::string dir = TempDir();
  RunResult render = Cli({"render", "--address", Address(), "--session", id, "--maps-only", "-o",
                          dir + "/belief.svg"});
  ASSERT_EQ(render.exit_code, 0) << render.err;
  const std::string svg = Slurp(dir + "/belief.svg");
  // eps 0: only wall_top agrees with the blocked cell, so it carries all the weight.
  EXPECT_NE(svg.find("wall_top  (posterior w = 1.000, prior 0.250)"), std::string::npos) << svg;
  EXPECT_NE(svg.find("open  (posterior w = 0.000, prior 0.500)"), std::string::npos);

  RunResult reset = Cli({"reset-belief", "--address", Address(), "--session", id});
  ASSERT_EQ(reset.exit_code, 0) << reset.err;
  EXPECT_NE(reset.out.find("belief reset"), std::string::npos) << reset.out;
  RunResult json =
      Cli({"reset-belief", "--address", Address(), "--session", id, "--eps", "0.2", "--json"});
  ASSERT_EQ(json.exit_code, 0) << json.err;
  EXPECT_NE(json.out.find("\"active\": false"), std::string::npos) << json.out;
  EXPECT_NE(json.out.find("\"mismatchFactor\": 0.2"), std::string::npos) << json.out;

  RunResult prior = Cli(
      {"render", "--address", Address(), "--session", id, "--maps-only", "-o", dir + "/prior.svg"});
  ASSERT_EQ(prior.exit_code, 0) << prior.err;
  const std::string after = Slurp(dir + "/prior.svg");
  EXPECT_EQ(after.find("posterior"), std::string::npos);
  EXPECT_NE(after.find("wall_top  (w = 0.250)"), std::string::npos);

  RunResult missing = Cli(
      {"reset-belief", "--address", Address(), "--session", "0123456789abcdef0123456789abcdef"});
  testing::ExpectOneErrorLine(missing, "reset-belief", "NOT_FOUND");
}

// --- item 7: legible at every size -----------------------------------------------------------

TEST(RenderSizeTest, LinesAndMarkersScaleWithTheMap) {
  const std::string dir = TempDir();
  const std::string map = OpenMap256(dir);
  RunResult r = Cli({"render", "--local", "--map", map, "--weight", "1", "--start", "10,10",
                     "--goal", "240,200", "-o", dir + "/big.svg"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string svg = Slurp(dir + "/big.svg");
  // A 480 px panel: 1.875 px a cell. Lines at least 1.5 px, start and goal at least 5 px radius.
  const std::vector<double> widths = Attributes(svg, "<polyline", "stroke-width");
  ASSERT_FALSE(widths.empty());
  for (double w : widths) EXPECT_GE(w, 1.5) << svg.substr(0, 2000);
  const std::vector<double> radii = Attributes(svg, "<circle", "r");
  ASSERT_GE(radii.size(), 2u);
  for (double rad : radii) EXPECT_GE(rad, 5.0);
}

TEST(RenderSizeTest, MissionLinesAndMarkersScaleWithTheMap) {
  MissionDrawing d;
  d.truth = Grid(256, 256);
  d.start = {10, 10};
  d.goal = {200, 200};
  for (int k = 0; k <= 190; ++k) d.driven.push_back((10 + k) * 256 + 10 + k);
  Result<std::string> svg = RenderMissionSvg(d, 600);
  ASSERT_TRUE(svg.ok()) << svg.status().message();
  for (double w : Attributes(*svg, "<polyline", "stroke-width")) EXPECT_GE(w, 2.0);
  for (double rad : Attributes(*svg, "<circle class=\"start\"", "r")) EXPECT_GE(rad, 6.0);
}

// Label boxes estimated as the renderer does (11 px font, 6.5 px a character).
struct Box {
  double x0, y0, x1, y1;
};
bool Overlap(const Box& a, const Box& b) {
  return a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1;
}

TEST(RenderMissionLabelTest, LabelsCoverNoMarker) {
  MissionDrawing d;
  d.truth = Grid(20, 20);
  d.names = {"wall_top", "wall_bottom", "open"};
  d.start = {10, 10};
  d.goal = {10, 12};
  d.driven = {10 * 20 + 10, 10 * 20 + 11};
  // Three hypotheses die at the start (step 0), one more next to it.
  d.deaths = {{0, 0, {10, 10}, {10, 11}}, {1, 0, {10, 10}, {9, 11}}, {2, 1, {10, 11}, {11, 12}}};
  Result<std::string> svg = RenderMissionSvg(d, 200);
  ASSERT_TRUE(svg.ok()) << svg.status().message();
  const std::regex circle(
      "<circle class=\"(start|goal)\" cx=\"([0-9.]+)\" cy=\"([0-9.]+)\" r=\"([0-9.]+)\"");
  std::vector<Box> markers;
  for (auto it = std::sregex_iterator(svg->begin(), svg->end(), circle);
       it != std::sregex_iterator(); ++it) {
    const double cx = std::stod((*it)[2]), cy = std::stod((*it)[3]), r = std::stod((*it)[4]);
    markers.push_back({cx - r, cy - r, cx + r, cy + r});
  }
  ASSERT_EQ(markers.size(), 2u) << *svg;
  const std::regex label(
      "<text class=\"death-label\" x=\"([0-9.]+)\" y=\"([0-9.]+)\"[^>]*>([^<]*)<");
  std::vector<Box> labels;
  for (auto it = std::sregex_iterator(svg->begin(), svg->end(), label);
       it != std::sregex_iterator(); ++it) {
    const double x = std::stod((*it)[1]), y = std::stod((*it)[2]);
    const double w = 6.5 * double((*it)[3].length());
    labels.push_back({x, y - 9, x + w, y + 1});
  }
  ASSERT_EQ(labels.size(), 3u) << *svg;
  for (const Box& l : labels)
    for (const Box& m : markers) EXPECT_FALSE(Overlap(l, m)) << *svg;
  for (std::size_t i = 0; i < labels.size(); ++i)
    for (std::size_t j = i + 1; j < labels.size(); ++j)
      EXPECT_FALSE(Overlap(labels[i], labels[j])) << *svg;
  // The legend names no kind of mark the figure does not draw.
  MissionDrawing bare;
  bare.truth = Grid(5, 5);
  bare.start = {0, 0};
  bare.goal = {4, 4};
  Result<std::string> plain = RenderMissionSvg(bare, 200);
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->find("hypothesis died"), std::string::npos);
  EXPECT_EQ(plain->find("driven path"), std::string::npos);
}

// --- item 6: progress on a terminal only -----------------------------------------------------

TEST(ProgressTest, ScenShowsProgressOnATerminalOnly) {
  if (!HaveScript()) GTEST_SKIP() << "util-linux script is not installed";
  const std::string map = kMovingAi + "/den312d.map";
  RunResult tty = OnTerminal(testing::kBinary + " scen --local --quiet --limit 50 '" + map + "' '" +
                             map + ".scen'");
  EXPECT_EQ(tty.exit_code, 0) << tty.out << tty.err;
  EXPECT_NE(tty.out.find("scen: 50/50 queries"), std::string::npos) << tty.out;
  RunResult piped = Cli({"scen", "--local", "--quiet", "--limit", "50", map, map + ".scen"});
  EXPECT_EQ(piped.exit_code, 0) << piped.err;
  EXPECT_TRUE(piped.err.empty()) << piped.err;
  EXPECT_EQ(piped.out.find("queries,"), std::string::npos) << piped.out;
}

TEST(ProgressTest, ExperimentSuiteShowsProgressOnATerminalOnly) {
  if (!HaveScript()) GTEST_SKIP() << "util-linux script is not installed";
  const std::string flags =
      " experiment suite --count 2 --seed 3 --min-side 20 --max-side 24 "
      "--samples 10 --threads 1";
  RunResult tty = OnTerminal(testing::kBinary + flags);
  EXPECT_EQ(tty.exit_code, 0) << tty.out << tty.err;
  // The count with the elapsed time (and, before the end, the time left).
  EXPECT_NE(tty.out.find("suite: 2/2 scenarios, "), std::string::npos) << tty.out;
  RunResult piped = Cli({"experiment", "suite", "--count", "2", "--seed", "3", "--min-side", "20",
                         "--max-side", "24", "--samples", "10", "--threads", "1"});
  EXPECT_EQ(piped.exit_code, 0) << piped.err;
  EXPECT_EQ(piped.err.find("scenarios,"), std::string::npos) << piped.err;
  EXPECT_EQ(piped.err.find("suite:"), std::string::npos) << piped.err;
}

}  // namespace
}  // namespace rescueplan::client
