// The mission experiment: its scenarios are valid (3-6 hypotheses, both true worlds free and
// connected at start and goal), its results do not depend on the thread count, and a results row
// recomputed here from independently checked missions (legal driven path, lengths and the true
// optimum measured by the test's own code) equals the suite's. Small: 6 scenarios at most.
#include <gtest/gtest.h>

#include <cmath>
#include <queue>

#include "rescueplan/client/experiment/markdown.h"
#include "rescueplan/client/experiment/missions.h"
#include "rescueplan/client/experiment/suite.h"
#include "experiment_test_util.h"

namespace {

using namespace rescueplan;
using namespace rescueplan::client::experiment;

MissionSuiteOptions Small(int threads, int count) {
  MissionSuiteOptions o;
  o.count = count;
  o.seed = 91;
  o.threads = threads;
  o.side = 30;
  o.samples = 40;
  o.radii = {1, 4};
  return o;
}

// Shortest 8-connected path length without corner cutting, by a plain Dijkstra written here.
double TrueOptimum(const Grid& g, Cell s, Cell t) {
  std::vector<double> dist(g.size(), 1e300);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
  dist[s.row * g.cols() + s.col] = 0;
  q.push({0, s.row * g.cols() + s.col});
  while (!q.empty()) {
    auto [d, v] = q.top();
    q.pop();
    if (d > dist[v]) continue;
    const int r = v / g.cols(), c = v % g.cols();
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        if ((!dr && !dc) || !exptest::Legal(g, r, c, dr, dc)) continue;
        const int n = (r + dr) * g.cols() + c + dc;
        const double nd = d + ((dr && dc) ? std::sqrt(2.0) : 1.0);
        if (nd < dist[n] - 1e-12) {
          dist[n] = nd;
          q.push({nd, n});
        }
      }
  }
  return dist[t.row * g.cols() + t.col];
}

TEST(MissionCases, AreValidAndRepeatable) {
  const MissionSuiteOptions o = Small(1, 6);
  for (int i = 0; i < o.count; ++i) {
    Result<MissionCase> a = MakeMissionCase(o, i);
    Result<MissionCase> b = MakeMissionCase(o, i);
    ASSERT_TRUE(a.ok()) << a.status().ToString();
    ASSERT_TRUE(b.ok());
    const MapSet& m = *a->maps;
    EXPECT_EQ(m.rows(), o.side);
    EXPECT_GE(m.size(), 3);
    EXPECT_LE(m.size(), 6);
    EXPECT_EQ(a->start, b->start);
    EXPECT_EQ(a->goal, b->goal);
    for (int t = 0; t < kTruthSourceCount; ++t) {
      EXPECT_EQ(a->truth[t].data(), b->truth[t].data());
      EXPECT_TRUE(exptest::Reachable(a->truth[t], a->start, a->goal)) << "case " << i;
    }
    for (int h = 0; h < m.size(); ++h)
      EXPECT_TRUE(exptest::Reachable(m.grid(h), a->start, a->goal)) << "case " << i << " map " << h;
    EXPECT_EQ(a->truth[kTruthFromHypotheses].data(), m.grid(a->truth_hypothesis).data());
    // The fresh world keeps every fixed obstacle, and fresh_equals says truthfully which
    // hypothesis (if any) it is.
    for (std::size_t c = 0; c < m.cells(); ++c) {
      if (a->prior.fixed.Blocked(int(c))) {
        EXPECT_TRUE(a->truth[kTruthFresh].Blocked(int(c)));
      }
    }
    int equal = -1;
    for (int h = 0; h < m.size() && equal < 0; ++h)
      if (m.grid(h).data() == a->truth[kTruthFresh].data()) equal = h;
    EXPECT_EQ(a->fresh_equals, equal);
  }
}

TEST(MissionSuite, SameResultsForAnyThreadCount) {
  Result<MissionSuiteResult> one = RunMissionSuite(Small(1, 6));
  Result<MissionSuiteResult> three = RunMissionSuite(Small(3, 6));
  ASSERT_TRUE(one.ok()) << one.status().ToString();
  ASSERT_TRUE(three.ok()) << three.status().ToString();
  ASSERT_EQ(one->scenarios.size(), three->scenarios.size());
  for (std::size_t s = 0; s < one->scenarios.size(); ++s) {
    const auto& a = one->scenarios[s].missions;
    const auto& b = three->scenarios[s].missions;
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t k = 0; k < a.size(); ++k) {
      EXPECT_EQ(a[k].excess, b[k].excess) << "scenario " << s << " slot " << k;
      EXPECT_EQ(a[k].steps, b[k].steps);
      EXPECT_EQ(a[k].deaths, b[k].deaths);
      EXPECT_EQ(a[k].replans, b[k].replans);
    }
  }
  EXPECT_EQ(RenderMissionSection(*one, "fig.svg"), RenderMissionSection(*three, "fig.svg"));
}

TEST(MissionSuite, RowRecomputedIndependently) {
  const MissionSuiteOptions o = Small(2, 4);
  Result<MissionSuiteResult> res = RunMissionSuite(o);
  ASSERT_TRUE(res.ok()) << res.status().ToString();
  const auto& variants = MissionVariants();
  ASSERT_EQ(std::string(variants[0].label), "freespace");
  // Fresh truth, radius 4, soft exact (variant 4) against FREESPACE (variant 0).
  const int truth = kTruthFresh, ri = 1, v = 4;
  ASSERT_EQ(std::string(variants[v].label), "exact");
  std::vector<double> excess[2];
  for (int i = 0; i < o.count; ++i) {
    Result<MissionCase> c = MakeMissionCase(o, i);
    ASSERT_TRUE(c.ok());
    const Grid& world = c->truth[truth];
    for (int k = 0; k < 2; ++k) {
      MissionInput in;
      in.maps = c->maps;
      in.truth = world;
      in.start = c->start;
      in.goal = c->goal;
      in.sensor.radius = o.radii[ri];
      in.strategy = variants[k ? v : 0].strategy;
      in.mismatch_factor = variants[k ? v : 0].eps;
      Result<MissionResult> m = SimulateMission(in);
      ASSERT_TRUE(m.ok()) << m.status().ToString();
      ASSERT_TRUE(m->reached_goal);
      ASSERT_TRUE(exptest::PathLegalIn(world, m->driven)) << "scenario " << i;
      EXPECT_EQ(m->driven.front(), world.Index(c->start));
      EXPECT_EQ(m->driven.back(), world.Index(c->goal));
      const double driven = exptest::Length(m->driven, world.cols());
      const double optimum = TrueOptimum(world, c->start, c->goal);
      EXPECT_NEAR(m->driven_length, driven, 1e-9);
      EXPECT_NEAR(m->optimal_length, optimum, 1e-9);
      excess[k].push_back(driven / optimum - 1);
      const MissionOutcome& stored =
          res->scenarios[i].missions[MissionSlot(o, truth, ri, k ? v : 0)];
      EXPECT_NEAR(stored.excess, driven / optimum - 1, 1e-9) << "scenario " << i;
    }
  }
  // The row: mean, median (4 values: halfway between the middle two), wins and losses.
  std::vector<double> sorted = excess[1];
  std::sort(sorted.begin(), sorted.end());
  double mean = 0;
  int wins = 0, losses = 0;
  for (int i = 0; i < o.count; ++i) {
    mean += 100 * excess[1][i] / o.count;
    wins += excess[1][i] < excess[0][i] - 1e-9;
    losses += excess[1][i] > excess[0][i] + 1e-9;
  }
  const MissionRow& row = res->rows[MissionSlot(o, truth, ri, v)];
  EXPECT_EQ(row.missions, o.count);
  EXPECT_EQ(row.reached, o.count);
  EXPECT_NEAR(row.excess.mean, mean, 1e-9);
  EXPECT_NEAR(row.excess.median, 50 * (sorted[1] + sorted[2]), 1e-9);
  EXPECT_EQ(row.wins, wins);
  EXPECT_EQ(row.losses, losses);
  EXPECT_EQ(row.bound_hits, 0);
  // FREESPACE's own row never counts wins or losses against itself.
  EXPECT_EQ(res->rows[MissionSlot(o, truth, ri, 0)].wins, 0);
  EXPECT_EQ(res->rows[MissionSlot(o, truth, ri, 0)].losses, 0);
}

TEST(MissionSuite, SectionAndFigure) {
  const MissionSuiteOptions o = Small(2, 3);
  Result<MissionSuiteResult> res = RunMissionSuite(o);
  ASSERT_TRUE(res.ok()) << res.status().ToString();
  const std::string md = RenderMissionSection(*res, "mission.svg");
  EXPECT_NE(md.find("## Missions"), std::string::npos);
  EXPECT_NE(md.find("![A mission](mission.svg)"), std::string::npos);
  // One table per (truth, radius), each with a row per strategy.
  std::size_t tables = 0;
  for (std::size_t p = md.find("#### Truth"); p != std::string::npos;
       p = md.find("#### Truth", p + 1))
    ++tables;
  EXPECT_EQ(tables, std::size_t(kTruthSourceCount) * o.radii.size());
  const MissionRow& free1 = res->rows[MissionSlot(o, kTruthFresh, 0, 0)];
  EXPECT_NE(md.find("FREESPACE " + Fixed(free1.excess.mean, 1) + " %"), std::string::npos);
  int sc = -1, radius = 0, variant = -1;
  PickFigureMission(*res, &sc, &radius, &variant);
  ASSERT_GE(sc, 0);
  EXPECT_EQ(radius, o.radii[1]);
  Result<std::string> svg = RenderFigureMission(o, sc, radius, variant);
  ASSERT_TRUE(svg.ok()) << svg.status().ToString();
  EXPECT_EQ(svg->rfind("<svg", 0), 0u);
  EXPECT_NE(svg->find("class=\"driven\""), std::string::npos);
  std::size_t deaths = 0;
  for (std::size_t p = svg->find("class=\"death\""); p != std::string::npos;
       p = svg->find("class=\"death\"", p + 1))
    ++deaths;
  EXPECT_EQ(int(deaths),
            res->scenarios[sc].missions[MissionSlot(o, kTruthFresh, 1, variant)].deaths);
}

TEST(MissionSuite, RejectsBadOptions) {
  MissionSuiteOptions o = Small(1, 1);
  o.count = 0;
  EXPECT_EQ(RunMissionSuite(o).status().code(), StatusCode::kInvalidArgument);
  o = Small(1, 1);
  o.radii = {1, 0};
  Result<MissionSuiteResult> r = RunMissionSuite(o);
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("radius"), std::string::npos);
  o = Small(1, 1);
  o.min_hypotheses = 1;
  EXPECT_EQ(RunMissionSuite(o).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
