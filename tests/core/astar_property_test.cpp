// Property test: traditional A* and the distance field against a tiny independent Dijkstra on
// hundreds of seeded random grids (sizes 1..30, several densities), 8- and 4-connected, with and
// without corner cutting, both heuristics. The reference below shares no code with the core: its
// own move rule, an O(n^2) Dijkstra over an explicit cost matrix-free scan.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/goal_fields.h"
#include "rescueplan/core/grid.h"
#include "test_numbers.h"

namespace rescueplan {
namespace {

using testing::kInf;

// The move rule written out again, from algorithms.md §2: target inside and free; a diagonal
// (8-connected only) needs both orthogonal side cells free unless corner cutting is allowed. The
// source cell is not checked.
struct RefGrid {
  int rows, cols;
  std::vector<char> blocked;  // row-major, 1 = blocked
  bool Free(int r, int c) const {
    return r >= 0 && c >= 0 && r < rows && c < cols && !blocked[r * cols + c];
  }
  // Cost of the move a -> b, or +inf when it is not a legal single move.
  double Step(int a, int b, bool eight, bool cut) const {
    const int ar = a / cols, ac = a % cols, br = b / cols, bc = b % cols;
    const int dr = br - ar, dc = bc - ac;
    if (std::abs(dr) > 1 || std::abs(dc) > 1 || (dr == 0 && dc == 0)) return kInf;
    if (!Free(br, bc)) return kInf;
    if (dr != 0 && dc != 0) {
      if (!eight) return kInf;
      if (!cut && !(Free(ar + dr, ac) && Free(ar, ac + dc))) return kInf;
      return std::sqrt(2.0);
    }
    return 1.0;
  }
};

// Plain O(n^2) Dijkstra. Forwards (to_source false): dist[v] = shortest source -> v, the source
// may be blocked. Backwards: dist[v] = shortest v -> source, relaxing with the move v -> u.
std::vector<double> RefDijkstra(const RefGrid& g, int source, bool eight, bool cut,
                                bool to_source = false) {
  const int n = g.rows * g.cols;
  std::vector<double> dist(n, kInf);
  std::vector<bool> done(n, false);
  dist[source] = 0;
  for (;;) {
    int u = -1;
    for (int v = 0; v < n; ++v)
      if (!done[v] && dist[v] < kInf && (u < 0 || dist[v] < dist[u])) u = v;
    if (u < 0) break;
    done[u] = true;
    const int ur = u / g.cols, uc = u % g.cols;
    for (int r = std::max(0, ur - 1); r <= std::min(g.rows - 1, ur + 1); ++r)
      for (int c = std::max(0, uc - 1); c <= std::min(g.cols - 1, uc + 1); ++c) {
        const int v = r * g.cols + c;
        const double s = to_source
                             ? (g.Free(ur, uc) && g.Free(r, c) ? g.Step(v, u, eight, cut) : kInf)
                             : g.Step(u, v, eight, cut);
        if (s < kInf && dist[u] + s < dist[v]) dist[v] = dist[u] + s;
      }
  }
  return dist;
}

// Random case t: a grid (and its copy for the reference) and the move options, which cycle with
// t: 4-connected every third case, corner cutting every second (8-connected only, for the
// reference: 4-connected moves have no corner to cut).
struct Case {
  Grid grid;
  RefGrid ref{};
  int cells = 0;
  SearchOptions options;
  bool eight = true, cut = false;
};

Case RandomCase(std::mt19937_64& rng, int t) {
  std::uniform_int_distribution<int> size(1, 30);
  const int rows = size(rng), cols = size(rng);
  const double densities[] = {0.0, 0.1, 0.2, 0.3, 0.4, 0.5};
  const double density = densities[rng() % 6];
  std::bernoulli_distribution blocked(density);
  Case c;
  c.grid = Grid(rows, cols);
  c.ref = RefGrid{rows, cols, std::vector<char>(std::size_t(rows) * cols, 0)};
  c.cells = rows * cols;
  for (int k = 0; k < rows * cols; ++k) {
    const bool b = blocked(rng);
    c.grid.SetBlocked(k, b);
    c.ref.blocked[k] = b ? 1 : 0;
  }
  c.options.connectivity = (t % 3 == 2) ? Connectivity::kFour : Connectivity::kEight;
  c.options.allow_corner_cutting = (t % 2 == 1);
  c.eight = c.options.connectivity == Connectivity::kEight;
  c.cut = c.options.allow_corner_cutting && c.eight;
  return c;
}

// An independent legality and length check of a returned path.
void CheckPath(const RefGrid& g, const Path& p, int start, int goal, bool eight, bool cut,
               double length) {
  ASSERT_FALSE(p.empty());
  EXPECT_EQ(p.front(), start);
  EXPECT_EQ(p.back(), goal);
  double sum = 0;
  for (std::size_t j = 1; j < p.size(); ++j) {
    const double s = g.Step(p[j - 1], p[j], eight, cut);
    ASSERT_LT(s, kInf) << "illegal step " << j;
    sum += s;
  }
  EXPECT_NEAR(sum, length, 1e-9);
}

TEST(AStarPropertyTest, MatchesIndependentDijkstraOnRandomGrids) {
  std::mt19937_64 rng(20250101);
  AStar astar;  // one workspace for all grids: exercises resizing and generation stamps
  int searched = 0, found = 0;
  for (int t = 0; t < 600; ++t) {
    const Case c = RandomCase(rng, t);
    const int n = c.cells;
    SearchOptions o = c.options;
    o.heuristic = (t % 5 == 4) ? Heuristic::kEuclidean : Heuristic::kMoveModel;
    for (int q = 0; q < 4; ++q) {
      const int start = int(rng() % n), goal = int(rng() % n);  // start may be blocked
      const std::vector<double> ref = RefDijkstra(c.ref, start, c.eight, c.cut);
      auto r = astar.Search(c.grid, start, goal, o);
      ++searched;
      SCOPED_TRACE("grid " + std::to_string(t) + " query " + std::to_string(q));
      if (start == goal) {
        ASSERT_TRUE(r.ok());
        EXPECT_EQ(r->path, Path{start});
        continue;
      }
      if (ref[goal] == kInf) {
        ASSERT_FALSE(r.ok());
        EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
        continue;
      }
      ASSERT_TRUE(r.ok()) << r.status().ToString();
      ++found;
      EXPECT_NEAR(r->length, ref[goal], 1e-9);
      CheckPath(c.ref, r->path, start, goal, c.eight, c.cut, r->length);
      EXPECT_EQ(PathLengthCells(r->path, c.grid.cols()), r->length);
      if (!c.grid.Blocked(start)) {
        EXPECT_TRUE(PathLegal(c.grid, r->path, o));
      }
      // Determinism: the same query again gives the identical path.
      auto again = astar.Search(c.grid, start, goal, o);
      ASSERT_TRUE(again.ok());
      EXPECT_EQ(again->path, r->path);
    }
  }
  // The generator must exercise both outcomes, or the test proves little.
  EXPECT_GT(found, searched / 4);
  EXPECT_LT(found, searched);
}

TEST(AStarPropertyTest, DistanceFieldMatchesIndependentDijkstra) {
  std::mt19937_64 rng(777);
  for (int t = 0; t < 300; ++t) {
    const Case c = RandomCase(rng, t);
    const int n = c.cells;
    const SearchOptions& o = c.options;
    const int goal = int(rng() % n);
    auto d = DistanceField(c.grid, goal, o);
    ASSERT_TRUE(d.ok());
    ASSERT_EQ(int(d->size()), n);
    SCOPED_TRACE("grid " + std::to_string(t));
    if (c.grid.Blocked(goal)) {
      for (double v : *d) EXPECT_EQ(v, kInf);
      continue;
    }
    // d(v) is the distance from v to the goal over free cells: the reference relaxes
    // backwards with the move v -> u, so the field's use of symmetry is checked, not assumed.
    const std::vector<double> ref = RefDijkstra(c.ref, goal, c.eight, c.cut, /*to_source=*/true);
    for (int v = 0; v < n; ++v) {
      if (c.grid.Blocked(v)) {
        EXPECT_EQ((*d)[v], kInf) << v;
      } else if (ref[v] == kInf) {
        EXPECT_EQ((*d)[v], kInf) << v;
      } else {
        EXPECT_NEAR((*d)[v], ref[v], 1e-9) << v;
      }
    }
    // And a few cells forwards (v -> goal by a forward search from v), as a second opinion.
    for (int k = 0; k < 3; ++k) {
      const int v = int(rng() % n);
      if (c.grid.Blocked(v)) continue;
      const double fwd = RefDijkstra(c.ref, v, c.eight, c.cut)[goal];
      if (fwd == kInf) {
        EXPECT_EQ((*d)[v], kInf);
      } else {
        EXPECT_NEAR((*d)[v], fwd, 1e-9);
      }
    }
  }
}

// An exact cost a + b sqrt(2), written out again for the reference: ordered by integer squares.
struct Exact {
  std::int64_t a = 0, b = 0;
  friend bool operator<(const Exact& x, const Exact& y) {
    const std::int64_t p = x.a - y.a, q = y.b - x.b;  // x < y  <=>  p < q sqrt(2)
    if (q >= 0 && p < 0) return true;
    if (q <= 0 && p >= 0) return false;
    return q > 0 ? p * p < 2 * q * q : p * p > 2 * q * q;
  }
  friend bool operator==(const Exact& x, const Exact& y) { return x.a == y.a && x.b == y.b; }
};

// algorithms.md §3's A* written out again, slowly and literally: the open list is a std::set
// ordered by (f, h, row-major index) on exact costs; neighbours in the order N, W, E, S, NW, NE,
// SW, SE; a cost is replaced only when strictly smaller; closed cells are never reopened. Returns
// the path (empty when there is none).
std::vector<int> RefAStar(const RefGrid& g, int start, int goal, bool eight, bool cut) {
  const int n = g.rows * g.cols;
  const int kDr[8] = {-1, 0, 0, 1, -1, -1, 1, 1}, kDc[8] = {0, -1, 1, 0, -1, 1, -1, 1};
  auto h = [&](int v) {
    const std::int64_t dr = std::abs(v / g.cols - goal / g.cols);
    const std::int64_t dc = std::abs(v % g.cols - goal % g.cols);
    if (!eight) return Exact{dr + dc, 0};
    return Exact{std::max(dr, dc) - std::min(dr, dc), std::min(dr, dc)};
  };
  std::vector<Exact> cost(n);
  std::vector<bool> reached(n, false), closed(n, false);
  std::vector<int> parent(n, -1);
  using Key = std::tuple<Exact, Exact, int>;  // f, h, index
  std::set<Key> open;
  auto f_of = [&](int v) { return Exact{cost[v].a + h(v).a, cost[v].b + h(v).b}; };
  reached[start] = true;
  open.insert({f_of(start), h(start), start});
  while (!open.empty()) {
    const int u = std::get<2>(*open.begin());
    open.erase(open.begin());
    closed[u] = true;
    if (u == goal) break;
    for (int k = 0; k < (eight ? 8 : 4); ++k) {
      const int vr = u / g.cols + kDr[k], vc = u % g.cols + kDc[k];
      if (!g.Free(vr, vc)) continue;
      const bool diagonal = k >= 4;
      if (diagonal && !cut &&
          !(g.Free(u / g.cols + kDr[k], u % g.cols) && g.Free(u / g.cols, u % g.cols + kDc[k])))
        continue;
      const int v = vr * g.cols + vc;
      if (closed[v]) continue;
      const Exact c{cost[u].a + (diagonal ? 0 : 1), cost[u].b + (diagonal ? 1 : 0)};
      if (reached[v] && !(c < cost[v])) continue;
      if (reached[v]) open.erase({f_of(v), h(v), v});
      reached[v] = true;
      cost[v] = c;
      parent[v] = u;
      open.insert({f_of(v), h(v), v});
    }
  }
  if (!closed[goal]) return {};
  std::vector<int> path;
  for (int v = goal; v != -1; v = parent[v]) path.push_back(v);
  return {path.rbegin(), path.rend()};
}

// The tie rule decides every tie: A* returns exactly the reference's path, not just one of the
// same length. Open and sparse grids have many equally short paths whose double-precision sums
// differ in the last bit (1 + sqrt2 + sqrt2 against sqrt2 + sqrt2 + 1), which a search comparing
// rounded sums lets pick the path. The Euclidean heuristic is left out: its f is irrational and
// compared in floating point (docs/decisions.md).
TEST(AStarPropertyTest, TieRuleDecidesEveryTieExactly) {
  std::mt19937_64 rng(424242);
  AStar astar;
  int compared = 0;
  for (int t = 0; t < 400; ++t) {
    const Case c = RandomCase(rng, t);
    const int n = c.cells;
    const SearchOptions& o = c.options;
    for (int q = 0; q < 4; ++q) {
      const int start = int(rng() % n), goal = int(rng() % n);
      if (start == goal || c.grid.Blocked(goal)) continue;
      SCOPED_TRACE("grid " + std::to_string(t) + " query " + std::to_string(q));
      const std::vector<int> ref = RefAStar(c.ref, start, goal, c.eight, c.cut);
      auto r = astar.Search(c.grid, start, goal, o);
      if (ref.empty()) {
        EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
        continue;
      }
      ASSERT_TRUE(r.ok()) << r.status().ToString();
      EXPECT_EQ(r->path, Path(ref.begin(), ref.end()));
      ++compared;
    }
  }
  EXPECT_GT(compared, 500);
}

// The distance field and GoalField hold the same exact minimum and round it once the same way
// (a + b * kSqrt2), so their values agree bit for bit, not just within 1e-9.
TEST(AStarPropertyTest, DistanceFieldEqualsGoalFieldBitForBit) {
  std::mt19937_64 rng(99);
  for (int t = 0; t < 200; ++t) {
    const Case c = RandomCase(rng, t);
    const SearchOptions& o = c.options;
    const int goal = int(rng() % c.cells);
    auto d = DistanceField(c.grid, goal, o);
    auto f = GoalField::Compute(c.grid, goal, o);
    ASSERT_TRUE(d.ok() && f.ok());
    SCOPED_TRACE("grid " + std::to_string(t));
    EXPECT_EQ(*d, f->distances());
  }
}

// The batched fields equal the one-at-a-time fields entry for entry (the shared scratch carries
// nothing from one grid to the next), for map-set-like grids: one fixed layer, per-grid extras.
TEST(AStarPropertyTest, BatchedDistanceFieldsEqualOneAtATime) {
  std::mt19937_64 rng(5150);
  for (int t = 0; t < 60; ++t) {
    const Case base = RandomCase(rng, t);
    const int rows = base.grid.rows(), cols = base.grid.cols(), n = rows * cols;
    std::vector<Grid> grids(1 + rng() % 6, base.grid);
    std::bernoulli_distribution extra(0.15);
    for (Grid& g : grids)
      for (int k = 0; k < n; ++k)
        if (extra(rng)) g.SetBlocked(k, true);
    std::vector<const Grid*> ptrs;
    for (const Grid& g : grids) ptrs.push_back(&g);
    const SearchOptions& o = base.options;
    const int goal = int(rng() % n);
    auto batch = DistanceFields(ptrs, goal, o);
    ASSERT_TRUE(batch.ok()) << batch.status().ToString();
    ASSERT_EQ(batch->size(), grids.size());
    SCOPED_TRACE("case " + std::to_string(t));
    for (std::size_t i = 0; i < grids.size(); ++i) {
      auto one = DistanceField(grids[i], goal, o);
      ASSERT_TRUE(one.ok());
      EXPECT_EQ((*batch)[i], *one) << "grid " << i;
    }
  }
}

TEST(AStarPropertyTest, BatchedDistanceFieldsRejectBadInput) {
  const Grid a(3, 4), b(4, 3);
  auto sizes = DistanceFields({&a, &b}, 0, SearchOptions());
  ASSERT_FALSE(sizes.ok());
  EXPECT_EQ(sizes.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(sizes.status().message().find("grid 1 is 4 x 3"), std::string::npos)
      << sizes.status().message();
  auto goal = DistanceFields({&a, &a}, 12, SearchOptions());
  EXPECT_EQ(goal.status().code(), StatusCode::kInvalidArgument);
  auto none = DistanceFields({}, 0, SearchOptions());
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
  auto stopped =
      DistanceFields({&a, &a}, 0, SearchOptions(), [] { return Status::Cancelled("stop"); });
  EXPECT_EQ(stopped.status().code(), StatusCode::kCancelled);
}

}  // namespace
}  // namespace rescueplan
