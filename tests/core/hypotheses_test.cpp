// Tests of the hypothesis generator (algorithms.md §8): the documented draw order against an
// independent SplitMix64 (anchored on the generator's published first output), determinism,
// weights, the fixed / never-present cases, merging when K exceeds the distinct samples, the medoid
// property by brute force at cell level, and the named errors for bad priors.
#include "rescueplan/core/hypotheses.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <set>
#include <vector>

namespace rescueplan {
namespace {

// Reference SplitMix64, written from its definition (Steele, Lea, Flood 2014).
struct RefSplitMix {
  std::uint64_t s;
  std::uint64_t Next() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double U() { return double(Next() >> 11) / 9007199254740992.0; }
};

// A rows x cols prior without a fixed layer or obstacles, for the obstacles a test adds.
HypothesisPrior EmptyPrior(int rows, int cols) {
  HypothesisPrior p;
  p.rows = rows;
  p.cols = cols;
  return p;
}

// A 10 x 12 prior with a fixed wall piece and five obstacles, two of them overlapping and one
// partly on a fixed cell, so the cell-level distance differs from the obstacle-level one.
HypothesisPrior SmallPrior() {
  HypothesisPrior p = EmptyPrior(10, 12);
  p.fixed = Grid(10, 12);
  for (int r = 0; r < 4; ++r) p.fixed.SetBlocked(r, 6, true);
  p.obstacles.push_back({"a", RectangleCells(10, 12, 5, 1, 2, 3), 0.5});
  p.obstacles.push_back({"b", RectangleCells(10, 12, 6, 2, 2, 3), 0.4});  // overlaps a
  p.obstacles.push_back({"c", RectangleCells(10, 12, 2, 5, 3, 3), 0.3});  // covers fixed (2..3, 6)
  p.obstacles.push_back({"d", {118, 119}, 0.6});
  p.obstacles.push_back({"e", RectangleCells(10, 12, 0, 9, 4, 1), 0.2});
  return p;
}

// The map of a sample, built directly from the prior: fixed cells plus every present obstacle.
std::vector<std::uint8_t> SampleMap(const HypothesisPrior& p, const std::vector<std::uint8_t>& s) {
  std::vector<std::uint8_t> m(p.rows * p.cols, 0);
  if (p.fixed.size() != 0)
    for (int c = 0; c < p.rows * p.cols; ++c) m[c] = p.fixed.Blocked(c) ? 1 : 0;
  for (std::size_t j = 0; j < s.size(); ++j)
    if (s[j])
      for (int c : p.obstacles[j].cells) m[c] = 1;
  return m;
}

int CellHamming(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  int d = 0;
  for (std::size_t c = 0; c < a.size(); ++c) d += a[c] != b[c];
  return d;
}

// The maps of a run's samples, in draw order.
std::vector<std::vector<std::uint8_t>> SampleMaps(const HypothesisPrior& p,
                                                  const GeneratorTrace& t) {
  std::vector<std::vector<std::uint8_t>> maps;
  for (const auto& s : t.samples) maps.push_back(SampleMap(p, s));
  return maps;
}

// The samples the run put in hypothesis h's group.
std::vector<int> GroupOf(const GeneratorTrace& t, int h) {
  std::vector<int> group;
  for (int s = 0; s < int(t.hypothesis_of_sample.size()); ++s)
    if (t.hypothesis_of_sample[s] == h) group.push_back(s);
  return group;
}

// The summed cell distance from x to the maps of `group`.
int GroupCost(const std::vector<std::uint8_t>& x, const std::vector<int>& group,
              const std::vector<std::vector<std::uint8_t>>& maps) {
  int sum = 0;
  for (int s : group) sum += CellHamming(x, maps[s]);
  return sum;
}

// At convergence every sample sits with its nearest hypothesis.
void ExpectEverySampleWithItsNearest(const MapSet& m, const GeneratorTrace& t,
                                     const std::vector<std::vector<std::uint8_t>>& maps,
                                     const GeneratorOptions& o) {
  if (t.iterations >= o.max_iterations) return;
  for (std::size_t s = 0; s < maps.size(); ++s) {
    const int own = CellHamming(maps[s], m.grid(t.hypothesis_of_sample[s]).data());
    for (int h = 0; h < m.size(); ++h) EXPECT_LE(own, CellHamming(maps[s], m.grid(h).data()));
  }
}

GeneratorOptions Options(int samples, int clusters, std::uint64_t seed = 1) {
  GeneratorOptions o;
  o.samples = samples;
  o.clusters = clusters;
  o.seed = seed;
  return o;
}

TEST(RectangleCellsTest, RowMajorAndClipped) {
  EXPECT_EQ(RectangleCells(4, 5, 1, 2, 2, 2), (std::vector<int>{7, 8, 12, 13}));
  EXPECT_EQ(RectangleCells(4, 5, -1, 4, 2, 3), (std::vector<int>{4}));
  EXPECT_TRUE(RectangleCells(4, 5, 4, 0, 1, 1).empty());
  EXPECT_TRUE(RectangleCells(4, 5, 0, 0, 0, 3).empty());
}

TEST(GeneratorTest, FirstDrawMatchesPublishedSplitMix64Output) {
  // SplitMix64 seeded with 1234567 first outputs 6457827717110365317 (reference vector), so
  // u_0 = (6457827717110365317 >> 11) * 2^-53 = 0.35008...: present iff p > u_0.
  const double u0 = double(6457827717110365317ULL >> 11) / 9007199254740992.0;
  ASSERT_GT(u0, 0.35);
  ASSERT_LT(u0, 0.36);
  HypothesisPrior p = EmptyPrior(2, 2);
  const GeneratorOptions o = Options(1, 1, 1234567);
  for (double prob : {0.35, 0.36}) {
    p.obstacles = {{"x", {3}, prob}};
    GeneratorTrace t;
    Result<MapSet> m = GenerateHypothesesWithTrace(p, o, &t);
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    ASSERT_EQ(t.samples.size(), 1u);
    EXPECT_EQ(t.samples[0][0], prob > u0 ? 1 : 0) << prob;
    EXPECT_EQ(m->grid(0).Blocked(3), prob > u0) << prob;
  }
}

TEST(GeneratorTest, DrawOrderIsSampleMajorThenObstacle) {
  const HypothesisPrior p = SmallPrior();
  const GeneratorOptions o = Options(57, 3, 99);
  GeneratorTrace t;
  ASSERT_TRUE(GenerateHypothesesWithTrace(p, o, &t).ok());
  RefSplitMix ref{99};
  ASSERT_EQ(t.samples.size(), 57u);
  for (int m = 0; m < 57; ++m)
    for (std::size_t j = 0; j < p.obstacles.size(); ++j)
      EXPECT_EQ(t.samples[m][j], ref.U() < p.obstacles[j].probability ? 1 : 0)
          << "sample " << m << " obstacle " << j;
}

TEST(GeneratorTest, SameSeedSameMapSetOtherSeedOtherSamples) {
  const HypothesisPrior p = SmallPrior();
  GeneratorOptions o = Options(120, 4, 7);
  GeneratorTrace t1, t2, t3;
  Result<MapSet> a = GenerateHypothesesWithTrace(p, o, &t1);
  Result<MapSet> b = GenerateHypothesesWithTrace(p, o, &t2);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->size(), b->size());
  for (int i = 0; i < a->size(); ++i) {
    EXPECT_EQ(a->hypothesis(i).name, b->hypothesis(i).name);
    EXPECT_EQ(a->weight(i), b->weight(i));
    EXPECT_EQ(a->grid(i).data(), b->grid(i).data());
  }
  EXPECT_EQ(t1.samples, t2.samples);
  EXPECT_EQ(t1.hypothesis_of_sample, t2.hypothesis_of_sample);
  o.seed = 8;
  ASSERT_TRUE(GenerateHypothesesWithTrace(p, o, &t3).ok());
  EXPECT_NE(t1.samples, t3.samples);
  // The convenience form gives the same map set.
  o.seed = 7;
  Result<MapSet> c = GenerateHypotheses(p, o);
  ASSERT_TRUE(c.ok());
  ASSERT_EQ(c->size(), a->size());
  for (int i = 0; i < a->size(); ++i) EXPECT_EQ(c->grid(i).data(), a->grid(i).data());
}

TEST(GeneratorTest, WeightsAreGroupSizesOverMAndOrdered) {
  const HypothesisPrior p = SmallPrior();
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    const GeneratorOptions o = Options(90, 3, seed);
    GeneratorTrace t;
    Result<MapSet> m = GenerateHypothesesWithTrace(p, o, &t);
    ASSERT_TRUE(m.ok());
    std::vector<int> sizes(m->size(), 0);
    for (int h : t.hypothesis_of_sample) {
      ASSERT_GE(h, 0);
      ASSERT_LT(h, m->size());
      ++sizes[h];
    }
    double sum = 0;
    for (int i = 0; i < m->size(); ++i) {
      EXPECT_GT(sizes[i], 0) << "empty group kept";
      EXPECT_NEAR(m->weight(i), sizes[i] / 90.0, 1e-15);
      EXPECT_EQ(m->hypothesis(i).name, "map" + std::to_string(i + 1));
      if (i > 0) {
        EXPECT_GE(m->weight(i - 1), m->weight(i));
      }
      sum += m->weight(i);
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
    EXPECT_LE(m->size(), 3);
  }
}

TEST(GeneratorTest, CertainObstacleIsFixedImpossibleOneNeverAppears) {
  HypothesisPrior p = EmptyPrior(6, 6);
  p.obstacles.push_back({"always", RectangleCells(6, 6, 1, 1, 2, 2), 1.0});
  p.obstacles.push_back({"never", RectangleCells(6, 6, 4, 4, 2, 2), 0.0});
  p.obstacles.push_back({"maybe", RectangleCells(6, 6, 0, 4, 2, 2), 0.5});
  const GeneratorOptions o = Options(64, 3);
  Result<MapSet> m = GenerateHypotheses(p, o);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  for (int c : p.obstacles[0].cells) {
    EXPECT_TRUE(m->fixed().Blocked(c));
    for (int i = 0; i < m->size(); ++i) EXPECT_TRUE(m->grid(i).Blocked(c));
  }
  for (int c : p.obstacles[1].cells)
    for (int i = 0; i < m->size(); ++i) EXPECT_FALSE(m->grid(i).Blocked(c));
  // "maybe" splits the 64 samples into its two states: two hypotheses.
  EXPECT_EQ(m->size(), 2);
}

TEST(GeneratorTest, MoreClustersThanDistinctMapsGivesOneHypothesisPerMap) {
  // Two obstacles: at most 4 distinct maps. Obstacle "inside" lies within "outer", so maps
  // {outer} and {outer, inside} are the same at cell level: 3 distinct maps at most.
  HypothesisPrior p = EmptyPrior(5, 5);
  p.obstacles.push_back({"outer", RectangleCells(5, 5, 1, 1, 3, 3), 0.5});
  p.obstacles.push_back({"inside", {12}, 0.5});
  const GeneratorOptions o = Options(200, 10, 5);
  GeneratorTrace t;
  Result<MapSet> m = GenerateHypothesesWithTrace(p, o, &t);
  ASSERT_TRUE(m.ok());
  std::map<std::vector<std::uint8_t>, int> freq;
  for (const auto& s : t.samples) ++freq[SampleMap(p, s)];
  ASSERT_EQ(freq.size(), 3u);  // 200 fair draws hit all three with near certainty
  EXPECT_EQ(t.distinct_maps, 3);
  ASSERT_EQ(m->size(), 3);
  std::set<std::vector<std::uint8_t>> seen;
  for (int i = 0; i < m->size(); ++i) {
    const std::vector<std::uint8_t>& g = m->grid(i).data();
    EXPECT_TRUE(seen.insert(g).second) << "identical medoids not merged";
    ASSERT_EQ(freq.count(g), 1u);
    EXPECT_NEAR(m->weight(i), freq[g] / 200.0, 1e-15);
  }
}

TEST(GeneratorTest, EachHypothesisIsAMedoidOfItsGroup) {
  const HypothesisPrior p = SmallPrior();
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    for (int k : {1, 2, 3, 5}) {
      const GeneratorOptions o = Options(25, k, seed);
      GeneratorTrace t;
      Result<MapSet> m = GenerateHypothesesWithTrace(p, o, &t);
      ASSERT_TRUE(m.ok());
      const std::vector<std::vector<std::uint8_t>> maps = SampleMaps(p, t);
      ASSERT_EQ(maps.size(), 25u);
      ASSERT_EQ(int(t.medoid_sample.size()), m->size());
      for (int h = 0; h < m->size(); ++h) {
        const std::vector<int> group = GroupOf(t, h);
        const int med = t.medoid_sample[h];
        EXPECT_EQ(t.hypothesis_of_sample[med], h);
        EXPECT_EQ(m->grid(h).data(), maps[med]);
        const int mine = GroupCost(m->grid(h).data(), group, maps);
        for (int s : group)
          EXPECT_LE(mine, GroupCost(maps[s], group, maps)) << "seed " << seed << " k " << k;
      }
      ExpectEverySampleWithItsNearest(*m, t, maps, o);
    }
  }
}

// A 30 x 30 prior whose maps span several 64-bit words (about 400 random cells) and, with only
// six obstacles, repeat often (pooled maps with multiplicities above 1).
HypothesisPrior MultiWordPrior() {
  HypothesisPrior p = EmptyPrior(30, 30);
  p.fixed = Grid(30, 30);
  for (int c = 0; c < 30; ++c) p.fixed.SetBlocked(15, c, c % 3 == 0);
  p.obstacles.push_back({"big", RectangleCells(30, 30, 2, 2, 10, 12), 0.5});
  p.obstacles.push_back({"wide", RectangleCells(30, 30, 14, 0, 3, 30), 0.3});  // over fixed
  p.obstacles.push_back({"over", RectangleCells(30, 30, 8, 8, 8, 8), 0.6});    // overlaps big
  p.obstacles.push_back({"tall", RectangleCells(30, 30, 0, 25, 30, 2), 0.2});
  p.obstacles.push_back({"dot", {899}, 0.5});
  p.obstacles.push_back({"low", RectangleCells(30, 30, 20, 3, 6, 9), 0.7});
  return p;
}

TEST(GeneratorTest, MedoidAndNearestRulesHoldOnMultiWordMapsWithRepeats) {
  const HypothesisPrior p = MultiWordPrior();
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    for (int k : {2, 4, 7}) {
      const GeneratorOptions o = Options(300, k, seed);
      GeneratorTrace t;
      Result<MapSet> m = GenerateHypothesesWithTrace(p, o, &t);
      ASSERT_TRUE(m.ok()) << m.status().ToString();
      ASSERT_LT(t.distinct_maps, o.samples);  // maps repeat
      const std::vector<std::vector<std::uint8_t>> maps = SampleMaps(p, t);
      ASSERT_EQ(maps.size(), 300u);
      for (int h = 0; h < m->size(); ++h) {
        const std::vector<int> group = GroupOf(t, h);
        const int med = t.medoid_sample[h];
        ASSERT_EQ(m->grid(h).data(), maps[med]);
        const int mine = GroupCost(maps[med], group, maps);
        // Least summed distance; an equal one only from a member whose first sample is later.
        for (int s : group) {
          if (s < med) {
            EXPECT_LT(mine, GroupCost(maps[s], group, maps))
                << "seed " << seed << " k " << k << " s " << s;
          } else {
            EXPECT_LE(mine, GroupCost(maps[s], group, maps))
                << "seed " << seed << " k " << k << " s " << s;
          }
        }
      }
      ExpectEverySampleWithItsNearest(*m, t, maps, o);
    }
  }
}

TEST(GeneratorTest, MemoryEstimateCoversOneBitPerRandomCellPerSample) {
  const HypothesisPrior p = MultiWordPrior();
  std::int64_t listed = 0;
  for (const UncertainObstacle& o : p.obstacles) listed += std::int64_t(o.cells.size());
  GeneratorOptions o = Options(1000, 5);
  const std::int64_t small = EstimateGeneratorBytes(p, o);
  o.samples = 2000;
  const std::int64_t large = EstimateGeneratorBytes(p, o);
  const std::int64_t cells = 30 * 30;
  // At least the pool's bits and the output's K grids; each extra sample adds its map's bits
  // (rounded up to words) plus a bounded per-map overhead, not a per-sample byte grid.
  EXPECT_GE(small, 1000 * listed / 8 + 5 * cells);
  const std::int64_t per_sample = (large - small) / 1000;
  EXPECT_GE(per_sample, (listed + 63) / 64 * 8);
  EXPECT_LT(per_sample, (listed + 63) / 64 * 8 + 128);
  EXPECT_LT(per_sample, cells);
  o.clusters = 10;
  EXPECT_GT(EstimateGeneratorBytes(p, o), large);  // the output grows with K
}

TEST(GeneratorTest, TwoGroupsSplitOnTheLargeObstacle) {
  // A 20-cell obstacle and a 1-cell one, both fair coins. Splitting the samples by the large one
  // leaves about n/2 differing cells per group; splitting by the small one about 10 n: so the two
  // medoids must differ on the large obstacle, each with about half of the samples.
  HypothesisPrior p = EmptyPrior(8, 8);
  p.obstacles.push_back({"big", RectangleCells(8, 8, 2, 2, 4, 5), 0.5});
  p.obstacles.push_back({"small", {63}, 0.5});
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const GeneratorOptions o = Options(400, 2, seed);
    Result<MapSet> m = GenerateHypotheses(p, o);
    ASSERT_TRUE(m.ok());
    ASSERT_EQ(m->size(), 2);
    const int c = p.obstacles[0].cells[0];
    EXPECT_NE(m->grid(0).Blocked(c), m->grid(1).Blocked(c)) << "seed " << seed;
    EXPECT_NEAR(m->weight(0), 0.5, 0.1) << "seed " << seed;
  }
}

TEST(GeneratorTest, InvalidPriorsNameTheField) {
  auto expect = [](const HypothesisPrior& p, const GeneratorOptions& o, const std::string& part) {
    Result<MapSet> m = GenerateHypotheses(p, o);
    EXPECT_EQ(m.status().code(), StatusCode::kInvalidArgument) << part;
    EXPECT_NE(m.status().message().find(part), std::string::npos) << m.status().ToString();
  };
  const GeneratorOptions o;
  HypothesisPrior p = SmallPrior();
  p.obstacles[1].probability = 1.5;
  expect(p, o, "obstacles[1] (\"b\").probability");
  p.obstacles[1].probability = std::nan("");
  expect(p, o, "obstacles[1]");
  p = SmallPrior();
  p.obstacles[2].probability = -0.1;
  expect(p, o, "obstacles[2]");
  p = SmallPrior();
  p.obstacles[3].cells = {5, 6, 120};
  expect(p, o, "obstacles[3] (\"d\").cells[2]");
  p.obstacles[3].cells = {-1};
  expect(p, o, "cells[0]");
  p.obstacles[3].cells.clear();
  expect(p, o, "obstacles[3] (\"d\").cells is empty");
  p = SmallPrior();
  p.fixed = Grid(9, 12);
  expect(p, o, "prior.fixed");
  p = SmallPrior();
  p.rows = 0;
  expect(p, o, "prior.rows");
  p = SmallPrior();
  GeneratorOptions bad;
  bad.samples = 0;
  expect(p, bad, "samples");
  bad = GeneratorOptions();
  bad.clusters = 0;
  expect(p, bad, "clusters");
  bad.clusters = kMaxHypotheses + 1;
  expect(p, bad, "clusters");
  bad = GeneratorOptions();
  bad.max_iterations = 0;
  expect(p, bad, "max_iterations");
  p.resolution = -1;
  EXPECT_EQ(GenerateHypotheses(p, GeneratorOptions()).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(GeneratorTest, NoFixedLayerAndNoObstacles) {
  const HypothesisPrior p = EmptyPrior(3, 4);
  Result<MapSet> m = GenerateHypotheses(p, GeneratorOptions());
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->size(), 1);
  EXPECT_EQ(m->weight(0), 1.0);
  for (int c = 0; c < 12; ++c) EXPECT_FALSE(m->grid(0).Blocked(c));
}

TEST(GeneratorTest, StopCheckStops) {
  StopCheck cancel = [] { return Status::Cancelled("gone"); };
  EXPECT_EQ(GenerateHypotheses(SmallPrior(), GeneratorOptions(), cancel).status().code(),
            StatusCode::kCancelled);
}

}  // namespace
}  // namespace rescueplan
