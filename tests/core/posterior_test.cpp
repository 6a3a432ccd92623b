// The prior model and its posterior (prior_model.h, posterior.h, algorithms.md §10.14): the
// derived-model rule on hand-built hypotheses, the exact posterior against brute-force
// enumeration of all 2^J worlds, the sampler against enumeration within a stated bound,
// determinism, draws that agree with every observation, and the mixture weights.
#include "rescueplan/core/posterior.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "rescueplan/core/rng.h"

namespace rescueplan {
namespace {

using Presence = std::vector<std::uint8_t>;

Grid GridOf(int rows, int cols, const std::vector<CellIndex>& blocked) {
  Grid g(rows, cols);
  for (CellIndex c : blocked) g.SetBlocked(c, true);
  return g;
}

MapSet Maps(int rows, int cols, const std::vector<std::vector<CellIndex>>& blocked,
            const std::vector<double>& weights) {
  MapSetInput in;
  in.rows = rows;
  in.cols = cols;
  for (std::size_t i = 0; i < blocked.size(); ++i)
    in.hypotheses.push_back(
        {"h" + std::to_string(i + 1), weights[i], GridOf(rows, cols, blocked[i])});
  Result<MapSet> m = MapSet::Create(std::move(in));
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  return std::move(*m);
}

// A random model on a rows x cols grid: J obstacles of 1-4 random cells (overlaps likely),
// probabilities in [0.05, 0.95] with, when `extremes`, some exactly 0 or 1; fixed cells with
// probability 0.1.
std::shared_ptr<const PriorModel> RandomModel(SplitMix64& rng, int rows, int cols, int J,
                                              bool extremes) {
  HypothesisPrior prior;
  prior.rows = rows;
  prior.cols = cols;
  prior.fixed = Grid(rows, cols);
  const int cells = rows * cols;
  for (int c = 0; c < cells; ++c)
    if (rng.Uniform() < 0.1) prior.fixed.SetBlocked(c, true);
  for (int j = 0; j < J; ++j) {
    UncertainObstacle o;
    const int n = 1 + int(rng.Below(4));
    for (int k = 0; k < n; ++k) o.cells.push_back(CellIndex(rng.Below(std::uint64_t(cells))));
    o.probability = 0.05 + 0.9 * rng.Uniform();
    if (extremes && rng.Uniform() < 0.1) o.probability = rng.Uniform() < 0.5 ? 0.0 : 1.0;
    prior.obstacles.push_back(o);
  }
  Result<PriorModel> m = PriorModel::Create(std::move(prior));
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  return std::make_shared<const PriorModel>(std::move(*m));
}

Presence DrawPrior(const PriorModel& m, SplitMix64& rng) {
  Presence x(std::size_t(m.obstacle_count()));
  for (int j = 0; j < m.obstacle_count(); ++j) x[j] = rng.Uniform() < m.probability(j) ? 1 : 0;
  return x;
}

// Each cell of `truth` observed with probability `fraction`, in a shuffled order.
std::vector<CellObservation> Observe(const Grid& truth, double fraction, SplitMix64& rng) {
  std::vector<CellObservation> obs;
  for (CellIndex c = 0; c < CellIndex(truth.size()); ++c)
    if (rng.Uniform() < fraction) obs.push_back({c, truth.Blocked(c)});
  for (std::size_t k = obs.size(); k > 1; --k) std::swap(obs[k - 1], obs[rng.Below(k)]);
  return obs;
}

bool Agrees(const Grid& g, const std::vector<CellObservation>& obs) {
  for (const CellObservation& o : obs)
    if (g.Blocked(o.cell) != o.blocked) return false;
  return true;
}

struct Brute {
  std::vector<double> marginals;
  double evidence = 0;
};

// All 2^J worlds: prior weight, kept when the world agrees with every observation.
Brute BruteForce(const PriorModel& m, const std::vector<CellObservation>& obs) {
  const int J = m.obstacle_count();
  Brute b;
  b.marginals.assign(std::size_t(J), 0.0);
  Presence x(static_cast<std::size_t>(J));
  for (std::uint32_t s = 0; s < (1u << J); ++s) {
    double w = 1;
    for (int j = 0; j < J; ++j) {
      x[j] = (s >> j) & 1;
      w *= x[j] ? m.probability(j) : 1 - m.probability(j);
    }
    if (w == 0 || !Agrees(m.WorldGrid(x), obs)) continue;
    b.evidence += w;
    for (int j = 0; j < J; ++j)
      if (x[j]) b.marginals[j] += w;
  }
  for (double& v : b.marginals) v /= b.evidence;
  return b;
}

std::vector<double> DrawMarginals(const std::vector<Presence>& draws, int J) {
  std::vector<double> f(std::size_t(J), 0.0);
  for (const Presence& x : draws)
    for (int j = 0; j < J; ++j) f[j] += x[j];
  for (double& v : f) v /= double(draws.size());
  return f;
}

TEST(PriorModelTest, DerivedPerCellRule) {
  // 3 x 3; cell 0 blocked in all (fixed); 4 in h1, h2 (0.8); 5 in h2, h3 (0.5); 8 in h1 (0.5).
  const MapSet maps = Maps(3, 3, {{0, 4, 8}, {0, 4, 5}, {0, 5}}, {0.5, 0.3, 0.2});
  Result<PriorModel> m = PriorModel::FromHypotheses(maps);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_TRUE(m->IsFixed(0));
  for (CellIndex c = 1; c < 9; ++c) EXPECT_FALSE(m->IsFixed(c)) << c;
  ASSERT_EQ(m->obstacle_count(), 3);
  const std::vector<CellIndex> cell = {4, 5, 8};
  const std::vector<double> p = {0.8, 0.5, 0.5};
  const std::vector<std::string> name = {"r1c1", "r1c2", "r2c2"};
  for (int j = 0; j < 3; ++j) {
    ASSERT_EQ(m->obstacle(j).cells, std::vector<CellIndex>{cell[j]});
    EXPECT_NEAR(m->probability(j), p[j], 1e-15);
    EXPECT_EQ(m->obstacle(j).name, name[j]);
    ASSERT_EQ(m->Covering(cell[j]).size(), 1u);
    EXPECT_EQ(m->Covering(cell[j])[0], j);
  }
  EXPECT_TRUE(m->Covering(1).empty());
  EXPECT_TRUE(m->Covering(0).empty());
}

TEST(PriorModelTest, DerivedConnectedSameMaskRule) {
  // 4 x 4: h1 (0.6) blocks 5, 6 (side by side) and 10 (diagonal to 5... and below 6) and 15;
  // h2 (0.4) blocks 15 and 3. 5, 6, 10 share mask {h1} and are 8-connected: one obstacle; 15 is
  // in both (fixed); 3 alone (mask {h2}).
  const MapSet maps = Maps(4, 4, {{5, 6, 10, 15}, {15, 3}}, {0.6, 0.4});
  DeriveOptions o;
  o.rule = DeriveRule::kConnectedSameMask;
  Result<PriorModel> m = PriorModel::FromHypotheses(maps, o);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_TRUE(m->IsFixed(15));
  ASSERT_EQ(m->obstacle_count(), 2);
  EXPECT_EQ(m->obstacle(0).cells, std::vector<CellIndex>{3});
  EXPECT_NEAR(m->probability(0), 0.4, 1e-15);
  EXPECT_EQ(m->obstacle(1).cells, (std::vector<CellIndex>{5, 6, 10}));
  EXPECT_NEAR(m->probability(1), 0.6, 1e-15);
  EXPECT_EQ(m->obstacle(1).name, "r1c1");
  // Per cell: four one-cell obstacles.
  Result<PriorModel> per_cell = PriorModel::FromHypotheses(maps);
  ASSERT_TRUE(per_cell.ok());
  EXPECT_EQ(per_cell->obstacle_count(), 4);
}

TEST(PriorModelTest, RejectsBadPriors) {
  HypothesisPrior p;
  p.rows = 2;
  p.cols = 2;
  p.obstacles.push_back({"a", {4}, 0.5});
  EXPECT_EQ(PriorModel::Create(p).status().code(), StatusCode::kInvalidArgument);
  p.obstacles[0] = {"a", {1}, 1.5};
  EXPECT_EQ(PriorModel::Create(p).status().code(), StatusCode::kInvalidArgument);
  p.obstacles[0] = {"a", {}, 0.5};
  EXPECT_EQ(PriorModel::Create(p).status().code(), StatusCode::kInvalidArgument);
  p.obstacles[0] = {"a", {1, 1, 0}, 0.5};  // repeats are covered once
  Result<PriorModel> m = PriorModel::Create(p);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->obstacle_cells(0).size(), 2u);
}

// The exact posterior (every component enumerated) equals brute force on 300 random models of
// up to 14 obstacles on 6 x 6 grids, probabilities 0 and 1 included, observations of a world
// drawn from the model.
TEST(PosteriorTest, ExactMatchesBruteForce) {
  SplitMix64 rng(2026);
  int checked = 0, coupled = 0, compared = 0, largest = 0;
  for (int t = 0; t < 300; ++t) {
    const int J = 2 + int(rng.Below(13));
    auto model = RandomModel(rng, 6, 6, J, true);
    const Grid truth = model->WorldGrid(DrawPrior(*model, rng));
    const std::vector<CellObservation> obs = Observe(truth, 0.2 + 0.6 * rng.Uniform(), rng);
    Result<Posterior> post = Posterior::Create(model, obs);
    ASSERT_TRUE(post.ok()) << post.status().ToString();
    ASSERT_EQ(post->unexplained(), 0);
    ASSERT_EQ(post->sampled_components(), 0);
    ASSERT_TRUE(post->evidence_exact());
    const Brute b = BruteForce(*model, obs);
    for (int j = 0; j < J; ++j) EXPECT_NEAR(post->marginals()[j], b.marginals[j], 1e-12) << t;
    compared += J;
    largest = std::max(largest, post->largest_component());
    EXPECT_NEAR(post->log_evidence(), std::log(b.evidence), 1e-12) << t;
    ++checked;
    if (post->largest_component() >= 2) ++coupled;
  }
  std::printf("models %d, coupled %d, marginals compared %d, largest component %d\n", checked,
              coupled, compared, largest);
  EXPECT_EQ(checked, 300);
  EXPECT_GE(coupled, 50);  // the blocked-cell coupling is exercised, not only factorised cases
}

// Exact draws: marginals of 20000 independent draws within 0.02 of the exact ones (the
// standard deviation is at most 0.5 / sqrt(20000) = 0.0035, so the bound is 5.7 sigma).
TEST(PosteriorTest, ExactDrawsMatchMarginals) {
  SplitMix64 rng(7);
  for (int t = 0; t < 20; ++t) {
    auto model = RandomModel(rng, 5, 5, 10, false);
    const Grid truth = model->WorldGrid(DrawPrior(*model, rng));
    const auto obs = Observe(truth, 0.6, rng);
    Result<Posterior> post = Posterior::Create(model, obs);
    ASSERT_TRUE(post.ok());
    auto draws = post->DrawPresence(20000, 100 + t);
    ASSERT_TRUE(draws.ok());
    const auto f = DrawMarginals(*draws, model->obstacle_count());
    for (int j = 0; j < model->obstacle_count(); ++j)
      EXPECT_NEAR(f[j], post->marginals()[j], 0.02) << t << " " << j;
  }
}

// The sampler (max_exact_obstacles = 0 sends every coupled component to it) against
// enumeration on 60 random models of 8-12 obstacles on 4 x 4 grids:
// - Create's Rao-Blackwellised Gibbs marginals (20000 sweeps after 200 burn-in) within 0.01;
// - the marginals of 20000 draws (thinning 5 sweeps) within 0.02 (5.7 sigma for independent
//   draws; the thinning makes them close to independent on components this small);
// - the importance-sampling evidence (20000 particles) within 5 % of the exact one.
TEST(PosteriorTest, SamplerMatchesEnumeration) {
  SplitMix64 rng(11);
  PosteriorOptions o;
  o.max_exact_obstacles = 0;
  o.marginal_sweeps = 20000;
  o.gibbs_thinning_sweeps = 5;
  o.evidence_particles = 20000;
  int sampled = 0;
  int largest = 0;
  double max_rb = 0, max_draw = 0, max_z = 0;
  for (int t = 0; t < 60; ++t) {
    auto model = RandomModel(rng, 4, 4, 8 + int(rng.Below(5)), false);
    const Grid truth = model->WorldGrid(DrawPrior(*model, rng));
    const auto obs = Observe(truth, 0.8, rng);
    Result<Posterior> post = Posterior::Create(model, obs, o);
    ASSERT_TRUE(post.ok());
    sampled += post->sampled_components();
    largest = std::max(largest, post->largest_component());
    const Brute b = BruteForce(*model, obs);
    const int J = model->obstacle_count();
    for (int j = 0; j < J; ++j) {
      EXPECT_NEAR(post->marginals()[j], b.marginals[j], 0.01) << t;
      max_rb = std::max(max_rb, std::abs(post->marginals()[j] - b.marginals[j]));
    }
    const double ratio = std::exp(post->log_evidence() - std::log(b.evidence));
    EXPECT_NEAR(ratio, 1.0, 0.05) << t;
    max_z = std::max(max_z, std::abs(ratio - 1));
    auto draws = post->DrawPresence(20000, 5 + t);
    ASSERT_TRUE(draws.ok());
    const auto f = DrawMarginals(*draws, J);
    for (int j = 0; j < J; ++j) {
      EXPECT_NEAR(f[j], b.marginals[j], 0.02) << t << " " << j;
      max_draw = std::max(max_draw, std::abs(f[j] - b.marginals[j]));
    }
  }
  std::printf(
      "sampled components: %d, largest %d obstacles; max error: marginals %.4f, draws "
      "%.4f, evidence ratio %.4f\n",
      sampled, largest, max_rb, max_draw, max_z);
  EXPECT_GE(sampled, 40);
  EXPECT_GE(largest, 5);
}

// A chain of n obstacles (obstacle j covers cells j and j + 1 of a 1 x (n + 1) grid, cells
// 1 .. n-1 seen blocked: one component of n obstacles, clauses {j-1, j}) with probabilities
// 0.2 .. 0.6. n = 20 is enumerated by default, n = 22 goes to the sampler; both are checked
// against a bitmask enumeration of the 2^n states (the sampler with its default options:
// marginals within 0.02, evidence within 10 %).
TEST(PosteriorTest, ComponentSizeBoundary) {
  for (int n : {20, 22}) {
    HypothesisPrior prior;
    prior.rows = 1;
    prior.cols = n + 1;
    for (int j = 0; j < n; ++j) prior.obstacles.push_back({"", {j, j + 1}, 0.2 + 0.4 * j / n});
    auto model = std::make_shared<const PriorModel>(*PriorModel::Create(prior));
    std::vector<CellObservation> obs;
    for (int c = 1; c < n; ++c) obs.push_back({c, true});
    Result<Posterior> post = Posterior::Create(model, obs);
    ASSERT_TRUE(post.ok());
    EXPECT_EQ(post->largest_component(), n);
    EXPECT_EQ(post->sampled_components(), n > 20 ? 1 : 0);
    std::vector<double> marg(std::size_t(n), 0.0);
    double z = 0;
    for (std::uint32_t x = 0; x < (1u << n); ++x) {
      if ((x | (x >> 1)) % (1u << (n - 1)) != (1u << (n - 1)) - 1) continue;  // adjacent pair
      double w = 1;
      for (int j = 0; j < n; ++j)
        w *= (x >> j) & 1 ? model->probability(j) : 1 - model->probability(j);
      z += w;
      for (int j = 0; j < n; ++j)
        if ((x >> j) & 1) marg[j] += w;
    }
    const double tol = n > 20 ? 0.02 : 1e-12;
    for (int j = 0; j < n; ++j)
      EXPECT_NEAR(post->marginals()[j], marg[j] / z, tol) << n << " " << j;
    EXPECT_NEAR(std::exp(post->log_evidence() - std::log(z)), 1.0, n > 20 ? 0.1 : 1e-12) << n;
    auto draws = post->DrawPresence(64, 9);
    ASSERT_TRUE(draws.ok());
    for (const Presence& x : *draws) EXPECT_TRUE(Agrees(model->WorldGrid(x), obs));
  }
}

// The joint distribution, not only the marginals: three obstacles over two blocked cells
// ({0, 1} and {1, 2} must each hold one present obstacle). Every one of the 5 feasible states'
// frequency in 40000 draws is within 0.012 of its exact probability (sd <= 0.0025: 4.8 sigma),
// for the exact and the Gibbs path.
TEST(PosteriorTest, JointDistributionOfDraws) {
  HypothesisPrior prior;
  prior.rows = 1;
  prior.cols = 2;
  prior.obstacles = {{"a", {0}, 0.3}, {"b", {0, 1}, 0.2}, {"c", {1}, 0.6}};
  auto model = std::make_shared<const PriorModel>(*PriorModel::Create(prior));
  const std::vector<CellObservation> obs = {{0, true}, {1, true}};
  const Brute b = BruteForce(*model, obs);
  // Exact state probabilities.
  std::vector<double> exact(8, 0.0);
  for (int s = 0; s < 8; ++s) {
    const bool ok = ((s & 1) || (s & 2)) && ((s & 2) || (s & 4));
    if (!ok) continue;
    double w = 1;
    for (int j = 0; j < 3; ++j)
      w *= (s >> j) & 1 ? model->probability(j) : 1 - model->probability(j);
    exact[s] = w / b.evidence;
  }
  for (int max_exact : {20, 0}) {
    PosteriorOptions o;
    o.max_exact_obstacles = max_exact;
    Result<Posterior> post = Posterior::Create(model, obs, o);
    ASSERT_TRUE(post.ok());
    EXPECT_EQ(post->sampled_components(), max_exact == 0 ? 1 : 0);
    auto draws = post->DrawPresence(40000, 3);
    ASSERT_TRUE(draws.ok());
    std::vector<double> f(8, 0.0);
    for (const Presence& x : *draws) f[x[0] | (x[1] << 1) | (x[2] << 2)] += 1.0 / 40000;
    for (int s = 0; s < 8; ++s) EXPECT_NEAR(f[s], exact[s], 0.012) << max_exact << " " << s;
  }
}

TEST(PosteriorTest, DeterministicGivenSeedAndHistory) {
  SplitMix64 rng(3);
  for (int max_exact : {20, 0}) {
    auto model = RandomModel(rng, 6, 6, 14, false);
    const Grid truth = model->WorldGrid(DrawPrior(*model, rng));
    auto obs = Observe(truth, 0.5, rng);
    PosteriorOptions o;
    o.max_exact_obstacles = max_exact;
    Result<Posterior> a = Posterior::Create(model, obs, o);
    // The same overlay in another order, with a stale contradicting value seen first.
    auto shuffled = obs;
    std::reverse(shuffled.begin(), shuffled.end());
    shuffled.insert(shuffled.begin(), {obs[0].cell, !obs[0].blocked});
    Result<Posterior> b = Posterior::Create(model, shuffled, o);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(a->marginals(), b->marginals());
    EXPECT_EQ(a->log_evidence(), b->log_evidence());
    auto da = a->DrawPresence(50, 42), db = b->DrawPresence(50, 42), dc = a->DrawPresence(50, 43);
    ASSERT_TRUE(da.ok() && db.ok() && dc.ok());
    EXPECT_EQ(*da, *db);
    EXPECT_EQ(*da, *a->DrawPresence(50, 42));
    EXPECT_NE(*da, *dc);
  }
}

// Every draw of the model agrees with every observation by itself (before the overlay), for the
// exact and the sampled paths; with unexplained observations the overlaid world still agrees.
TEST(PosteriorTest, DrawsAgreeWithObservations) {
  SplitMix64 rng(5);
  int draws_checked = 0;
  for (int t = 0; t < 60; ++t) {
    auto model = RandomModel(rng, 8, 8, 30, true);
    const Grid truth = model->WorldGrid(DrawPrior(*model, rng));
    const auto obs = Observe(truth, 0.5, rng);
    PosteriorOptions o;
    o.max_exact_obstacles = t % 2 == 0 ? 20 : 2;
    Result<Posterior> post = Posterior::Create(model, obs, o);
    ASSERT_TRUE(post.ok());
    ASSERT_EQ(post->unexplained(), 0);
    auto draws = post->DrawPresence(20, t);
    ASSERT_TRUE(draws.ok());
    for (const Presence& x : *draws) {
      ASSERT_TRUE(Agrees(model->WorldGrid(x), obs)) << t;
      ASSERT_TRUE(Agrees(post->WorldGrid(x), obs)) << t;
      ++draws_checked;
    }
    // A world no draw of the model explains: every observation flipped.
    auto flipped = obs;
    for (auto& f : flipped) f.blocked = !f.blocked;
    Result<Posterior> bad = Posterior::Create(model, flipped, o);
    ASSERT_TRUE(bad.ok());
    auto bad_draws = bad->DrawPresence(5, t);
    ASSERT_TRUE(bad_draws.ok());
    for (const Presence& x : *bad_draws) ASSERT_TRUE(Agrees(bad->WorldGrid(x), flipped)) << t;
  }
  EXPECT_EQ(draws_checked, 60 * 20);
}

TEST(PosteriorTest, UnexplainedObservations) {
  HypothesisPrior prior;
  prior.rows = 1;
  prior.cols = 5;
  prior.fixed = GridOf(1, 5, {0});
  prior.obstacles = {{"a", {1, 2}, 0.5}, {"sure", {3}, 1.0}};
  auto model = std::make_shared<const PriorModel>(*PriorModel::Create(prior));
  // Fixed cell 0 seen free; cell 3 (under a p = 1 obstacle) seen free; cell 4 (uncovered) seen
  // blocked; cell 1 seen free so "a" is absent and cell 2 seen blocked cannot be explained.
  const std::vector<CellObservation> obs = {
      {0, false}, {3, false}, {4, true}, {1, false}, {2, true}};
  Result<Posterior> post = Posterior::Create(model, obs);
  ASSERT_TRUE(post.ok());
  EXPECT_EQ(post->unexplained(), 4);
  EXPECT_EQ(post->marginals()[0], 0.0);
  EXPECT_EQ(post->marginals()[1], 1.0);
  EXPECT_NEAR(post->log_evidence(), std::log(0.5), 1e-15);
  auto d = post->DrawPresence(3, 1);
  ASSERT_TRUE(d.ok());
  for (const Presence& x : *d) EXPECT_TRUE(Agrees(post->WorldGrid(x), obs));
}

TEST(PosteriorTest, RejectsBadInput) {
  auto model = RandomModel(*std::make_unique<SplitMix64>(1), 3, 3, 3, false);
  EXPECT_EQ(Posterior::Create(model, std::vector<CellObservation>{{9, true}}).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(Posterior::Create(model, std::vector<CellObservation>{{-1, true}}).status().code(),
            StatusCode::kInvalidArgument);
  PosteriorOptions o;
  o.max_exact_obstacles = kMaxExactObstacles + 1;
  EXPECT_EQ(Posterior::Create(model, {}, o).status().code(), StatusCode::kInvalidArgument);
  o = {};
  o.gibbs_thinning_sweeps = 0;
  EXPECT_EQ(Posterior::Create(model, {}, o).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Posterior::Create(nullptr, {}).status().code(), StatusCode::kInvalidArgument);
  Result<Posterior> post = Posterior::Create(model, {});
  ASSERT_TRUE(post.ok());
  EXPECT_EQ(post->DrawPresence(-1, 1).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(post->log_evidence(), 0.0);
}

// The mixture: hand-computed weights, the truth-is-a-hypothesis case (its weight never falls as
// cells are seen), and the fallback when every component is contradicted.
TEST(MixtureTest, WeightsFollowTheLikelihoods) {
  const MapSet maps = Maps(3, 3, {{0, 4, 8}, {0, 4, 5}, {0, 5}}, {0.5, 0.3, 0.2});
  auto model = std::make_shared<const PriorModel>(*PriorModel::FromHypotheses(maps));
  // Cell 8 seen blocked: only h1 agrees. Model: P(cell 8 blocked) = 0.5.
  const std::vector<CellObservation> obs = {{8, true}};
  Result<Posterior> post = Posterior::Create(model, obs);
  ASSERT_TRUE(post.ok());
  EXPECT_NEAR(post->log_evidence(), std::log(0.5), 1e-15);
  Result<MixtureWeights> w = ComputeMixtureWeights(maps, *post, 0.5);
  ASSERT_TRUE(w.ok());
  const double n = 0.5 * 0.5 + 0.5 * 0.5;
  EXPECT_NEAR(w->hypothesis[0], 0.25 / n, 1e-15);
  EXPECT_EQ(w->hypothesis[1], 0.0);
  EXPECT_EQ(w->hypothesis[2], 0.0);
  EXPECT_NEAR(w->model, 0.25 / n, 1e-15);
  EXPECT_EQ(w->consistent, (std::vector<bool>{true, false, false}));

  // Truth h1, cells seen one by one: h1's share never falls, the model's never rises.
  std::vector<CellObservation> seen;
  double last = 0;
  for (CellIndex c = 0; c < 9; ++c) {
    seen.push_back({c, maps.grid(0).Blocked(c)});
    Result<Posterior> p = Posterior::Create(model, seen);
    ASSERT_TRUE(p.ok());
    Result<MixtureWeights> mw = ComputeMixtureWeights(maps, *p, 0.5);
    ASSERT_TRUE(mw.ok());
    EXPECT_GE(mw->hypothesis[0], last - 1e-15) << c;
    last = mw->hypothesis[0];
  }
  EXPECT_NEAR(last, 0.25 / (0.25 + 0.5 * 0.8 * 0.5 * 0.5), 1e-12);  // Z = 0.8 * 0.5 * 0.5

  // Cell 1 (free in every hypothesis, uncovered) seen blocked: all contradicted -> model 1.
  Result<Posterior> bad = Posterior::Create(model, std::vector<CellObservation>{{1, true}});
  ASSERT_TRUE(bad.ok());
  EXPECT_EQ(bad->unexplained(), 1);
  Result<MixtureWeights> wb = ComputeMixtureWeights(maps, *bad, 0.5);
  ASSERT_TRUE(wb.ok());
  EXPECT_EQ(wb->model, 1.0);
  EXPECT_EQ(ComputeMixtureWeights(maps, *bad, 1.5).status().code(), StatusCode::kInvalidArgument);
}

TEST(MixtureTest, WorkingSetAgreesWithObservations) {
  const MapSet maps = Maps(3, 3, {{0, 4, 8}, {0, 4, 5}, {0, 5}}, {0.5, 0.3, 0.2});
  auto model = std::make_shared<const PriorModel>(*PriorModel::FromHypotheses(maps));
  const std::vector<CellObservation> obs = {{4, true}, {2, false}};
  Result<Posterior> post = Posterior::Create(model, obs);
  ASSERT_TRUE(post.ok());
  MixtureOptions o;
  o.draws = 6;
  Result<MapSet> set = BuildMixtureMapSet(maps, *post, o);
  ASSERT_TRUE(set.ok()) << set.status().ToString();
  ASSERT_EQ(set->size(), 2 + 6);  // h1, h2 agree; h3 does not
  EXPECT_EQ(set->hypothesis(0).name, "h1");
  EXPECT_EQ(set->hypothesis(1).name, "h2");
  EXPECT_EQ(set->hypothesis(2).name, "draw1");
  double sum = 0;
  for (int i = 0; i < set->size(); ++i) {
    EXPECT_TRUE(Agrees(set->grid(i), obs)) << i;
    sum += set->weight(i);
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
  // a = 1: the hypotheses only; a = 0: the draws only.
  o.hypotheses_share = 1;
  EXPECT_EQ(BuildMixtureMapSet(maps, *post, o)->size(), 2);
  o.hypotheses_share = 0;
  EXPECT_EQ(BuildMixtureMapSet(maps, *post, o)->size(), 6);
  // Deterministic given the seed.
  Result<MapSet> again = BuildMixtureMapSet(maps, *post, o);
  Result<MapSet> once = BuildMixtureMapSet(maps, *post, o);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(again->grid(i).data(), once->grid(i).data());
}

}  // namespace
}  // namespace rescueplan
