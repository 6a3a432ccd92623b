// One fixed, small workload of the single-map searches, run exactly once, for counting
// instructions with valgrind (load-independent, unlike wall-clock benchmarks):
//
//   valgrind --tool=callgrind --toggle-collect='rescueplan::AStar::Search*'
//     build/release/bench/search_probe astar den312d.map
//   valgrind --tool=callgrind --toggle-collect='rescueplan::DistanceField*'
//     build/release/bench/search_probe field den312d.map
//
//   valgrind --tool=callgrind --toggle-collect='rescueplan::bench::Fields*'
//     build/release/bench/search_probe fields 1024 16 batch
//
// `astar MAP` runs A* once on the same .scen sample as astar_bench (every k-th query, ~200);
// `astar-all MAP` runs every query of the .scen and prints the summed search time per expansion;
// `field MAP` computes one distance field to the goal of the map's last query. Each prints the
// work done (expansions or settled cells) and a checksum of the results, so instruction counts
// can be divided by it and two builds can be checked to agree. `fields SIZE N each|batch|update`
// computes the N distance fields of generated_map_set.h's SIZE x SIZE map set: one DistanceField
// per hypothesis, DistanceFields on all of them, or (for comparison) a GoalField on the
// optimistic grid repaired into each hypothesis; `differ` prints the share of each field's
// cells that differ from the optimistic grid's field (what a shared pass would correct).
// `fresh-memory default|keep` times allocating, filling and freeing 128 MB, five times.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "generated_map_set.h"
#include "rescueplan/core/allocator.h"
#include "rescueplan/core/astar.h"
#include "rescueplan/core/goal_fields.h"
#include "rescueplan/core/movingai.h"

namespace rescueplan {
namespace bench {

// Not inlined, so callgrind's --toggle-collect can name it.
__attribute__((noinline)) std::vector<std::vector<double>> Fields(const MapSet& maps, int goal,
                                                                  const std::string& how) {
  const SearchOptions o;
  std::vector<std::vector<double>> out;
  if (how == "each") {
    for (int i = 0; i < maps.size(); ++i)
      out.push_back(DistanceField(maps.grid(i), goal, o).value());
  } else if (how == "batch") {
    std::vector<const Grid*> grids;
    for (int i = 0; i < maps.size(); ++i) grids.push_back(&maps.grid(i));
    out = DistanceFields(grids, goal, o).value();
  } else {
    GoalField base = GoalField::Compute(maps.fixed(), goal, o).value();
    for (int i = 0; i < maps.size(); ++i) {
      GoalField f = base;
      std::vector<int> changed;
      for (std::size_t c = 0; c < maps.cells(); ++c)
        if (maps.grid(i).Blocked(int(c)) != maps.fixed().Blocked(int(c))) changed.push_back(int(c));
      if (!f.Update(maps.grid(i), changed).ok()) std::abort();
      out.push_back(f.distances());
    }
  }
  return out;
}

}  // namespace bench
namespace {

int Fail(const std::string& what) {
  std::fprintf(stderr, "search_probe: %s\n", what.c_str());
  return 2;
}

// How much of each hypothesis' field a shared pass would have to correct: the share of cells
// whose distance differs from the field on the optimistic map (fixed obstacles only).
int PrintDifferFromOptimistic(const bench::Instance& inst) {
  const std::vector<double> base = DistanceField(inst.maps.fixed(), inst.goal, {}).value();
  double lo = 1, hi = 0, sum = 0;
  for (const std::vector<double>& f : inst.fields) {
    std::size_t differ = 0;
    for (std::size_t c = 0; c < f.size(); ++c) differ += f[c] != base[c];
    const double share = double(differ) / double(f.size());
    lo = std::min(lo, share);
    hi = std::max(hi, share);
    sum += share;
  }
  std::printf(
      "cells whose distance differs from the optimistic field: min %.3f mean %.3f max %.3f\n", lo,
      sum / double(inst.fields.size()), hi);
  return 0;
}

// Five rounds of what the 16 fields of a 1024 x 1024 exact plan do to memory: allocate 16
// vectors of 2^20 doubles, fill them, free them; prints each round's milliseconds. `keep` first
// calls KeepFreedMemory(1 GiB) as the CLI does (docs/performance.md, "Fresh memory").
int RunFreshMemory(const std::string& how) {
  if (how == "keep") std::printf("%s\n", KeepFreedMemory(std::int64_t(1) << 30).Describe().c_str());
  else if (how != "default") return Fail("fresh-memory takes default or keep, got '" + how + "'");
  for (int round = 0; round < 5; ++round) {
    const auto t0 = std::chrono::steady_clock::now();
    double sum = 0;
    {
      std::vector<std::vector<double>> fields(16);
      for (std::vector<double>& f : fields) f.assign(std::size_t(1) << 20, 1.0);
      for (const std::vector<double>& f : fields) sum += f[12345];
    }
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::printf("round %d: %.1f ms (checksum %.0f)\n", round + 1, ms, sum);
  }
  return 0;
}

int RunFields(int size, int n, const std::string& how) {
  const bench::Instance inst = bench::MakeInstance(size, n, 1000u + unsigned(size) + unsigned(n));
  if (how == "differ") return PrintDifferFromOptimistic(inst);
  const std::vector<std::vector<double>> fields = bench::Fields(inst.maps, inst.goal, how);
  double sum = 0;
  std::uint64_t settled = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (fields[i] != inst.fields[i]) return Fail("field " + std::to_string(i) + " differs");
    for (double v : fields[i])
      if (std::isfinite(v)) {
        ++settled;
        sum += v;
      }
  }
  std::printf("settled %llu checksum %.6f\n", (unsigned long long)settled, sum);
  return 0;
}

int Run(const std::string& mode, const std::string& map) {
  const std::string base = std::string(RESCUEPLAN_TEST_DATA) + "/movingai/" + map;
  Result<Grid> grid = ReadMovingAiMap(base);
  if (!grid.ok()) return Fail(grid.status().ToString());
  auto queries = ReadMovingAiScen(base + ".scen");
  if (!queries.ok()) return Fail(queries.status().ToString());
  if (queries->empty()) return Fail(base + ".scen has no queries");
  const SearchOptions options;
  if (mode == "astar") {
    const std::size_t stride = std::max<std::size_t>(1, queries->size() / 200);
    AStar astar;
    std::uint64_t expansions = 0, count = 0;
    double sum = 0;
    for (std::size_t k = 0; k < queries->size(); k += stride) {
      const ScenQuery& q = (*queries)[k];
      auto r = astar.Search(*grid, grid->Index(q.start), grid->Index(q.goal), options);
      if (!r.ok()) return Fail(r.status().ToString());
      expansions += r->expansions;
      sum += r->length + double(r->path.size());
      ++count;
    }
    std::printf("queries %llu expansions %llu checksum %.6f\n", (unsigned long long)count,
                (unsigned long long)expansions, sum);
    return 0;
  }
  if (mode == "astar-all") {
    // Every query of the file, each timed alone (steady_clock around AStar::Search only), for
    // the side-by-side with another planner's per-query times (bench/warthog_side_by_side.sh).
    AStar astar;
    std::uint64_t expansions = 0;
    std::int64_t nanos = 0;
    double sum = 0;
    for (const ScenQuery& q : *queries) {
      const auto t0 = std::chrono::steady_clock::now();
      auto r = astar.Search(*grid, grid->Index(q.start), grid->Index(q.goal), options);
      const auto t1 = std::chrono::steady_clock::now();
      if (!r.ok()) return Fail(r.status().ToString());
      nanos += std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
      expansions += r->expansions;
      sum += r->length;
    }
    std::printf("queries %zu expansions %llu nanos %lld ns/expansion %.1f length-sum %.6f\n",
                queries->size(), (unsigned long long)expansions, (long long)nanos,
                expansions ? double(nanos) / double(expansions) : 0.0, sum);
    return 0;
  }
  if (mode == "field") {
    const int goal = grid->Index(queries->back().goal);
    auto d = DistanceField(*grid, goal, options);
    if (!d.ok()) return Fail(d.status().ToString());
    std::uint64_t settled = 0;
    double sum = 0;
    for (double v : *d)
      if (std::isfinite(v)) {
        ++settled;
        sum += v;
      }
    std::printf("settled %llu checksum %.6f\n", (unsigned long long)settled, sum);
    return 0;
  }
  return Fail("unknown mode '" + mode + "' (astar, astar-all or field)");
}

}  // namespace
}  // namespace rescueplan

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "fresh-memory") == 0)
    return rescueplan::RunFreshMemory(argv[2]);
  if (argc == 5 && std::strcmp(argv[1], "fields") == 0)
    return rescueplan::RunFields(std::atoi(argv[2]), std::atoi(argv[3]), argv[4]);
  if (argc != 3) {
    std::fprintf(stderr,
                 "usage: search_probe astar|astar-all|field MAP (a file of tests/data/movingai)\n"
                 "       search_probe fields SIZE N each|batch|update|differ\n"
                 "       search_probe fresh-memory default|keep\n");
    return 2;
  }
  return rescueplan::Run(argv[1], argv[2]);
}
