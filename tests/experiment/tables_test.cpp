// The paper's tables: rows recomputed independently from the report's paths (lengths, L_w, R,
// turning figures and the 2N-path CEV), and the subcommand run in-process end to end.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "rescueplan/client/experiment/evaluation.h"
#include "rescueplan/client/experiment/experiment_command.h"
#include "rescueplan/client/experiment/markdown.h"
#include "rescueplan/client/experiment/scenarios.h"
#include "rescueplan/client/experiment/tables.h"
#include "experiment_test_util.h"

namespace {

using namespace rescueplan;
using namespace rescueplan::client::experiment;

Scenario Base() {
  Result<Scenario> s = LoadScenario(exptest::SourceDir() + "/scenarios/base");
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return std::move(*s);
}

class TablesTest : public testing::TestWithParam<RepairRule> {};

TEST_P(TablesTest, LengthRowsMatchAnIndependentRecomputation) {
  Scenario s = Base();
  const MapSet& m = s.maps;
  const ScenarioQuery& q = s.queries[0];
  Result<PlanReport> rep = PlanAllStrategies(m, q.start, q.goal, GetParam());
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  const int start = q.start.row * m.cols() + q.start.col;
  const int goal = q.goal.row * m.cols() + q.goal.col;
  double bound = 0;
  for (int i = 0; i < m.size(); ++i) {
    ASSERT_TRUE(exptest::PathLegalIn(m.grid(i), rep->opt_paths[i]));
    bound += m.weight(i) * exptest::Length(rep->opt_paths[i], m.cols());
  }
  EXPECT_NEAR(rep->clairvoyant_bound, bound, 1e-9);
  for (int k = 0; k < m.size(); ++k) {
    LengthComparison lc = ComputeLengthComparison(m, *rep, k);
    ASSERT_TRUE(lc.ok);
    const StrategyResult* results[2] = {FindResult(*rep, StrategyKind::kFused, 0, 1.0),
                                        FindResult(*rep, StrategyKind::kMapK, k)};
    const std::vector<double>* lengths[2] = {&lc.fused_length, &lc.mapk_length};
    const double lw_row[2] = {lc.fused_lw, lc.mapk_lw};
    const double r_row[2] = {lc.fused_r, lc.mapk_r};
    for (int which = 0; which < 2; ++which) {
      const StrategyResult* r = results[which];
      double lw = 0;
      for (int i = 0; i < m.size(); ++i) {
        const Path& obs = r->per_hypothesis[i].obs_path;
        ASSERT_FALSE(obs.empty());
        EXPECT_EQ(obs.front(), start);
        EXPECT_EQ(obs.back(), goal);
        EXPECT_TRUE(exptest::PathLegalIn(m.grid(i), obs)) << "obs_path " << i << " of " << r->label;
        const double len = exptest::Length(obs, m.cols());
        EXPECT_NEAR((*lengths[which])[i], len, 1e-9);
        EXPECT_GE(len, exptest::Length(rep->opt_paths[i], m.cols()) - 1e-9);
        lw += m.weight(i) * len;
      }
      EXPECT_NEAR(lw_row[which], lw, 1e-9);  // Formula 9.
      const double lp = exptest::Length(r->planning_path, m.cols());
      EXPECT_NEAR(r_row[which], (lw - lp) / lp * 100.0, 1e-9);  // Formula 10.
    }
    // map k's own obs_path is its planning path, which is optimal in map k.
    EXPECT_NEAR(lc.mapk_length[k], lc.opt_length[k], 1e-9);
  }
  // The rendered Table 5 carries the same L_w.
  PaperResults pr;
  ScenarioRuns runs;
  runs.scenario = s;
  runs.runs.push_back({q.name, q.start, q.goal, GetParam(), *rep});
  pr.sets.push_back(std::move(runs));
  const std::string md = RenderPaperTables(pr);
  LengthComparison lc0 = ComputeLengthComparison(m, *rep, 0);
  const auto row = md.find("| L_w (Formula 9)");
  ASSERT_NE(row, std::string::npos);
  const std::string line = md.substr(row, md.find('\n', row) - row);
  EXPECT_NE(line.find(Fixed(lc0.fused_lw, 4)), std::string::npos) << line;
  EXPECT_NE(line.find(Fixed(lc0.mapk_lw, 4)), std::string::npos) << line;
  EXPECT_NE(md.find("Table 11"), std::string::npos);
}

TEST_P(TablesTest, CevIsNormalisedOverTheTablesOwnPaths) {
  Scenario s = Base();
  const MapSet& m = s.maps;
  Result<PlanReport> rep = PlanAllStrategies(m, s.queries[0].start, s.queries[0].goal, GetParam());
  ASSERT_TRUE(rep.ok());
  for (int k = 0; k < m.size(); ++k) {
    TurnComparison tc = ComputeTurnComparison(m, *rep, k);
    ASSERT_TRUE(tc.ok);
    std::vector<exptest::Turns> set;
    for (int i = 0; i < m.size(); ++i)
      set.push_back(exptest::TurnFigures(
          FindResult(*rep, StrategyKind::kFused, 0, 1.0)->per_hypothesis[i].obs_path, m.cols()));
    for (int i = 0; i < m.size(); ++i)
      set.push_back(exptest::TurnFigures(
          FindResult(*rep, StrategyKind::kMapK, k)->per_hypothesis[i].obs_path, m.cols()));
    for (int i = 0; i < m.size(); ++i) {
      EXPECT_EQ(tc.fused[i].turns, int(set[i].t));
      EXPECT_EQ(tc.fused[i].sharp_turns, int(set[i].z));
      EXPECT_EQ(tc.fused[i].consecutive_turns, int(set[i].s));
      EXPECT_NEAR(tc.fused[i].angle_std, set[i].m, 1e-6);
      EXPECT_EQ(tc.mapk[i].turns, int(set[m.size() + i].t));
    }
    auto norm = [&](double exptest::Turns::*f, std::size_t j) {
      double lo = 1e300, hi = -1e300;
      for (const auto& t : set) {
        lo = std::min(lo, t.*f);
        hi = std::max(hi, t.*f);
      }
      return hi - lo < 1e-12 ? 0.0 : (set[j].*f - lo) / (hi - lo);
    };
    for (std::size_t j = 0; j < set.size(); ++j) {
      const double cev = 0.2 * norm(&exptest::Turns::t, j) + 0.3 * norm(&exptest::Turns::z, j) +
                         0.2 * norm(&exptest::Turns::m, j) + 0.3 * norm(&exptest::Turns::s, j);
      const double got = j < std::size_t(m.size()) ? tc.fused_cev[j] : tc.mapk_cev[j - m.size()];
      EXPECT_NEAR(got, cev, 1e-6) << "path " << j << " of table for map " << k + 1;
    }
  }
}

TEST_P(TablesTest, AutoWithoutExactIsTheLeastNonExactCandidate) {
  Scenario s = Base();
  Result<PlanReport> rep =
      PlanAllStrategies(s.maps, s.queries[0].start, s.queries[0].goal, GetParam());
  ASSERT_TRUE(rep.ok());
  const StrategyResult* pick = AutoWithoutExact(*rep);
  ASSERT_NE(pick, nullptr);
  EXPECT_NE(pick->spec.kind, StrategyKind::kExact);
  EXPECT_NE(pick->spec.kind, StrategyKind::kAuto);
  for (const StrategyResult* r : AllResults(*rep)) {
    if (!r->status.ok() || r->spec.kind == StrategyKind::kExact ||
        r->spec.kind == StrategyKind::kAuto)
      continue;
    EXPECT_LE(pick->weighted_length, r->weighted_length + 1e-9) << r->label;
  }
  MapBaselines b = SingleMapBaselines(s.maps, *rep);
  ASSERT_TRUE(b.ok);
  EXPECT_EQ(b.most_likely, 0);  // map1 has the paper's largest weight, 0.4.
  double sum = 0;
  for (int k = 0; k < s.maps.size(); ++k) {
    const double lw = FindResult(*rep, StrategyKind::kMapK, k)->weighted_length;
    sum += lw;
    EXPECT_LE(b.best_lw, lw + 1e-12);
  }
  EXPECT_NEAR(b.average_lw, sum / s.maps.size(), 1e-9);
}

INSTANTIATE_TEST_SUITE_P(BothRules, TablesTest,
                         testing::Values(RepairRule::kLocal, RepairRule::kReplan),
                         [](const auto& param_info) {
                           return std::string(RepairRuleName(param_info.param));
                         });

TEST(ExperimentCommand, PaperWritesEveryTable) {
  const std::string out =
      testing::TempDir() + "/rescueplan_paper_" + std::to_string(getpid()) + ".md";
  int code = -1;
  {
    CLI::App app("test");
    rescueplan::client::AddExperimentCommand(app, &code);
    const std::string scen = exptest::SourceDir() + "/scenarios";
    std::vector<std::string> args = {"experiment", "paper", "--scenarios", scen,
                                     "--repair",   "local", "--out",       out};
    std::reverse(args.begin(), args.end());
    app.parse(args);
  }
  EXPECT_EQ(code, 0);
  std::ifstream in(out);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string md = ss.str();
  for (const char* t : {"Table 2", "Table 3", "Table 4", "Table 5", "Table 6", "Table 7", "Table 8",
                        "Table 9", "Table 10", "Table 11", "Table 12", "Large map"})
    EXPECT_NE(md.find(t), std::string::npos) << t;
  EXPECT_EQ(md.find("repair = replan"), std::string::npos);
  std::filesystem::remove(out);
}

TEST(ExperimentCommand, MissingScenariosFailWithOneLineAndExitCodeOne) {
  CLI::App app("test");
  int code = -1;
  rescueplan::client::AddExperimentCommand(app, &code);
  std::vector<std::string> bad = {"experiment", "paper", "--scenarios", "/nonexistent/scenarios"};
  std::reverse(bad.begin(), bad.end());
  testing::internal::CaptureStderr();
  app.parse(bad);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(code, 1);
  EXPECT_THAT(err, testing::ContainsRegex(
                       "rescueplan experiment paper: .*/nonexistent/scenarios/base/manifest.json"));
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

}  // namespace
