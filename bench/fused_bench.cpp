// Cost of the fused multi-map A* (algorithms.md §4) per expansion and per query as the number of
// hypotheses grows, on a generated 1024 x 1024 map set, against traditional A* on one grid.
//
// Map set (seeded, deterministic): 1400 fixed rectangles (2..24 cells a side) and a pool of 900
// uncertain rectangles (2..8 a side); each hypothesis contains each uncertain rectangle with
// probability 1/2 (algorithms.md §8 style objects; the draws are hypothesis-major, so the first k
// hypotheses of a larger set are the k hypotheses of the smaller one). Weights are equal. Query:
// (8, 8) -> (1015, 1015), with the 16 x 16 squares around both ends cleared.
//
//   BM_Fused/N          N hypotheses as above.
//   BM_FusedIdentical/N N copies of hypothesis 0: the search visits exactly the cells that N = 1
//                       visits, so the growth of ns/expansion is the pure cost of the g vectors.
//   BM_AStar            traditional A* on hypothesis 0 (the same grid as BM_FusedIdentical).
//
// Every benchmark runs one untimed cold query first (sizing the workspace), then times warm ones.
// Counters: cold_ms (CPU time of that first query), expansions per query, ns per expansion (thread
// CPU time of the searches), bytes of the FusedAStar workspace after the query
// (FusedAStar::WorkspaceBytes) and the process peak RSS (getrusage, includes the map sets generated
// so far).
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/fused_astar.h"
#include "rescueplan/core/map_set.h"

namespace rescueplan {
namespace {

constexpr int kSize = 1024;
constexpr Cell kStart{8, 8};
constexpr Cell kGoal{kSize - 9, kSize - 9};

struct Rect {
  int r0, c0, h, w;
};

void Fill(Grid& g, const Rect& r, bool blocked) {
  for (int row = std::max(0, r.r0); row < std::min(g.rows(), r.r0 + r.h); ++row)
    for (int col = std::max(0, r.c0); col < std::min(g.cols(), r.c0 + r.w); ++col)
      g.SetBlocked(row, col, blocked);
}

std::unique_ptr<MapSet> MakeMaps(int n, bool identical) {
  std::mt19937_64 rng(20261214);
  auto uniform = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  Grid fixed(kSize, kSize);
  for (int q = 0; q < 1400; ++q)
    Fill(fixed, {uniform(0, kSize - 1), uniform(0, kSize - 1), uniform(2, 24), uniform(2, 24)},
         true);
  std::vector<Rect> pool;
  for (int q = 0; q < 900; ++q)
    pool.push_back({uniform(0, kSize - 1), uniform(0, kSize - 1), uniform(2, 8), uniform(2, 8)});
  const Rect clear_start{kStart.row - 8, kStart.col - 8, 16, 16};
  const Rect clear_goal{kGoal.row - 7, kGoal.col - 7, 16, 16};
  MapSetInput in;
  in.rows = kSize;
  in.cols = kSize;
  in.normalise_weights = true;
  for (int k = 0; k < n; ++k) {
    Hypothesis h;
    h.weight = 1.0;
    h.grid = fixed;
    for (const Rect& r : pool)
      if (rng() & 1) Fill(h.grid, r, true);
    Fill(h.grid, clear_start, false);
    Fill(h.grid, clear_goal, false);
    if (identical && k > 0) h.grid = in.hypotheses[0].grid;
    in.hypotheses.push_back(std::move(h));
  }
  Result<MapSet> m = MapSet::Create(std::move(in));
  if (!m.ok()) return nullptr;
  return std::make_unique<MapSet>(std::move(m).value());
}

const MapSet* Maps(int n, bool identical) {
  static std::map<std::pair<int, bool>, std::unique_ptr<MapSet>> cache;
  auto& slot = cache[{n, identical}];
  if (!slot) slot = MakeMaps(n, identical);
  return slot.get();
}

// The timed queries, out of line so that callgrind can count their instructions alone
// (load-independent; Ir / expansions is the instructions per expansion):
//   valgrind --tool=callgrind --toggle-collect='*TimedFused*' build/release/bench/fused_bench
//       --benchmark_filter='BM_Fused/32$' --benchmark_min_time=0.01     (one command line)
// (and --toggle-collect='*TimedAStar*' with --benchmark_filter=BM_AStar).
__attribute__((noinline)) Result<FusedResult> TimedFused(FusedAStar& fused, const MapSet& maps,
                                                         CellIndex start, CellIndex goal) {
  return fused.Search(maps, start, goal, SearchOptions{}, 1.0);
}

__attribute__((noinline)) Result<SearchResult> TimedAStar(AStar& astar, const Grid& grid,
                                                          CellIndex start, CellIndex goal) {
  return astar.Search(grid, start, goal, SearchOptions{});
}

// CPU time of this thread, in ns: on a shared machine it is steadier than wall time.
double ThreadCpuNs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e9 + double(t.tv_nsec);
}

double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

void RunFused(benchmark::State& state, bool identical) {
  const int n = int(state.range(0));
  const MapSet* maps = Maps(n, identical);
  if (maps == nullptr) {
    state.SkipWithError("map set generation failed");
    return;
  }
  const int start = kStart.row * kSize + kStart.col, goal = kGoal.row * kSize + kGoal.col;
  FusedAStar fused;
  // One cold query first: it sizes the workspace (per-cell state, slot pool), which a server's
  // per-thread workspace does once. The timed loop then measures the warm search.
  const double cold0 = ThreadCpuNs();
  if (auto r = fused.Search(*maps, start, goal, SearchOptions{}, 1.0); !r.ok()) {
    state.SkipWithError(r.status().ToString().c_str());
    return;
  }
  state.counters["cold_ms"] = (ThreadCpuNs() - cold0) / 1e6;
  std::uint64_t expansions = 0;
  double length = 0, cpu_ns = 0;
  for (auto _ : state) {
    const double t0 = ThreadCpuNs();
    auto r = TimedFused(fused, *maps, start, goal);
    cpu_ns += ThreadCpuNs() - t0;
    if (!r.ok()) {
      state.SkipWithError(r.status().ToString().c_str());
      return;
    }
    expansions += r->expansions;
    length = PathLengthCells(r->planning_path, kSize);
    benchmark::DoNotOptimize(r->expected_g);
  }
  const double per_query = double(expansions) / double(state.iterations());
  state.counters["expansions"] = per_query;
  state.counters["ns_per_exp"] = cpu_ns / double(expansions);
  state.counters["path_cells"] = length;
  state.counters["workspace_MB"] = double(fused.WorkspaceBytes()) / 1e6;
  state.counters["peak_rss_MB"] = PeakRssMb();
}

void BM_Fused(benchmark::State& state) { RunFused(state, false); }
void BM_FusedIdentical(benchmark::State& state) { RunFused(state, true); }

void BM_AStar(benchmark::State& state) {
  const MapSet* maps = Maps(1, false);
  const int start = kStart.row * kSize + kStart.col, goal = kGoal.row * kSize + kGoal.col;
  AStar astar;
  benchmark::DoNotOptimize(astar.Search(maps->grid(0), start, goal, SearchOptions{}).ok());
  std::uint64_t expansions = 0;
  double cpu_ns = 0;
  for (auto _ : state) {
    const double t0 = ThreadCpuNs();
    auto r = TimedAStar(astar, maps->grid(0), start, goal);
    cpu_ns += ThreadCpuNs() - t0;
    if (!r.ok()) {
      state.SkipWithError(r.status().ToString().c_str());
      return;
    }
    expansions += r->expansions;
    benchmark::DoNotOptimize(r->length);
  }
  state.counters["expansions"] = double(expansions) / double(state.iterations());
  state.counters["ns_per_exp"] = cpu_ns / double(expansions);
}

BENCHMARK(BM_AStar)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Fused)->Arg(1)->Arg(2)->Arg(4)->Arg(8)->Arg(16)->Arg(32)->Unit(
    benchmark::kMillisecond);
BENCHMARK(BM_FusedIdentical)
    ->Arg(1)
    ->Arg(2)
    ->Arg(4)
    ->Arg(8)
    ->Arg(16)
    ->Arg(32)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace rescueplan

BENCHMARK_MAIN();
