// Cost of the hypothesis generator (algorithms.md §8, GenerateHypotheses) in time and memory on a
// 1024 x 1024 prior, as the number of samples M and of clusters K grow.
//
// Priors (seeded, deterministic):
//   BM_Objects/M/K  1400 fixed rectangles (2..24 cells a side) and 3000 uncertain rectangles
//                   (2..32 a side, probability 0.1..0.9): algorithms.md §8's object-level prior.
//   BM_PerCell/M/K  a per-cell probability grid: every 4th cell of every 2nd row (131,072 cells)
//                   is a one-cell obstacle with probability 0.1..0.9, so there are many
//                   obstacles and the draws dominate.
//
// Counters: hypotheses returned, the generator's own memory estimate (EstimateGeneratorBytes,
// MB), the process peak RSS (MB, getrusage) and its growth during the generation
// (rss_growth_MB: what the generator held at its peak beyond the prior; run one benchmark per
// process with --benchmark_filter to read it).
//
// For load-independent instruction counts run one case under callgrind, e.g.
//   valgrind --tool=callgrind --toggle-collect='*GenerateHypothesesWithTrace*'
//       build/release/bench/hypotheses_bench --benchmark_filter='BM_Objects/200/8'
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <algorithm>
#include <random>
#include <vector>

#include "rescueplan/core/hypotheses.h"

namespace rescueplan {
namespace {

constexpr int kSize = 1024;

double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

HypothesisPrior BasePrior(std::mt19937_64& rng) {
  auto uniform = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  HypothesisPrior p;
  p.rows = kSize;
  p.cols = kSize;
  p.fixed = Grid(kSize, kSize);
  for (int q = 0; q < 1400; ++q) {
    const int r0 = uniform(0, kSize - 1), c0 = uniform(0, kSize - 1);
    for (CellIndex c : RectangleCells(kSize, kSize, r0, c0, uniform(2, 24), uniform(2, 24)))
      p.fixed.SetBlocked(c, true);
  }
  return p;
}

HypothesisPrior ObjectPrior() {
  std::mt19937_64 rng(20261215);
  HypothesisPrior p = BasePrior(rng);
  auto uniform = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  for (int q = 0; q < 3000; ++q) {
    UncertainObstacle o;
    o.cells = RectangleCells(kSize, kSize, uniform(0, kSize - 1), uniform(0, kSize - 1),
                             uniform(2, 32), uniform(2, 32));
    o.probability = 0.1 + 0.8 * double(uniform(0, 1000)) / 1000.0;
    if (!o.cells.empty()) p.obstacles.push_back(std::move(o));
  }
  return p;
}

HypothesisPrior PerCellPrior() {
  std::mt19937_64 rng(20261216);
  HypothesisPrior p = BasePrior(rng);
  auto uniform = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  for (int r = 0; r < kSize; r += 2)
    for (int c = 0; c < kSize; c += 4) {
      UncertainObstacle o;
      o.cells = {CellIndex(r * kSize + c)};
      o.probability = 0.1 + 0.8 * double(uniform(0, 1000)) / 1000.0;
      p.obstacles.push_back(std::move(o));
    }
  return p;
}

void Run(benchmark::State& state, const HypothesisPrior& prior) {
  GeneratorOptions options;
  options.samples = int(state.range(0));
  options.clusters = int(state.range(1));
  options.seed = 7;
  int hypotheses = 0;
  const double rss_before = PeakRssMb();  // the prior is built by now
  for (auto _ : state) {
    Result<MapSet> maps = GenerateHypotheses(prior, options);
    if (!maps.ok()) {
      state.SkipWithError(maps.status().ToString().c_str());
      return;
    }
    hypotheses = maps->size();
    benchmark::DoNotOptimize(maps->weight(0));
  }
  state.counters["hypotheses"] = hypotheses;
  state.counters["estimate_MB"] = double(EstimateGeneratorBytes(prior, options)) / 1e6;
  state.counters["peak_rss_MB"] = PeakRssMb();
  state.counters["rss_growth_MB"] = PeakRssMb() - rss_before;
}

void BM_Objects(benchmark::State& state) {
  static const HypothesisPrior prior = ObjectPrior();
  Run(state, prior);
}

void BM_PerCell(benchmark::State& state) {
  static const HypothesisPrior prior = PerCellPrior();
  Run(state, prior);
}

BENCHMARK(BM_Objects)
    ->Args({200, 8})
    ->Args({1000, 3})
    ->Args({1000, 8})
    ->Args({1000, 16})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PerCell)->Args({200, 8})->Args({1000, 8})->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace rescueplan

BENCHMARK_MAIN();
