// Benchmarks of the exact strategy (algorithms.md §7.1): whole plans (distance fields + state
// search) on seeded generated map sets, the two parts separately, and the constructed worst case
// for the state count. Figures and the command line are in docs/performance.md, section "exact".
// The map sets are generated_map_set.h's.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/exact.h"
#include "rescueplan/core/map_set.h"
#include "gate_maps.h"
#include "generated_map_set.h"

namespace rescueplan {
namespace {

using bench::Instance;
using bench::kClutter;
using bench::kRectangles;
using bench::MakeInstance;
using bench::Style;

// Instances are built once per (size, n) and reused across benchmark repetitions.
const Instance& Cached(int size, int n) {
  static std::vector<std::pair<std::pair<int, int>, Instance*>> cache;
  for (auto& [key, inst] : cache)
    if (key == std::pair{size, n}) return *inst;
  cache.push_back(
      {{size, n}, new Instance(MakeInstance(size, n, 1000u + unsigned(size) + unsigned(n)))});
  return *cache.back().second;
}

// The state budget of every plan here.
constexpr std::uint64_t kStateBudget = 50'000'000;

void Report(benchmark::State& state, const ExactResult& r, const MapSet& maps) {
  state.counters["states"] = double(r.states);
  state.counters["expansions"] = double(r.expansions);
  state.counters["Lw_cells"] = r.weighted_length;
  state.counters["path_len"] = PathLengthCells(r.planning_path, maps.cols());
}

// One ExactPlan per iteration (with `fields` when given, else computing them), then Report of
// the last plan. A failed plan skips the benchmark with its error (false).
bool TimeExactPlans(benchmark::State& state, const MapSet& maps, int start, int goal,
                    const std::vector<std::vector<double>>* fields) {
  const SearchOptions o;
  ExactResult last;
  for (auto _ : state) {
    Result<ExactResult> r = ExactPlan(maps, start, goal, o, kStateBudget, fields);
    if (!r.ok()) {
      state.SkipWithError(r.status().ToString().c_str());
      return false;
    }
    last = std::move(r).value();
    benchmark::DoNotOptimize(last.weighted_length);
  }
  Report(state, last, maps);
  return true;
}

// A whole exact plan: N distance fields, then the state search.
void BM_ExactWhole(benchmark::State& state) {
  const Instance& inst = Cached(int(state.range(0)), int(state.range(1)));
  TimeExactPlans(state, inst.maps, inst.start, inst.goal, nullptr);
}

// The N distance fields alone, computed together as ExactPlan does (DistanceFields); reported
// per field cell as well (per_cell = time / (N x cells)).
void BM_ExactFields(benchmark::State& state) {
  const Instance& inst = Cached(int(state.range(0)), int(state.range(1)));
  const SearchOptions o;
  std::vector<const Grid*> grids;
  for (int i = 0; i < inst.maps.size(); ++i) grids.push_back(&inst.maps.grid(i));
  std::uint64_t cells = 0;
  for (auto _ : state) {
    Result<std::vector<std::vector<double>>> d = DistanceFields(grids, inst.goal, o);
    benchmark::DoNotOptimize(d.value().data());
    cells += inst.maps.cells() * grids.size();
  }
  state.counters["per_cell"] =
      benchmark::Counter(double(cells), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// The state search alone, distance fields given.
void BM_ExactSearch(benchmark::State& state) {
  const Instance& inst = Cached(int(state.range(0)), int(state.range(1)));
  TimeExactPlans(state, inst.maps, inst.start, inst.goal, &inst.fields);
}

// State counts over many seeded 100 x 100 instances (one iteration; the time is the total).
// Arguments: size, n, style.
void BM_ExactCensus(benchmark::State& state) {
  const int size = int(state.range(0)), n = int(state.range(1));
  const Style style = Style(state.range(2));
  const int seeds = 40;
  std::vector<Instance> insts;
  for (int s = 0; s < seeds; ++s)
    insts.push_back(MakeInstance(size, n, 50000u + unsigned(s), style));
  const SearchOptions o;
  std::vector<double> states;
  for (auto _ : state) {
    states.clear();
    for (const Instance& inst : insts) {
      Result<ExactResult> r =
          ExactPlan(inst.maps, inst.start, inst.goal, o, kStateBudget, &inst.fields);
      if (!r.ok()) {
        state.SkipWithError(r.status().ToString().c_str());
        return;
      }
      states.push_back(double(r->states));
    }
  }
  std::sort(states.begin(), states.end());
  state.counters["states_median"] = states[states.size() / 2];
  state.counters["states_p90"] = states[states.size() * 9 / 10];
  state.counters["states_max"] = states.back();
  state.counters["instances"] = seeds;
}

// The constructed worst case of the state count (tests/support/gate_maps.h, shared with the
// exact strategy's tests): n free gates, each killing one hypothesis at no expected cost, then a
// trap that defeats the heuristic, so all 2^n alive subsets are expanded. n + 2 hypotheses.
void BM_ExactWorstCase(benchmark::State& state) {
  int start = 0, goal = 0;
  const MapSet maps = testing::GateMaps(int(state.range(0)), &start, &goal).value();
  if (!TimeExactPlans(state, maps, start, goal, nullptr)) return;
  state.counters["hypotheses"] = maps.size();
  state.counters["cells"] = double(maps.cells());
}

BENCHMARK(BM_ExactWhole)->ArgsProduct({{100}, {2, 4, 8, 16}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ExactFields)->ArgsProduct({{100}, {2, 4, 8, 16}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ExactSearch)->ArgsProduct({{100}, {2, 4, 8, 16}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ExactWhole)
    ->ArgsProduct({{1024}, {2, 4, 8, 16}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);
BENCHMARK(BM_ExactFields)
    ->ArgsProduct({{1024}, {2, 4, 8, 16}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);
BENCHMARK(BM_ExactSearch)
    ->ArgsProduct({{1024}, {2, 4, 8, 16}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);
BENCHMARK(BM_ExactCensus)
    ->ArgsProduct({{100}, {2, 4, 8, 16}, {kRectangles, kClutter}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK(BM_ExactWorstCase)->DenseRange(4, 16, 4)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace rescueplan

BENCHMARK_MAIN();
