// GateMaps: the constructed worst case of the exact strategy's state count (algorithms.md §7.1),
// shared by its tests (tests/core/exact_test.cpp) and its benchmark (bench/exact_bench.cpp).
// Header-only, without gtest.
//
// n + 2 hypotheses of equal weight, named "h0", "h1", ... Gates: wall k (k < n, column 6k + 2)
// has two openings, rows 2 and 4, equally far from the centre row 3, and a fixed block three
// columns on (rows 2 and 4) sends every path back to row 3, so the choice at each gate is free;
// hypothesis k blocks the top opening of wall k. Passing it kills k at no expected cost (the
// survivors move optimally, so f does not change), so the search meets every subset of dead gate
// hypotheses. A trap after the gates makes the heuristic too low whatever died there: two long
// corridors (rows 0 and 6) lead to the goal, the top one blocked near its end in hypothesis n, the
// bottom one in hypothesis n + 1. So all 2^n equal-f alive subsets are expanded before the goal.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/status.h"

namespace rescueplan::testing {

// The map set for n gates; *start is the left end of row 3, *goal its right end.
inline Result<MapSet> GateMaps(int n, int* start, int* goal) {
  const int rows = 7, gates = 6 * n + 2, trap = 12, cols = gates + trap + 1;
  std::vector<std::string> base(rows, std::string(cols, '#'));
  for (int c = 0; c < gates; ++c)
    for (int r = 2; r <= 4; ++r) base[r][c] = '.';
  for (int k = 0; k < n; ++k) {
    const int c = 6 * k + 2;
    base[3][c] = '#';
    base[2][c + 3] = base[4][c + 3] = '#';
  }
  for (int r = 0; r < rows; ++r) base[r][gates] = base[r][cols - 1] = '.';
  for (int c = gates; c < cols; ++c) base[0][c] = base[6][c] = '.';
  MapSetInput in;
  in.rows = rows;
  in.cols = cols;
  in.normalise_weights = true;
  for (int k = 0; k < n + 2; ++k) {
    std::vector<std::string> t = base;
    if (k < n) t[2][6 * k + 2] = '#';
    if (k == n) t[0][cols - 3] = '#';
    if (k == n + 1) t[6][cols - 3] = '#';
    Result<Grid> g = Grid::FromText(t);
    if (!g.ok()) return g.status();
    in.hypotheses.push_back({"h" + std::to_string(k), 1.0, std::move(g).value()});
  }
  *start = 3 * cols + 0;
  *goal = 3 * cols + cols - 1;
  return MapSet::Create(std::move(in));
}

}  // namespace rescueplan::testing
