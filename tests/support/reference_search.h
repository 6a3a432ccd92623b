// ReferenceDistances: an independent reference for the core's searches, written from
// algorithms.md §2 alone (not the core's A* or distance fields): a textbook heap Dijkstra in long
// double over the legal moves of one grid, with its own move rule (target inside and free; a
// diagonal, 8-connected only, needs both orthogonal side cells free unless corner cutting is
// allowed). Legal moves are symmetric, so the distance from `source` to v is also v's distance to
// `source`. Header-only, without gtest: the benchmarks may include it too.
#pragma once

#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <utility>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/options.h"
#include "test_numbers.h"

namespace rescueplan::testing {

// Shortest-path length from `source` to every cell of `g` (+inf where there is no path, and
// everywhere when `source` is blocked).
inline std::vector<double> ReferenceDistances(const Grid& g, int source, const SearchOptions& o) {
  const int n = int(g.size());
  if (g.Blocked(source)) return std::vector<double>(n, kInf);
  std::vector<long double> d(n, std::numeric_limits<long double>::infinity());
  using Item = std::pair<long double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> pq;
  d[source] = 0;
  pq.push({0, source});
  const int moves = o.connectivity == Connectivity::kEight ? 8 : 4;
  const int dr[8] = {-1, 0, 0, 1, -1, -1, 1, 1};
  const int dc[8] = {0, -1, 1, 0, -1, 1, -1, 1};
  while (!pq.empty()) {
    auto [du, u] = pq.top();
    pq.pop();
    if (du > d[u]) continue;
    const int r = u / g.cols(), c = u % g.cols();
    for (int k = 0; k < moves; ++k) {
      const int nr = r + dr[k], nc = c + dc[k];
      if (nr < 0 || nc < 0 || nr >= g.rows() || nc >= g.cols() || g.Blocked(nr, nc)) continue;
      const bool diag = dr[k] != 0 && dc[k] != 0;
      if (diag && !o.allow_corner_cutting && (g.Blocked(nr, c) || g.Blocked(r, nc))) continue;
      const long double nd = du + (diag ? std::sqrt(2.0L) : 1.0L);
      if (nd < d[nr * g.cols() + nc]) {
        d[nr * g.cols() + nc] = nd;
        pq.push({nd, nr * g.cols() + nc});
      }
    }
  }
  return std::vector<double>(d.begin(), d.end());
}

}  // namespace rescueplan::testing
