// Tests of the exact goal fields and their incremental repair (goal_fields.h): from-scratch
// fields against an independent Dijkstra (tests/support/reference_search.h) and the core's
// DistanceField, incremental == from scratch bit for bit on seeded random change sequences,
// BeliefFields repairing only the hypotheses an observation changed, and ExactPlan given these
// fields.
#include "rescueplan/core/goal_fields.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/exact.h"
#include "reference_search.h"
#include "core_builders.h"

namespace rescueplan {
namespace {

Grid RandomGrid(std::mt19937_64& rng, int rows, int cols, int percent) {
  Grid g(rows, cols);
  for (int c = 0; c < rows * cols; ++c) g.SetBlocked(c, int(rng() % 100) < percent);
  return g;
}

std::vector<SearchOptions> AllOptions() {
  std::vector<SearchOptions> out(3);
  out[1].allow_corner_cutting = true;
  out[2].connectivity = Connectivity::kFour;
  return out;
}

bool BitEqual(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(GoalField, MatchesAnIndependentDijkstraAndDistanceField) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 40; ++trial) {
    const Grid g = RandomGrid(rng, 5 + int(rng() % 30), 5 + int(rng() % 30), 25);
    const int goal = int(rng() % g.size());
    for (const SearchOptions& o : AllOptions()) {
      Result<GoalField> f = GoalField::Compute(g, goal, o);
      ASSERT_TRUE(f.ok());
      const std::vector<double> ref = testing::ReferenceDistances(g, goal, o);
      Result<std::vector<double>> core = DistanceField(g, goal, o);
      ASSERT_TRUE(core.ok());
      for (std::size_t c = 0; c < g.size(); ++c) {
        ASSERT_EQ(std::isinf(f->distances()[c]), std::isinf(ref[c])) << trial << " cell " << c;
        if (std::isinf(ref[c])) continue;
        ASSERT_NEAR(f->distances()[c], ref[c], 1e-9) << trial << " cell " << c;
        ASSERT_NEAR(f->distances()[c], (*core)[c], 1e-9) << trial << " cell " << c;
        const StepCount s = f->steps()[c];
        ASSERT_EQ(f->distances()[c], double(s.straight) + double(s.diagonal) * kSqrt2);
      }
    }
  }
}

TEST(GoalField, IncrementalEqualsFromScratchBitForBit) {
  std::mt19937_64 rng(12);
  std::uint64_t relabelled = 0, cells = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const SearchOptions o = AllOptions()[trial % 3];
    Grid g = RandomGrid(rng, 8 + int(rng() % 33), 8 + int(rng() % 33), 20);
    const int goal = int(rng() % g.size());
    Result<GoalField> f = GoalField::Compute(g, goal, o);
    ASSERT_TRUE(f.ok());
    for (int round = 0; round < 25; ++round) {
      // A burst of 1-12 flips, clustered like a sensor sweep, sometimes the goal itself.
      std::vector<int> changed;
      const int centre = int(rng() % g.size());
      const int k = 1 + int(rng() % 12);
      for (int j = 0; j < k; ++j) {
        const int r = std::clamp(centre / g.cols() + int(rng() % 5) - 2, 0, g.rows() - 1);
        const int c = std::clamp(centre % g.cols() + int(rng() % 5) - 2, 0, g.cols() - 1);
        changed.push_back(r * g.cols() + c);
      }
      if (rng() % 20 == 0) changed.push_back(goal);
      for (int c : changed) g.SetBlocked(c, rng() % 2 == 0);  // some "changes" change nothing
      ASSERT_TRUE(f->Update(g, changed).ok());
      Result<GoalField> fresh = GoalField::Compute(g, goal, o);
      ASSERT_TRUE(fresh.ok());
      ASSERT_TRUE(BitEqual(f->distances(), fresh->distances()))
          << "trial " << trial << " round " << round;
      for (std::size_t c = 0; c < g.size(); ++c) {
        ASSERT_EQ(f->steps()[c].straight, fresh->steps()[c].straight);
        ASSERT_EQ(f->steps()[c].diagonal, fresh->steps()[c].diagonal);
      }
      relabelled += f->last_update_relabelled();
      cells += g.size();
    }
  }
  // Local repairs must do less than recomputing (a bug that relabels everything would pass the
  // equality checks above).
  EXPECT_LT(relabelled, cells / 2);
}

TEST(GoalField, UpdateRejectsBadInput) {
  Grid g(4, 4);
  Result<GoalField> f = GoalField::Compute(g, 5, SearchOptions());
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->Update(Grid(4, 5), {1}).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(f->Update(g, {16}).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(GoalField::Compute(g, 16, SearchOptions()).status().code(),
            StatusCode::kInvalidArgument);
}

std::shared_ptr<const MapSet> RandomMaps(std::mt19937_64& rng, int rows, int cols, int n) {
  MapSetInput in;
  in.rows = rows;
  in.cols = cols;
  in.normalise_weights = true;
  const Grid fixed = RandomGrid(rng, rows, cols, 10);
  for (int i = 0; i < n; ++i) {
    Grid g = fixed;
    for (int c = 0; c < rows * cols; ++c)
      if (rng() % 100 < 10) g.SetBlocked(c, true);
    in.hypotheses.push_back({"", 1.0 + double(rng() % 5), g});
  }
  return std::make_shared<const MapSet>(testing::Valid(MapSet::Create(std::move(in))));
}

TEST(BeliefFields, FollowTheBeliefAndRepairOnlyChangedHypotheses) {
  std::mt19937_64 rng(13);
  for (int trial = 0; trial < 12; ++trial) {
    auto maps = RandomMaps(rng, 12 + int(rng() % 20), 12 + int(rng() % 20), 2 + int(rng() % 4));
    Result<Belief> b = Belief::Create(maps, 0.1);
    ASSERT_TRUE(b.ok());
    const Cell goal{int(rng() % maps->rows()), int(rng() % maps->cols())};
    Result<BeliefFields> f = BeliefFields::Create(*b, goal, SearchOptions());
    ASSERT_TRUE(f.ok());
    for (int round = 0; round < 15; ++round) {
      Observation o;
      for (int j = 0; j < 1 + int(rng() % 8); ++j) {
        const Cell c{int(rng() % maps->rows()), int(rng() % maps->cols())};
        (rng() % 3 == 0 ? o.blocked_cells : o.free_cells).push_back(c);
      }
      Result<ObserveResult> r = b->Observe(o);
      if (!r.ok()) continue;  // a random contradiction: rejected, nothing changed
      ASSERT_TRUE(f->Update(*b, r->changes).ok());
      int expect_repaired = 0;
      for (int i = 0; i < maps->size(); ++i) {
        const Grid eff = EffectiveGrid(*b, i);
        ASSERT_EQ(f->grid(i).data(), eff.data());
        Result<GoalField> fresh = GoalField::Compute(eff, f->goal(), SearchOptions());
        ASSERT_TRUE(fresh.ok());
        ASSERT_TRUE(BitEqual(f->field(i).distances(), fresh->distances())) << trial << " " << i;
        bool changed = false;
        for (const CellChange& ch : r->changes) {
          const bool before = ch.before == CellKnowledge::kUnknown
                                  ? maps->grid(i).Blocked(ch.index)
                                  : ch.before == CellKnowledge::kBlocked;
          changed |= before != (ch.after == CellKnowledge::kBlocked);
        }
        expect_repaired += changed;
      }
      EXPECT_EQ(f->last_update_hypotheses(), expect_repaired);
    }
  }
}

TEST(BeliefFields, ExactPlanGivenTheseFieldsMatchesItsOwn) {
  std::mt19937_64 rng(14);
  int compared = 0;
  for (int trial = 0; trial < 40; ++trial) {
    auto maps = RandomMaps(rng, 10 + int(rng() % 12), 10 + int(rng() % 12), 2 + int(rng() % 3));
    const int start = int(rng() % maps->cells()), goal = int(rng() % maps->cells());
    if (start == goal) continue;
    std::vector<std::vector<double>> fields;
    for (int i = 0; i < maps->size(); ++i) {
      Result<GoalField> f = GoalField::Compute(maps->grid(i), goal, SearchOptions());
      ASSERT_TRUE(f.ok());
      fields.push_back(f->distances());
    }
    Result<ExactResult> own = ExactPlan(*maps, start, goal, SearchOptions(), 1'000'000);
    Result<ExactResult> given = ExactPlan(*maps, start, goal, SearchOptions(), 1'000'000, &fields);
    ASSERT_EQ(own.ok(), given.ok()) << own.status().ToString() << given.status().ToString();
    if (!own.ok()) continue;
    ++compared;
    EXPECT_NEAR(own->weighted_length, given->weighted_length, 1e-9) << trial;
  }
  EXPECT_GT(compared, 5);
}

}  // namespace
}  // namespace rescueplan
