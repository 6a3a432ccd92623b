// Tests of the path metrics (algorithms.md §6, paper Formulas 7-10) on paths worked out by hand.
#include "rescueplan/core/metrics.h"
#include "test_numbers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace rescueplan {
namespace {

using testing::kTol;
constexpr int kCols = 10;  // every path below lives on a 10-column grid

Path P(const std::vector<Cell>& cells) {
  Path p;
  for (const Cell& c : cells) p.push_back(c.row * kCols + c.col);
  return p;
}

TEST(TurnStatsTest, StraightAndCollinearDiagonalStepsAreNoTurns) {
  // Collinear diagonals: a = b = (1, 1), |a x b| = 0 exactly, so the angle is exactly 0.
  TurnStats d = ComputeTurnStats(P({{0, 0}, {1, 1}, {2, 2}, {3, 3}}), kCols);
  EXPECT_EQ(d.turns, 0);
  EXPECT_EQ(d.sharp_turns, 0);
  EXPECT_EQ(d.consecutive_turns, 0);
  EXPECT_EQ(d.angle_std, 0.0);
  ASSERT_EQ(d.angles.size(), 2u);  // interior vertices j = 1, 2
  EXPECT_EQ(d.angles[0], 0.0);
  EXPECT_EQ(d.angles[1], 0.0);

  TurnStats s = ComputeTurnStats(P({{2, 0}, {2, 1}, {2, 2}}), kCols);
  EXPECT_EQ(s.turns, 0);
  ASSERT_EQ(s.angles.size(), 1u);

  // Paths of fewer than three cells have no interior vertex.
  EXPECT_TRUE(ComputeTurnStats(P({{0, 0}, {0, 1}}), kCols).angles.empty());
  EXPECT_EQ(ComputeTurnStats(P({{0, 0}}), kCols).turns, 0);
}

TEST(TurnStatsTest, RightAngleIsATurnButNotSharp) {
  // a = (0, 1) east, b = (1, 0) south: a . b = 0 -> 90 degrees.
  TurnStats t = ComputeTurnStats(P({{0, 0}, {0, 1}, {1, 1}}), kCols);
  EXPECT_EQ(t.turns, 1);
  EXPECT_EQ(t.sharp_turns, 0);
  EXPECT_NEAR(t.angles[0], 90.0, kTol);
  EXPECT_EQ(t.angle_std, 0.0);  // T < 2
}

TEST(TurnStatsTest, HundredThirtyFiveDegreesIsASharpTurn) {
  // a = (0, 1), b = (1, -1): a . b = -1, |a x b| = |0 * -1 - 1 * 1| = 1, atan2(1, -1) = 135.
  TurnStats t = ComputeTurnStats(P({{0, 0}, {0, 1}, {1, 0}}), kCols);
  EXPECT_EQ(t.turns, 1);
  EXPECT_EQ(t.sharp_turns, 1);
  EXPECT_NEAR(t.angles[0], 135.0, kTol);
}

TEST(TurnStatsTest, MixedTurnsGiveTZMS) {
  // Directions E (0,1), SE (1,1), NE (-1,1), S (1,0):
  //   v1: E -> SE   = 45;   v2: SE -> NE: dot = -1 + 1 = 0 -> 90;
  //   v3: NE -> S: dot = -1, |cross| = |(-1)(0) - (1)(1)| = 1 -> 135 (sharp).
  // T = 3, Z = 1, S = 2 (v2 and v3 follow turns), mean 90, population variance
  // (45^2 + 0 + 45^2) / 3 = 1350, M = sqrt(1350) = 36.7423461...
  TurnStats t = ComputeTurnStats(P({{0, 0}, {0, 1}, {1, 2}, {0, 3}, {1, 3}}), kCols);
  EXPECT_EQ(t.turns, 3);
  EXPECT_EQ(t.sharp_turns, 1);
  EXPECT_EQ(t.consecutive_turns, 2);
  EXPECT_NEAR(t.angle_std, std::sqrt(1350.0), 1e-9);
  ASSERT_EQ(t.angles.size(), 3u);
  EXPECT_NEAR(t.angles[0], 45.0, kTol);
  EXPECT_NEAR(t.angles[1], 90.0, kTol);
  EXPECT_NEAR(t.angles[2], 135.0, kTol);
}

TEST(TurnStatsTest, TurnsSeparatedByAStraightVertexAreNotConsecutive) {
  // E, SE, SE, E: v1 45, v2 0 (collinear diagonals), v3 45. T = 2, S = 0, M = std(45, 45) = 0.
  TurnStats t = ComputeTurnStats(P({{0, 0}, {0, 1}, {1, 2}, {2, 3}, {2, 4}}), kCols);
  EXPECT_EQ(t.turns, 2);
  EXPECT_EQ(t.consecutive_turns, 0);
  EXPECT_EQ(t.sharp_turns, 0);
  EXPECT_NEAR(t.angle_std, 0.0, kTol);
  EXPECT_EQ(t.angles[1], 0.0);
  // E, SE, S: v1 45, v2 45 -> S = 1.
  TurnStats u = ComputeTurnStats(P({{0, 0}, {0, 1}, {1, 2}, {2, 2}}), kCols);
  EXPECT_EQ(u.turns, 2);
  EXPECT_EQ(u.consecutive_turns, 1);
}

TEST(CevTest, MinMaxNormalisedOverTheSet) {
  // Three paths: (T, Z, M, S) = (1, 0, 0, 0), (3, 1, 10, 2), (5, 1, 20, 1).
  // T' = 0, 0.5, 1;  Z' = 0, 1, 1;  M' = 0, 0.5, 1;  S' = 0, 1, 0.5.
  // CEV = 0.2 T' + 0.3 Z' + 0.2 M' + 0.3 S' = 0; 0.1 + 0.3 + 0.1 + 0.3 = 0.8;
  //       0.2 + 0.3 + 0.2 + 0.15 = 0.85.
  std::vector<TurnStats> set(3);
  set[0].turns = 1;
  set[1].turns = 3, set[1].sharp_turns = 1, set[1].angle_std = 10, set[1].consecutive_turns = 2;
  set[2].turns = 5, set[2].sharp_turns = 1, set[2].angle_std = 20, set[2].consecutive_turns = 1;
  std::vector<double> cev = ComputeCev(set);
  ASSERT_EQ(cev.size(), 3u);
  EXPECT_NEAR(cev[0], 0.0, kTol);
  EXPECT_NEAR(cev[1], 0.8, kTol);
  EXPECT_NEAR(cev[2], 0.85, kTol);
}

TEST(CevTest, ConstantComponentContributesZero) {
  // Z and M equal everywhere: their X' is 0 for all. T' = 0, 1; S' = 1, 0.
  std::vector<TurnStats> set(2);
  set[0].turns = 2, set[0].sharp_turns = 1, set[0].angle_std = 5, set[0].consecutive_turns = 1;
  set[1].turns = 4, set[1].sharp_turns = 1, set[1].angle_std = 5, set[1].consecutive_turns = 0;
  std::vector<double> cev = ComputeCev(set);
  EXPECT_NEAR(cev[0], 0.3, kTol);
  EXPECT_NEAR(cev[1], 0.2, kTol);
  // A single path, or identical paths: every component is constant -> all 0.
  EXPECT_EQ(ComputeCev({set[0]}), std::vector<double>{0.0});
  EXPECT_TRUE(ComputeCev({}).empty());
}

TEST(ClosenessTest, Formula7) {
  // C = 12 - 10 = 2, CP = (1 - 2/10) * 100 = 80.
  Closeness c = ComputeCloseness(12.0, 10.0);
  EXPECT_NEAR(c.c, 2.0, kTol);
  EXPECT_NEAR(c.percent, 80.0, kTol);
  Closeness same = ComputeCloseness(7.5, 7.5);
  EXPECT_NEAR(same.c, 0.0, kTol);
  EXPECT_NEAR(same.percent, 100.0, kTol);
}

TEST(MeanStdTest, PopulationStatistics) {
  // {80, 90, 100}: mean 90, variance (100 + 0 + 100) / 3, std sqrt(200/3) = 8.16496...
  double mean = -1, sd = -1;
  MeanStd({80, 90, 100}, &mean, &sd);
  EXPECT_NEAR(mean, 90.0, kTol);
  EXPECT_NEAR(sd, std::sqrt(200.0 / 3.0), kTol);
  MeanStd({}, &mean, &sd);
  EXPECT_EQ(mean, 0.0);
  EXPECT_EQ(sd, 0.0);
}

TEST(WeightedTest, LwRedundancyBoundAndGap) {
  const std::vector<double> w = {0.5, 0.3, 0.2};
  // L_w = 0.5 * 10 + 0.3 * 12 + 0.2 * 14 = 5 + 3.6 + 2.8 = 11.4.
  const double lw = WeightedLength(w, {10, 12, 14});
  EXPECT_NEAR(lw, 11.4, kTol);
  // R with L(P) = 12: (11.4 - 12) / 12 * 100 = -5 (negative: the obs paths are on average
  // shorter than the planning path, which crosses random obstacles).
  EXPECT_NEAR(Redundancy(lw, 12.0), -5.0, kTol);
  // R with L(P) = 10: (11.4 - 10) / 10 * 100 = 14.
  EXPECT_NEAR(Redundancy(lw, 10.0), 14.0, kTol);
  // B = 0.5 * 10 + 0.3 * 10 + 0.2 * 12 = 10.4; G = (11.4 - 10.4) / 10.4 * 100 = 9.6153846...
  const double b = ClairvoyantBound(w, {10, 10, 12});
  EXPECT_NEAR(b, 10.4, kTol);
  EXPECT_NEAR(ExpectedLengthGap(lw, b), 100.0 / 10.4, kTol);
  EXPECT_NEAR(ExpectedLengthGap(b, b), 0.0, kTol);
  // Sizes that differ are a caller's bug and must not pass as a number.
  EXPECT_TRUE(std::isnan(WeightedLength(w, {1, 2})));
  EXPECT_TRUE(std::isnan(ClairvoyantBound(w, {})));
}

}  // namespace
}  // namespace rescueplan
