// The seeded suite: its cases are valid, its results do not depend on the thread count, and its
// counts agree with each other and with a recount from the per-scenario outcomes.
#include <gtest/gtest.h>

#include "rescueplan/client/experiment/suite.h"
#include "experiment_test_util.h"
#include "rescueplan/core/metrics.h"

namespace {

using namespace rescueplan;
using namespace rescueplan::client::experiment;

SuiteOptions Small(int threads) {
  SuiteOptions o;
  o.count = exptest::Sanitized() ? 6 : 20;
  o.seed = 77;
  o.threads = threads;
  o.min_side = 40;
  o.max_side = 80;
  o.samples = 40;
  return o;
}

TEST(GapStats, HandComputed) {
  // Sorted 1, 2, 3, 4: median halfway between 2 and 3; p90 at rank 0.9 * 3 = 2.7 -> 3 + 0.7.
  GapStats g = ComputeGapStats({4, 1, 3, 2});
  EXPECT_EQ(g.n, 4);
  EXPECT_DOUBLE_EQ(g.median, 2.5);
  EXPECT_DOUBLE_EQ(g.mean, 2.5);
  EXPECT_NEAR(g.p90, 3.7, 1e-12);
  EXPECT_EQ(ComputeGapStats({}).n, 0);
}

TEST(SuiteCases, AreValidAndRepeatable) {
  SuiteOptions o = Small(1);
  for (int i = 0; i < (exptest::Sanitized() ? 3 : 8); ++i) {
    Result<SuiteCase> a = MakeSuiteCase(o, i);
    Result<SuiteCase> b = MakeSuiteCase(o, i);
    ASSERT_TRUE(a.ok()) << a.status().ToString();
    ASSERT_TRUE(b.ok());
    const MapSet& m = a->maps;
    EXPECT_GE(m.rows(), o.min_side);
    EXPECT_LE(m.rows(), o.max_side);
    EXPECT_GE(m.size(), 2);
    EXPECT_LE(m.size(), a->requested_hypotheses);
    EXPECT_EQ(a->start, b->start);
    EXPECT_EQ(a->goal, b->goal);
    double wsum = 0;
    for (int h = 0; h < m.size(); ++h) {
      wsum += m.weight(h);
      EXPECT_EQ(m.grid(h).data(), b->maps.grid(h).data());
      EXPECT_FALSE(m.grid(h).Blocked(a->start.row, a->start.col));
      EXPECT_FALSE(m.grid(h).Blocked(a->goal.row, a->goal.col));
      EXPECT_TRUE(exptest::Reachable(m.grid(h), a->start, a->goal)) << "case " << i << " map " << h;
    }
    EXPECT_NEAR(wsum, 1.0, 1e-6);
  }
}

TEST(Suite, SameResultsWhateverTheThreadCount) {
  Result<SuiteResult> one = RunSuite(Small(1));
  Result<SuiteResult> three = RunSuite(Small(3));
  ASSERT_TRUE(one.ok()) << one.status().ToString();
  ASSERT_TRUE(three.ok()) << three.status().ToString();
  ASSERT_EQ(one->scenarios.size(), three->scenarios.size());
  for (std::size_t i = 0; i < one->scenarios.size(); ++i) {
    const SuiteScenarioOutcome& a = one->scenarios[i];
    const SuiteScenarioOutcome& b = three->scenarios[i];
    EXPECT_EQ(a.side, b.side);
    EXPECT_EQ(a.hypotheses, b.hypotheses);
    ASSERT_EQ(a.rules.size(), b.rules.size());
    for (std::size_t r = 0; r < a.rules.size(); ++r) {
      EXPECT_EQ(a.rules[r].has, b.rules[r].has);
      EXPECT_EQ(a.rules[r].lw, b.rules[r].lw) << "scenario " << i;  // Bit for bit.
      EXPECT_EQ(a.rules[r].auto_pick, b.rules[r].auto_pick);
    }
  }
  EXPECT_EQ(RenderSuite(*one), RenderSuite(*three));
}

TEST(Suite, CountsAreConsistent) {
  SuiteOptions o = Small(2);
  Result<SuiteResult> res = RunSuite(o);
  ASSERT_TRUE(res.ok()) << res.status().ToString();
  ASSERT_EQ(res->summaries.size(), 2u);
  for (std::size_t r = 0; r < res->summaries.size(); ++r) {
    const SuiteRuleSummary& s = res->summaries[r];
    SCOPED_TRACE(RepairRuleName(s.rule));
    EXPECT_EQ(s.scenarios, o.count);
    const int planned = s.scenarios - s.plan_failures;
    for (int t = 0; t < 5; ++t) {
      EXPECT_GE(s.no_worse[t], 0);
      EXPECT_LE(s.no_worse[t], s.compared[t]);
      EXPECT_LE(s.compared[t], planned);
    }
    for (int k = 0; k < kSuiteStrategyCount; ++k) EXPECT_EQ(s.gap[k].n + s.no_path[k], planned);
    int picks = 0, picks_no_exact = 0;
    for (int c = 0; c < kPickCategoryCount; ++c) {
      picks += s.auto_picks[c];
      picks_no_exact += s.auto_no_exact_picks[c];
    }
    EXPECT_EQ(picks, planned - s.no_path[kSAuto]);  // Once per scenario with an auto path.
    EXPECT_EQ(picks_no_exact, planned - s.no_path[kSAutoNoExact]);
    EXPECT_EQ(s.auto_no_exact_picks[7], 0);  // Never exact.

    // Recount from the per-scenario outcomes.
    int nw_best = 0, n_best = 0;
    for (const SuiteScenarioOutcome& sc : res->scenarios) {
      const SuiteRuleOutcome& x = sc.rules[r];
      if (!x.error.empty()) continue;
      // B is a lower bound of every strategy's L_w (algorithms.md §6).
      for (int k = 0; k < kSuiteStrategyCount; ++k)
        if (x.has[k]) {
          EXPECT_GE(x.lw[k], x.bound - 1e-9) << SuiteStrategyName(k);
        }
      // Best map k is no worse than the most likely and the average map k.
      EXPECT_LE(x.lw[kSBestMap], x.lw[kSMostLikely] + 1e-12);
      EXPECT_LE(x.lw[kSBestMap], x.lw[kSAverageMap] + 1e-12);
      // Auto picks the least L_w among its candidates.
      if (x.has[kSAuto])
        for (int k :
             {kSFused10, kSFused12, kSFused14, kSBestMap, kSOptimistic, kSPessimistic, kSExact})
          if (x.has[k]) {
            EXPECT_LE(x.lw[kSAuto], x.lw[k] + 1e-9) << SuiteStrategyName(k);
          }
      if (s.rule == RepairRule::kReplan && x.has[kSExact])
        for (int k = 0; k < kSuiteStrategyCount; ++k)
          if (x.has[k]) {
            EXPECT_LE(x.lw[kSExact], x.lw[k] + 1e-6) << SuiteStrategyName(k);
          }
      if (x.has[kSFused10] && x.has[kSBestMap]) {
        ++n_best;
        nw_best += x.lw[kSFused10] <= x.lw[kSBestMap] + 1e-9;
      }
    }
    EXPECT_EQ(s.compared[0], n_best);
    EXPECT_EQ(s.no_worse[0], nw_best);
    if (s.rule == RepairRule::kReplan) {
      EXPECT_EQ(s.exact_beaten, 0);
    }
  }
  const std::string md = RenderSuite(*res);
  EXPECT_NE(md.find("Repair rule: local"), std::string::npos);
  EXPECT_NE(md.find("Repair rule: replan"), std::string::npos);
}

TEST(Suite, RejectsBadOptions) {
  SuiteOptions o = Small(1);
  o.count = 0;
  EXPECT_EQ(RunSuite(o).status().code(), StatusCode::kInvalidArgument);
  o = Small(0);
  EXPECT_EQ(RunSuite(o).status().code(), StatusCode::kInvalidArgument);
  o = Small(1);
  o.max_hypotheses = 65;
  EXPECT_EQ(RunSuite(o).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
