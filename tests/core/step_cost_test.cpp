// The exact cost order of the single-map searches (core/src/step_cost.h): the integer StepKey
// must order costs a + b sqrt(2) exactly as the integer-square comparison StepsLess does, on
// every small pair and on the hardest large pairs (differences that are Pell approximations of
// sqrt(2), where a + b sqrt(2) values nearly coincide), up to the largest counts a Grid allows.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "rescueplan/core/grid.h"
#include "step_cost.h"

namespace rescueplan {
namespace {

using detail::StepKey;
using detail::StepsLess;

// The key order and StepsLess agree on x vs y both ways, and equal keys mean equal pairs.
void ExpectSameOrder(StepCount x, StepCount y) {
  const std::uint64_t kx = StepKey(x.straight, x.diagonal), ky = StepKey(y.straight, y.diagonal);
  ASSERT_EQ(kx < ky, StepsLess(x, y))
      << x.straight << "+" << x.diagonal << "r2 vs " << y.straight << "+" << y.diagonal << "r2";
  ASSERT_EQ(ky < kx, StepsLess(y, x))
      << x.straight << "+" << x.diagonal << "r2 vs " << y.straight << "+" << y.diagonal << "r2";
  ASSERT_EQ(kx == ky, x.straight == y.straight && x.diagonal == y.diagonal);
}

TEST(StepCostTest, KeyOrderIsExactOnAllSmallPairs) {
  std::vector<StepCount> all;
  for (std::uint32_t a = 0; a <= 40; ++a)
    for (std::uint32_t b = 0; b <= 40; ++b) all.push_back({a, b});
  for (const StepCount& x : all)
    for (const StepCount& y : all) ExpectSameOrder(x, y);
}

// p / q from the Pell convergents of sqrt(2) (p^2 - 2 q^2 = +-1): the closest a straight count
// difference p can come to q diagonals. Pairs that differ by (p, -q) or (-p, q), placed at bases
// from 0 up to the largest counts (2^31 - 1), are the cases a rounded comparison gets wrong.
TEST(StepCostTest, KeyOrderIsExactOnNearTiesUpToTheLargestCounts) {
  const std::uint64_t kMax = (std::uint64_t(1) << 31) - 1;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> convergents;  // (p, q)
  for (std::uint64_t p = 1, q = 1; q <= kMax && p <= kMax;) {
    convergents.push_back({p, q});
    const std::uint64_t np = p + 2 * q, nq = p + q;
    p = np;
    q = nq;
  }
  ASSERT_GT(convergents.size(), 20u);  // q reaches past 2^30
  std::mt19937_64 rng(31);
  int checked = 0;
  for (const auto& [p, q] : convergents) {
    for (int k = 0; k < 50; ++k) {
      // Base counts so that both pairs stay within 0 .. kMax.
      const std::uint64_t a0 = (k == 0) ? 0 : (k == 1) ? kMax - p : rng() % (kMax - p + 1);
      const std::uint64_t b0 = (k == 0) ? 0 : (k == 1) ? kMax - q : rng() % (kMax - q + 1);
      const StepCount x{std::uint32_t(a0 + p), std::uint32_t(b0)};
      const StepCount y{std::uint32_t(a0), std::uint32_t(b0 + q)};
      ExpectSameOrder(x, y);
      // And one step either side of the near tie.
      if (a0 + p + 1 <= kMax) ExpectSameOrder({x.straight + 1, x.diagonal}, y);
      if (a0 + p >= 1) ExpectSameOrder({x.straight - 1, x.diagonal}, y);
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(StepCostTest, KeyOrderIsExactOnRandomLargePairs) {
  std::mt19937_64 rng(7);
  const std::uint32_t kMax = (std::uint32_t(1) << 31) - 1;
  for (int k = 0; k < 200000; ++k) {
    const StepCount x{std::uint32_t(rng() % kMax), std::uint32_t(rng() % kMax)};
    // Near x's value: y's diagonal count differs by d, its straight count by about -d sqrt(2).
    const std::int64_t d = std::int64_t(rng() % 2001) - 1000;
    const std::int64_t yb = std::int64_t(x.diagonal) + d;
    const std::int64_t ya =
        std::int64_t(x.straight) - std::int64_t(double(d) * kSqrt2) + std::int64_t(rng() % 3) - 1;
    if (yb < 0 || ya < 0 || yb > kMax || ya > kMax) continue;
    ExpectSameOrder(x, StepCount{std::uint32_t(ya), std::uint32_t(yb)});
  }
}

// A scale for a smaller search orders exactly too, for counts below its bound, including the
// Pell near-ties at the bound.
TEST(StepCostTest, SmallerScalesOrderExactlyWithinTheirBound) {
  std::mt19937_64 rng(3);
  for (std::uint64_t bound : {1u, 2u, 3u, 10u, 100u, 1000u, 100000u, 3000000u}) {
    const detail::StepScale sc = detail::ScaleFor(bound);
    ASSERT_GE(sc.straight, 2 * bound);
    const std::int64_t pell =
        std::int64_t(sc.diagonal * sc.diagonal) - std::int64_t(2 * sc.straight * sc.straight);
    ASSERT_TRUE(pell == 1 || pell == -1) << sc.straight << " " << sc.diagonal;
    auto key = [&](StepCount c) { return c.straight * sc.straight + c.diagonal * sc.diagonal; };
    auto check = [&](StepCount x, StepCount y) {
      ASSERT_EQ(key(x) < key(y), StepsLess(x, y)) << bound;
      ASSERT_EQ(key(x) == key(y), x.straight == y.straight && x.diagonal == y.diagonal);
    };
    for (std::uint64_t p = 1, q = 1; q < bound;) {  // near-ties (p, q) with q below the bound
      for (int k = 0; k < 20; ++k) {
        const std::uint32_t a0 = std::uint32_t(rng() % (2 * bound));
        const std::uint32_t b0 = std::uint32_t(rng() % (bound - q + 1));
        check({a0 + std::uint32_t(p), b0}, {a0, b0 + std::uint32_t(q)});
        check({a0 + std::uint32_t(p) + 1, b0}, {a0, b0 + std::uint32_t(q)});
      }
      const std::uint64_t np = p + 2 * q, nq = p + q;
      p = np;
      q = nq;
    }
    for (int k = 0; k < 20000; ++k) {
      const StepCount x{std::uint32_t(rng() % (3 * bound)), std::uint32_t(rng() % bound)};
      const StepCount y{std::uint32_t(rng() % (3 * bound)), std::uint32_t(rng() % bound)};
      check(x, y);
    }
  }
  EXPECT_EQ(detail::ScaleFor(std::uint64_t(1) << 40).straight, detail::kStraightKey);
}

// A key gives its counts back (DistanceField stores keys and rounds the counts once at the end).
TEST(StepCostTest, KeysGiveTheirCountsBack) {
  std::mt19937_64 rng(11);
  const std::uint32_t kMax = (std::uint32_t(1) << 31) - 1;
  const std::vector<StepCount> edges = {{0, 0}, {1, 0}, {0, 1}, {kMax, 0}, {0, kMax}, {kMax, kMax}};
  for (const StepCount& c : edges) {
    const StepCount back = detail::StepsOfKey(StepKey(c.straight, c.diagonal));
    EXPECT_EQ(back.straight, c.straight);
    EXPECT_EQ(back.diagonal, c.diagonal);
  }
  for (int k = 0; k < 100000; ++k) {
    const StepCount c{std::uint32_t(rng() % kMax), std::uint32_t(rng() % (k % 2 ? kMax : 5000))};
    const StepCount back = detail::StepsOfKey(StepKey(c.straight, c.diagonal));
    ASSERT_EQ(back.straight, c.straight);
    ASSERT_EQ(back.diagonal, c.diagonal);
  }
}

// The keys add exactly (a path's key is its parent's plus the step's), and the octile key is the
// key of algorithms.md §3's (max - min, min) counts, whose one rounding is MoveDistance bit for
// bit.
TEST(StepCostTest, KeysAddAndMatchTheOctileFormula) {
  EXPECT_EQ(StepKey(3, 4) + detail::kStraightKey, StepKey(4, 4));
  EXPECT_EQ(StepKey(3, 4) + detail::kDiagonalKey, StepKey(3, 5));
  for (int dr = -30; dr <= 30; ++dr)
    for (int dc = -30; dc <= 30; ++dc) {
      const std::uint32_t ar = std::uint32_t(std::abs(dr)), ac = std::uint32_t(std::abs(dc));
      const std::uint32_t lo = std::min(ar, ac), hi = std::max(ar, ac);
      EXPECT_EQ(detail::MoveDistanceKey<true>(dr, dc), StepKey(hi - lo, lo));
      EXPECT_EQ(detail::MoveDistanceKey<false>(dr, dc), StepKey(ar + ac, 0));
      EXPECT_EQ(detail::StepsValue({hi - lo, lo}), MoveDistance(dr, dc, Connectivity::kEight));
    }
}

}  // namespace
}  // namespace rescueplan
