// Scenario making: the committed files are what the code regenerates, byte for byte; they load
// and every query is valid; the prior generator keeps its promises; the random generator is the
// published SplitMix64.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "rescueplan/client/experiment/rng.h"
#include "rescueplan/client/experiment/scenarios.h"
#include "experiment_test_util.h"

namespace {

using namespace rescueplan;
using namespace rescueplan::client::experiment;
namespace fs = std::filesystem;

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Rng, IsSplitMix64) {
  // Reference outputs of SplitMix64 seeded with 0 (Vigna's splitmix64.c).
  Rng r(0);
  EXPECT_EQ(r.Next(), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(r.Next(), 0x6E789E6AA1B965F4ull);
}

TEST(Rng, UniformIntStaysInRangeAndCoversIt) {
  Rng r(42);
  std::set<int> seen;
  for (int i = 0; i < 2000; ++i) {
    const int v = r.UniformInt(-3, 4);
    ASSERT_GE(v, -3);
    ASSERT_LE(v, 4);
    seen.insert(v);
  }
  EXPECT_EQ(seen.size(), 8u);
}

// SplitMix64's step written out here from its published definition, apart from rng.h.
std::uint64_t ReferenceSplitMix64(std::uint64_t* state) {
  std::uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

TEST(Rng, ReferenceStepMatchesThePublishedSequence) {
  // The first outputs of Vigna's splitmix64.c seeded with 1234567.
  std::uint64_t state = 1234567;
  EXPECT_EQ(ReferenceSplitMix64(&state), 6457827717110365317ull);
  EXPECT_EQ(ReferenceSplitMix64(&state), 3203168211198807973ull);
  EXPECT_EQ(ReferenceSplitMix64(&state), 9817491932198370423ull);
}

TEST(Rng, DeriveSeedIsTheSecondOutputOfTheMixedSeed) {
  // DeriveSeed(seed, i), as rng.h documents it: SplitMix64 seeded with
  // seed ^ (0xD1B54A32D192ED03 * (i + 1)), first output skipped, second returned. The literal
  // values were computed separately (Python, 64-bit wrap-around arithmetic).
  auto reference = [](std::uint64_t seed, std::uint64_t index) {
    std::uint64_t state = seed ^ (0xD1B54A32D192ED03ull * (index + 1));
    ReferenceSplitMix64(&state);
    return ReferenceSplitMix64(&state);
  };
  EXPECT_EQ(DeriveSeed(9, 5), 13574759509513448755ull);
  EXPECT_EQ(DeriveSeed(1, 0), 9626026794937781409ull);
  EXPECT_EQ(DeriveSeed(1, 1), 17976013367585798959ull);
  EXPECT_EQ(DeriveSeed(0, 0), 8468297219712610898ull);
  for (std::uint64_t seed : {0ull, 7ull, 0xFFFFFFFFFFFFFFFFull})
    for (std::uint64_t index = 0; index < 4; ++index)
      EXPECT_EQ(DeriveSeed(seed, index), reference(seed, index)) << seed << ", " << index;
}

TEST(Scenarios, RegenerationIsByteIdenticalToCommittedFiles) {
  const std::string tmp = testing::TempDir() + "/rescueplan_regen_" + std::to_string(getpid());
  fs::remove_all(tmp);
  std::vector<std::string> written;
  Status s = MakeScenarios(tmp, &written);
  ASSERT_TRUE(s.ok()) << s.ToString();
  const std::string committed = exptest::SourceDir() + "/scenarios";
  std::set<std::string> made;
  for (const std::string& f : written) {
    const std::string rel = fs::relative(f, tmp).string();
    made.insert(rel);
    const std::string want = Slurp(committed + "/" + rel);
    ASSERT_FALSE(want.empty()) << "committed file missing: scenarios/" << rel;
    EXPECT_TRUE(Slurp(f) == want) << "scenarios/" << rel << " differs from what make-scenarios "
                                  << "writes now; regenerate with `rescueplan experiment "
                                  << "make-scenarios --out scenarios` if the change is intended";
  }
  // No stale map files next to the regenerated ones.
  for (const char* set : {"base", "large", "six"})
    for (const auto& e : fs::directory_iterator(committed + "/" + set)) {
      const std::string rel = std::string(set) + "/" + e.path().filename().string();
      if (e.path().extension() == ".map" || e.path().filename() == "manifest.json") {
        EXPECT_TRUE(made.count(rel)) << "stale committed file scenarios/" << rel;
      }
    }
  fs::remove_all(tmp);
}

struct Expected {
  const char* name;
  int side;
  std::vector<double> weights;
  std::vector<std::pair<Cell, Cell>> queries;
};

TEST(Scenarios, CommittedFilesLoadAndEveryQueryIsValid) {
  // Sizes, weights and queries as algorithms.md §9 gives them (0-based cells).
  const std::vector<Expected> expected = {
      {"base", 50, {0.4, 0.3, 0.3}, {{{44, 4}, {5, 48}}, {{44, 48}, {4, 4}}}},
      {"large", 100, {0.4, 0.3, 0.3}, {{{92, 6}, {11, 97}}}},
      {"six", 50, {0.3, 0.25, 0.2, 0.1, 0.1, 0.05}, {{{44, 4}, {5, 48}}}},
  };
  for (const Expected& e : expected) {
    SCOPED_TRACE(e.name);
    Result<Scenario> s = LoadScenario(exptest::SourceDir() + "/scenarios/" + e.name);
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    const MapSet& m = s->maps;
    EXPECT_EQ(m.rows(), e.side);
    EXPECT_EQ(m.cols(), e.side);
    ASSERT_EQ(m.size(), int(e.weights.size()));
    for (int i = 0; i < m.size(); ++i) {
      EXPECT_DOUBLE_EQ(m.weight(i), e.weights[i]);
      EXPECT_EQ(m.hypothesis(i).name, "map" + std::to_string(i + 1));
    }
    // Distinct worlds with both fixed and random obstacles, as the paper's figures show.
    int fixed = 0, random = 0;
    for (std::size_t c = 0; c < m.cells(); ++c) {
      fixed += m.fixed().Blocked(int(c));
      random += m.IsRandomObstacle(int(c));
    }
    EXPECT_GT(fixed, int(m.cells() / 20));
    EXPECT_GT(random, int(m.cells() / 50));
    for (int i = 0; i < m.size(); ++i)
      for (int j = i + 1; j < m.size(); ++j) EXPECT_NE(m.grid(i).data(), m.grid(j).data());
    ASSERT_EQ(s->queries.size(), e.queries.size());
    for (std::size_t q = 0; q < e.queries.size(); ++q) {
      EXPECT_EQ(s->queries[q].start, e.queries[q].first);
      EXPECT_EQ(s->queries[q].goal, e.queries[q].second);
      for (int i = 0; i < m.size(); ++i) {
        const Grid& g = m.grid(i);
        EXPECT_FALSE(g.Blocked(e.queries[q].first.row, e.queries[q].first.col)) << "map " << i;
        EXPECT_FALSE(g.Blocked(e.queries[q].second.row, e.queries[q].second.col)) << "map " << i;
        EXPECT_TRUE(exptest::Reachable(g, e.queries[q].first, e.queries[q].second)) << "map " << i;
      }
    }
    EXPECT_TRUE(CheckQueries(*s).ok());
  }
}

TEST(Scenarios, PriorKeepsFreeZonesFreeAndIsDeterministic) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    PriorParams p;
    p.rows = 30 + int(seed);
    p.cols = 40;
    p.fixed_density = 0.15;
    p.uncertain_density = 0.1;
    p.keep_free = {{3, 3}, {p.rows - 4, 36}};
    p.has_corridor = seed % 2 == 0;
    p.corridor_from = p.keep_free[0];
    p.corridor_to = p.keep_free[1];
    Rng a(seed), b(seed);
    HypothesisPrior x = MakeObstaclePrior(p, a);
    HypothesisPrior y = MakeObstaclePrior(p, b);
    ASSERT_EQ(x.fixed.data(), y.fixed.data());
    ASSERT_EQ(x.obstacles.size(), y.obstacles.size());
    EXPECT_FALSE(x.obstacles.empty());
    std::vector<char> uncertain(std::size_t(p.rows) * p.cols, 0);
    for (std::size_t o = 0; o < x.obstacles.size(); ++o) {
      EXPECT_EQ(x.obstacles[o].cells, y.obstacles[o].cells);
      EXPECT_GE(x.obstacles[o].probability, p.p_min - 0.025 - 1e-12);
      EXPECT_LE(x.obstacles[o].probability, p.p_max + 0.025 + 1e-12);
      for (int c : x.obstacles[o].cells) {
        ASSERT_GE(c, 0);
        ASSERT_LT(c, p.rows * p.cols);
        EXPECT_FALSE(x.fixed.Blocked(c)) << "uncertain cell already fixed";
        uncertain[c] = 1;
      }
    }
    for (const Cell& k : p.keep_free)
      for (int dr = -p.keep_free_radius; dr <= p.keep_free_radius; ++dr)
        for (int dc = -p.keep_free_radius; dc <= p.keep_free_radius; ++dc) {
          const int r = k.row + dr, c = k.col + dc;
          if (r < 0 || c < 0 || r >= p.rows || c >= p.cols) continue;
          EXPECT_FALSE(x.fixed.Blocked(r, c));
          EXPECT_FALSE(uncertain[r * p.cols + c]);
        }
    int fixed = 0;
    for (auto v : x.fixed.data()) fixed += v;
    EXPECT_GE(fixed, int(0.15 * p.rows * p.cols));  // The target is reached on an open grid.
  }
}

}  // namespace
