// The fused search (algorithms.md §4) against a plain reference written here from the contract text
// alone: one hypothesis at a time, Grid::MoveLegal for legality, an explicit scan of n's 8
// neighbours for the replacement rule, a std::priority_queue for the open list. The production code
// computes the same thing with bit masks and a shared replacement walk; on seeded random map sets
// both must give the same planning path, the same g vector and the same number of expansions.
//
// The only thing copied from the production code is the order in which E = sum_i w_i cand_i is
// summed (four partial sums), because ties in f are compared exactly and a different rounding of
// E could legitimately pick another of several equally good paths.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <random>
#include <vector>

#include "rescueplan/core/fused_astar.h"
#include "rescueplan/core/map_set.h"
#include "core_builders.h"
#include "test_numbers.h"

namespace rescueplan {
namespace {

using testing::kInf;

double SumInProductionOrder(const std::vector<double>& w, const std::vector<double>& x) {
  const int n = int(w.size());
  double a[4] = {0, 0, 0, 0};
  int i = 0;
  for (; i + 4 <= n; i += 4)
    for (int k = 0; k < 4; ++k) a[k] += w[i + k] * x[i + k];
  for (; i < n; ++i) a[0] += w[i] * x[i];
  return (a[0] + a[1]) + (a[2] + a[3]);
}

struct RefResult {
  bool found = false;
  Path path;
  std::vector<double> g;
  std::uint64_t expansions = 0;
};

RefResult ReferenceFused(const MapSet& m, int start, int goal, const SearchOptions& o,
                         double gamma) {
  const int rows = m.rows(), cols = m.cols(), n_hyp = m.size();
  const int cells = rows * cols;
  const bool cut = o.allow_corner_cutting;
  const int moves = o.connectivity == Connectivity::kEight ? 8 : 4;
  std::vector<double> w(n_hyp);
  for (int i = 0; i < n_hyp; ++i) w[i] = m.weight(i);
  auto h = [&](int cell) {
    return HeuristicDistance(goal / cols - cell / cols, goal % cols - cell % cols, o);
  };
  std::vector<std::vector<double>> g(cells);
  std::vector<double> eg(cells, kInf);
  std::vector<int> parent(cells, -1);
  std::vector<char> closed(cells, 0);
  struct Entry {
    double f, h;
    int cell;
    bool operator>(const Entry& b) const {
      if (f != b.f) return f > b.f;
      if (h != b.h) return h > b.h;
      return cell > b.cell;
    }
  };
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  g[start].assign(n_hyp, 0.0);
  eg[start] = 0;
  open.push({h(start), h(start), start});
  RefResult out;
  while (!open.empty()) {
    const Entry top = open.top();
    open.pop();
    const int p = top.cell;
    if (closed[p]) continue;
    closed[p] = 1;
    ++out.expansions;
    if (p == goal) {
      out.found = true;
      for (int c = goal; c != -1; c = parent[c]) out.path.insert(out.path.begin(), c);
      out.g = g[goal];
      return out;
    }
    const int pr = p / cols, pc = p % cols;
    for (int k = 0; k < moves; ++k) {
      const int dr = kNeighbourOffsets[k].dr, dc = kNeighbourOffsets[k].dc;
      const int nr = pr + dr, nc = pc + dc;
      if (nr < 0 || nc < 0 || nr >= rows || nc >= cols) continue;
      const int n = nr * cols + nc;
      if (closed[n]) continue;
      bool legal_somewhere = false;
      for (int i = 0; i < n_hyp; ++i) legal_somewhere |= m.grid(i).MoveLegal(pr, pc, dr, dc, cut);
      if (!legal_somewhere) continue;
      const bool diagonal = dr != 0 && dc != 0;
      std::vector<double> cand(n_hyp);
      bool finite = true;
      for (int i = 0; i < n_hyp; ++i) {
        const Grid& gi = m.grid(i);
        const double gp = g[p][i];
        if (gi.MoveLegal(pr, pc, dr, dc, cut)) {
          cand[i] = gp + (diagonal ? kSqrt2 : 1.0);
          continue;
        }
        if (diagonal && !cut && !gi.Blocked(nr, nc) &&
            gi.Blocked(pr + dr, pc) != gi.Blocked(pr, pc + dc)) {
          cand[i] = gamma * (gp + 1.0 + 1.0);  // d(p, s) + d(s, n), both straight
          continue;
        }
        // Replacement: n's 8 neighbours, inside, free in i, not closed, not p nor next to p;
        // least h, then lower index.
        int best = -1;
        double best_h = kInf;
        for (int rr = nr - 1; rr <= nr + 1; ++rr) {
          for (int rc = nc - 1; rc <= nc + 1; ++rc) {
            if (rr == nr && rc == nc) continue;
            if (rr < 0 || rc < 0 || rr >= rows || rc >= cols) continue;
            if (gi.Blocked(rr, rc)) continue;
            const int r = rr * cols + rc;
            if (closed[r]) continue;
            if (std::abs(rr - pr) <= 1 && std::abs(rc - pc) <= 1) continue;
            const double hr = h(r);
            if (best < 0 || hr < best_h || (hr == best_h && r < best)) {
              best = r;
              best_h = hr;
            }
          }
        }
        if (best < 0) {
          finite = false;
          break;
        }
        cand[i] = gamma * (gp + MoveDistance(best / cols - pr, best % cols - pc, o.connectivity));
      }
      if (!finite) continue;
      const double e = SumInProductionOrder(w, cand);
      if (!(e < eg[n] - kCostEpsilon)) continue;
      g[n] = cand;
      eg[n] = e;
      parent[n] = p;
      open.push({e + h(n), h(n), n});
    }
  }
  return out;
}

MapSet RandomMapSet(std::mt19937& rng, int n_hyp, int* start, int* goal) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int rows = 4 + int(u(rng) * 22), cols = 4 + int(u(rng) * 22);
  const double fixed_density = 0.25 * u(rng), random_density = 0.3 * u(rng);
  Grid fixed(rows, cols);
  for (int c = 0; c < rows * cols; ++c) fixed.SetBlocked(c, u(rng) < fixed_density);
  MapSetInput in;
  in.rows = rows;
  in.cols = cols;
  in.normalise_weights = true;
  *start = int(u(rng) * rows * cols);
  *goal = int(u(rng) * rows * cols);
  for (int k = 0; k < n_hyp; ++k) {
    Hypothesis h;
    h.weight = 0.05 + u(rng);
    h.grid = fixed;
    for (int c = 0; c < rows * cols; ++c)
      if (u(rng) < random_density) h.grid.SetBlocked(c, true);
    // Rectangles make random obstacles thicker than one cell (algorithms.md §4.5 cases).
    for (int q = int(u(rng) * 3); q > 0; --q) {
      const int r0 = int(u(rng) * rows), c0 = int(u(rng) * cols);
      for (int r = r0; r < std::min(rows, r0 + 3); ++r)
        for (int c = c0; c < std::min(cols, c0 + 2); ++c) h.grid.SetBlocked(r, c, true);
    }
    h.grid.SetBlocked(*start, false);
    h.grid.SetBlocked(*goal, false);
    in.hypotheses.push_back(std::move(h));
  }
  return testing::Valid(MapSet::Create(std::move(in)));
}

TEST(FusedAStarReferenceTest, MatchesThePlainReferenceOnRandomMapSets) {
  std::mt19937 rng(31337);
  FusedAStar fused;  // one workspace for every case: reuse must not leak state
  int found = 0, not_found = 0;
  for (int t = 0; t < 600; ++t) {
    const int n_hyp = 1 + t % 10;
    int start = 0, goal = 0;
    MapSet maps = RandomMapSet(rng, n_hyp, &start, &goal);
    SearchOptions o;
    if (t % 4 == 1) o.connectivity = Connectivity::kFour;
    if (t % 3 == 2) o.allow_corner_cutting = true;
    if (t % 5 == 4) o.heuristic = Heuristic::kEuclidean;
    const double gamma = 1.0 + 0.2 * (t % 4);
    RefResult ref = ReferenceFused(maps, start, goal, o, gamma);
    auto got = fused.Search(maps, start, goal, o, gamma);
    ASSERT_EQ(got.ok(), ref.found) << "case " << t << ": " << got.status().ToString();
    if (!ref.found) {
      EXPECT_EQ(got.status().code(), StatusCode::kNotFound);
      ++not_found;
      continue;
    }
    ++found;
    EXPECT_EQ(got->planning_path, ref.path) << "case " << t;
    EXPECT_EQ(got->g, ref.g) << "case " << t;
    EXPECT_EQ(got->expansions, ref.expansions) << "case " << t;
  }
  // Both outcomes occur often enough for the comparison to mean something.
  EXPECT_GT(found, 300);
  EXPECT_GT(not_found, 10);
}

}  // namespace
}  // namespace rescueplan
