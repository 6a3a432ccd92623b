// Traditional A* (algorithms.md §3) and the Dijkstra distance field on the six MovingAI maps of
// tests/data/movingai. Each A* benchmark runs a fixed sample of the map's .scen queries per
// iteration (every k-th query, ~200, so short and long buckets are both in it) on one reused
// workspace, and reports time per expansion and per query. Results go in docs/performance.md.
//
//   build/<dir>/bench/astar_bench --benchmark_repetitions=3 --benchmark_report_aggregates_only
//
// The single-map search targets (docs/performance.md), one command each: A* per expansion on the
// .scen samples (take the median of the six maps' per_expansion), the distance field per settled
// cell, and 16 fields on 1024 x 1024 (exact_bench):
//   build/release/bench/astar_bench --benchmark_filter='AStar/sample' --benchmark_repetitions=5
//   build/release/bench/astar_bench --benchmark_filter='DistanceField' --benchmark_repetitions=5
//   build/release/bench/exact_bench --benchmark_filter='BM_ExactFields/1024/16'
// Instruction counts, independent of the machine's load: bench/search_probe.cpp.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/movingai.h"

namespace rescueplan {
namespace {

struct MapData {
  Grid grid;
  std::vector<ScenQuery> sample;   // every k-th query
  std::vector<ScenQuery> longest;  // the last (longest) bucket
};

const MapData& Load(const std::string& name) {
  static std::map<std::string, MapData> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  const std::string base = std::string(RESCUEPLAN_TEST_DATA) + "/movingai/" + name;
  Result<Grid> grid = ReadMovingAiMap(base);
  auto queries = ReadMovingAiScen(base + ".scen");
  if (!grid.ok() || !queries.ok()) {
    std::fprintf(stderr, "cannot load %s: %s %s\n", name.c_str(), grid.status().ToString().c_str(),
                 queries.status().ToString().c_str());
    std::exit(1);
  }
  MapData d;
  d.grid = std::move(grid).value();
  const std::size_t stride = std::max<std::size_t>(1, queries->size() / 200);
  for (std::size_t k = 0; k < queries->size(); k += stride) d.sample.push_back((*queries)[k]);
  const int last_bucket = queries->back().bucket;
  for (const ScenQuery& q : *queries)
    if (q.bucket == last_bucket) d.longest.push_back(q);
  return cache.emplace(name, std::move(d)).first->second;
}

void RunQueries(benchmark::State& state, const Grid& grid, const std::vector<ScenQuery>& qs) {
  AStar astar;
  SearchOptions options;
  std::uint64_t expansions = 0, queries = 0;
  for (auto _ : state) {
    for (const ScenQuery& q : qs) {
      auto r = astar.Search(grid, grid.Index(q.start), grid.Index(q.goal), options);
      if (!r.ok()) {
        state.SkipWithError(r.status().ToString().c_str());
        return;
      }
      expansions += r->expansions;
      benchmark::DoNotOptimize(r->length);
    }
    queries += qs.size();
  }
  using benchmark::Counter;
  // Inverted rates: CPU seconds per expansion and per query, printed with SI prefixes
  // ("45.2ns" = 45.2 ns).
  state.counters["per_expansion"] =
      Counter(double(expansions), Counter::kIsRate | Counter::kInvert);
  state.counters["per_query"] = Counter(double(queries), Counter::kIsRate | Counter::kInvert);
  state.counters["expansions_per_query"] = Counter(double(expansions) / double(queries));
  state.counters["queries"] = Counter(double(qs.size()));
}

void BM_AStarScenSample(benchmark::State& state, const char* name) {
  const MapData& d = Load(name);
  RunQueries(state, d.grid, d.sample);
}

void BM_AStarScenLongestBucket(benchmark::State& state, const char* name) {
  const MapData& d = Load(name);
  RunQueries(state, d.grid, d.longest);
}

// One distance field per iteration, to the goal of the map's last query; reported per settled
// (reachable free) cell.
void BM_DistanceField(benchmark::State& state, const char* name) {
  const MapData& d = Load(name);
  const int goal = d.grid.Index(d.longest.back().goal);
  SearchOptions options;
  std::uint64_t settled = 0;
  for (auto _ : state) {
    auto r = DistanceField(d.grid, goal, options);
    if (!r.ok()) {
      state.SkipWithError(r.status().ToString().c_str());
      return;
    }
    for (double v : *r) settled += v < 1e300;
    benchmark::DoNotOptimize(r->data());
  }
  using benchmark::Counter;
  state.counters["per_cell"] = Counter(double(settled), Counter::kIsRate | Counter::kInvert);
}

constexpr const char* kMaps[] = {"den312d.map",        "arena2.map",     "Berlin_1_256.map",
                                 "random512-10-0.map", "16room_000.map", "maze512-1-0.map"};

const bool kRegistered = [] {
  for (const char* m : kMaps) {
    benchmark::RegisterBenchmark((std::string("AStar/sample/") + m).c_str(), BM_AStarScenSample, m)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark((std::string("AStar/longest_bucket/") + m).c_str(),
                                 BM_AStarScenLongestBucket, m)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark((std::string("DistanceField/") + m).c_str(), BM_DistanceField, m)
        ->Unit(benchmark::kMillisecond);
  }
  return true;
}();

}  // namespace
}  // namespace rescueplan

BENCHMARK_MAIN();
