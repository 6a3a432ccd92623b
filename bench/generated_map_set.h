// Seeded generated map sets shared by the benchmarks (exact_bench, field_bench). Header-only,
// bench code; not thread-safe (plain functions on values).
//
// Map sets: fixed obstacles are random rectangles; the uncertain obstacles are a pool of random
// rectangles, each present in each hypothesis independently with probability 0.4 (algorithms.md
// §8's obstacle-level model), so hypotheses share structure as real ones do. Start and goal sit
// near opposite corners, cleared in every hypothesis; a draw where some hypothesis cannot reach the
// goal is redrawn with the next seed.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/map_set.h"

namespace rescueplan::bench {

struct Instance {
  MapSet maps;
  int start = 0, goal = 0;
  std::vector<std::vector<double>> fields;
};

inline void FillRect(Grid& g, int r0, int c0, int h, int w) {
  for (int r = std::max(0, r0); r < std::min(g.rows(), r0 + h); ++r)
    for (int c = std::max(0, c0); c < std::min(g.cols(), c0 + w); ++c) g.SetBlocked(r, c, true);
}

// Map set of `n` hypotheses on a size x size grid: 12 fixed rectangles and a pool of 25 uncertain
// ones, sides 2 .. 12 cells scaled with the grid side, so the 1024 grid is the same kind of map
// at a finer resolution (about 6 % fixed and 5 % uncertain cells per hypothesis).
// Style kClutter instead draws 400 uncertain obstacles of 1 .. 3 cells a side per 100 x 100 area
// (about 15 % uncertain cells per hypothesis): many small conflicts, closer to algorithms.md §9's
// per-cell draws, and harder for the exact search.
enum Style { kRectangles = 0, kClutter = 1 };

inline Instance MakeInstance(int size, int n, unsigned seed, Style style = kRectangles) {
  const SearchOptions o;
  for (unsigned attempt = 0;; ++attempt) {
    std::mt19937 rng(seed * 7919u + attempt);
    const double scale = size / 100.0;
    const int max_side = std::max(3, int(12 * scale));
    std::uniform_int_distribution<int> pos(0, size - 1), side(2, max_side);
    std::bernoulli_distribution present(0.4);
    Grid fixed(size, size);
    for (int k = 0; k < 12; ++k) FillRect(fixed, pos(rng), pos(rng), side(rng), side(rng));
    struct Rect {
      int r, c, h, w;
    };
    std::vector<Rect> pool;
    if (style == kRectangles) {
      for (int k = 0; k < 25; ++k) pool.push_back({pos(rng), pos(rng), side(rng), side(rng)});
    } else {
      std::uniform_int_distribution<int> small(1, 3);
      const int count = int(400 * scale * scale);
      for (int k = 0; k < count; ++k) pool.push_back({pos(rng), pos(rng), small(rng), small(rng)});
    }
    const int margin = std::max(2, size / 50);
    const int start_r = size - 1 - margin, start_c = margin, goal_r = margin,
              goal_c = size - 1 - margin;
    MapSetInput in;
    in.rows = in.cols = size;
    in.normalise_weights = true;
    std::uniform_real_distribution<double> wdist(0.5, 1.5);
    for (int i = 0; i < n; ++i) {
      Grid g = fixed;
      for (const Rect& r : pool)
        if (present(rng)) FillRect(g, r.r, r.c, r.h, r.w);
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc) {
          g.SetBlocked(start_r + dr, start_c + dc, false);
          g.SetBlocked(goal_r + dr, goal_c + dc, false);
        }
      in.hypotheses.push_back({"h" + std::to_string(i + 1), wdist(rng), std::move(g)});
    }
    Result<MapSet> maps = MapSet::Create(std::move(in));
    if (!maps.ok()) std::abort();
    Instance inst{std::move(maps).value(), start_r * size + start_c, goal_r * size + goal_c, {}};
    bool reachable = true;
    for (int i = 0; i < n && reachable; ++i) {
      Result<std::vector<double>> d = DistanceField(inst.maps.grid(i), inst.goal, o);
      if (!d.ok() || !std::isfinite((*d)[inst.start])) reachable = false;
      else inst.fields.push_back(std::move(d).value());
    }
    if (reachable) return inst;
  }
}

}  // namespace rescueplan::bench
