// Tests of the exact strategy (algorithms.md §7.1). The expected values come from references
// written here, independent of the core: a Dijkstra distance field, a replan evaluator of L_w
// (algorithms.md §5 replan, algorithms.md §6 Formula 9) and a brute-force enumeration of every
// admissible path (revisits allowed).
#include "rescueplan/core/exact.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <random>
#include <string>
#include <vector>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/fused_astar.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/repair.h"
#include "core_builders.h"
#include "gate_maps.h"
#include "test_numbers.h"

namespace rescueplan {
namespace {

using testing::kInf;
using testing::kTol;

// ---------------------------------------------------------------- independent references

// A world as the references see it: row-major blocked flags.
struct RefWorld {
  int rows = 0, cols = 0;
  std::vector<std::vector<std::uint8_t>> blocked;  // per hypothesis
  std::vector<double> weight;
  bool eight = true;
  bool cut = false;
};

RefWorld RefOf(const MapSet& maps, const SearchOptions& o) {
  RefWorld w;
  w.rows = maps.rows();
  w.cols = maps.cols();
  for (int i = 0; i < maps.size(); ++i) {
    w.blocked.push_back(maps.grid(i).data());
    w.weight.push_back(maps.weight(i));
  }
  w.eight = o.connectivity == Connectivity::kEight;
  w.cut = o.allow_corner_cutting;
  return w;
}

struct Move {
  int dr, dc;
};
std::vector<Move> Moves(const RefWorld& w) {
  std::vector<Move> m = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}};
  if (w.eight) m.insert(m.end(), {{-1, -1}, {-1, 1}, {1, -1}, {1, 1}});
  return m;
}

bool RefFree(const RefWorld& w, int i, int r, int c) {
  return r >= 0 && c >= 0 && r < w.rows && c < w.cols && !w.blocked[i][r * w.cols + c];
}

// Move (r, c) -> (r + dr, c + dc) legal in hypothesis i (algorithms.md §2: no corner cutting by
// default).
bool RefLegal(const RefWorld& w, int i, int r, int c, int dr, int dc) {
  if (!RefFree(w, i, r + dr, c + dc)) return false;
  if (dr != 0 && dc != 0 && !w.cut) return RefFree(w, i, r + dr, c) && RefFree(w, i, r, c + dc);
  return true;
}

bool RefLegalStep(const RefWorld& w, int i, int from, int to) {
  const int r = from / w.cols, c = from % w.cols;
  return RefLegal(w, i, r, c, to / w.cols - r, to % w.cols - c);
}

double StepLength(const RefWorld& w, int from, int to) {
  const int dr = std::abs(to / w.cols - from / w.cols), dc = std::abs(to % w.cols - from % w.cols);
  return dr + dc == 2 ? std::sqrt(2.0) : 1.0;
}

// Distance to the goal in hypothesis i from every cell, by a textbook Dijkstra over legal moves
// v -> u (checked in that direction, so no symmetry is assumed).
std::vector<double> RefDistance(const RefWorld& w, int i, int goal) {
  std::vector<double> d(std::size_t(w.rows) * w.cols, kInf);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> pq;
  d[goal] = 0;
  pq.push({0, goal});
  while (!pq.empty()) {
    auto [du, u] = pq.top();
    pq.pop();
    if (du > d[u]) continue;
    const int ur = u / w.cols, uc = u % w.cols;
    for (const Move& m : Moves(w)) {
      const int vr = ur + m.dr, vc = uc + m.dc;
      if (!RefFree(w, i, vr, vc)) continue;
      if (!RefLegal(w, i, vr, vc, -m.dr, -m.dc)) continue;
      const int v = vr * w.cols + vc;
      const double nd = du + StepLength(w, v, u);
      if (nd < d[v]) {
        d[v] = nd;
        pq.push({nd, v});
      }
    }
  }
  return d;
}

std::vector<std::vector<double>> RefDistances(const RefWorld& w, int goal) {
  std::vector<std::vector<double>> d;
  for (std::size_t i = 0; i < w.blocked.size(); ++i) d.push_back(RefDistance(w, int(i), goal));
  return d;
}

// L(obs_path_i) under replan for every hypothesis: drive until the first illegal step, then the
// hypothesis' own distance from there (algorithms.md §5 replan).
std::vector<double> RefReplanLengths(const RefWorld& w, const std::vector<std::vector<double>>& d,
                                     const Path& p) {
  std::vector<double> out;
  for (std::size_t i = 0; i < w.blocked.size(); ++i) {
    double len = 0;
    bool conflicted = false;
    for (std::size_t j = 1; j < p.size(); ++j) {
      if (!RefLegalStep(w, int(i), p[j - 1], p[j])) {
        out.push_back(len + d[i][p[j - 1]]);
        conflicted = true;
        break;
      }
      len += StepLength(w, p[j - 1], p[j]);
    }
    if (!conflicted) out.push_back(len);
  }
  return out;
}

double RefWeighted(const RefWorld& w, const std::vector<std::vector<double>>& d, const Path& p) {
  const std::vector<double> l = RefReplanLengths(w, d, p);
  double s = 0;
  for (std::size_t i = 0; i < l.size(); ++i) s += w.weight[i] * l[i];
  return s;
}

// algorithms.md §7.1's admissible paths: every step legal in at least one hypothesis not yet
// conflicted.
bool RefAdmissible(const RefWorld& w, const Path& p) {
  std::vector<bool> alive(w.blocked.size(), true);
  for (std::size_t j = 1; j < p.size(); ++j) {
    const int dr = std::abs(p[j] / w.cols - p[j - 1] / w.cols);
    const int dc = std::abs(p[j] % w.cols - p[j - 1] % w.cols);
    if (dr > 1 || dc > 1 || dr + dc == 0 || (!w.eight && dr + dc == 2)) return false;
    bool any = false;
    for (std::size_t i = 0; i < alive.size(); ++i) {
      if (!alive[i]) continue;
      if (RefLegalStep(w, int(i), p[j - 1], p[j])) any = true;
      else alive[i] = false;
    }
    if (!any) return false;
  }
  return true;
}

double RefPathLength(const RefWorld& w, const Path& p) {
  double s = 0;
  for (std::size_t j = 1; j < p.size(); ++j) s += StepLength(w, p[j - 1], p[j]);
  return s;
}

// The least L_w over all admissible paths from start that end at the goal and drive at most
// `max_len`, by depth-first enumeration with revisits. Branch and bound keeps it small: a prefix
// can end no lower than dead + sum_alive w_i (len + d_i(c)), so prefixes at or above the best
// found are dropped (this bound is what any completion costs at least; it prunes no optimum).
struct BruteForce {
  const RefWorld& w;
  const std::vector<std::vector<double>>& d;
  int goal;
  double max_len;
  double best = kInf;
  std::uint64_t visited = 0;

  void Run(int cell, std::vector<bool>& alive, double len, double dead) {
    ++visited;
    double lb = dead;
    for (std::size_t i = 0; i < alive.size(); ++i)
      if (alive[i]) lb += w.weight[i] * (len + d[i][cell]);
    if (lb >= best - 1e-12) return;
    if (cell == goal) {
      best = lb;  // at the goal the bound is the exact total (d_i(goal) = 0)
      return;
    }
    const int r = cell / w.cols, c = cell % w.cols;
    for (const Move& m : Moves(w)) {
      const int nr = r + m.dr, nc = c + m.dc;
      if (nr < 0 || nc < 0 || nr >= w.rows || nc >= w.cols) continue;
      const int n = nr * w.cols + nc;
      const double step = StepLength(w, cell, n);
      if (len + step > max_len + 1e-12) continue;
      std::vector<bool> next = alive;
      double ndead = dead;
      bool any = false;
      for (std::size_t i = 0; i < alive.size(); ++i) {
        if (!alive[i]) continue;
        if (RefLegal(w, int(i), r, c, m.dr, m.dc)) {
          any = true;
        } else {
          next[i] = false;
          ndead += w.weight[i] * (len + d[i][cell]);
        }
      }
      if (!any) continue;
      Run(n, next, len + step, ndead);
    }
  }
};

// ---------------------------------------------------------------- scenario helpers

MapSet NormalisedTextMaps(const std::vector<std::vector<std::string>>& texts,
                          const std::vector<double>& weights) {
  MapSetInput in;
  for (std::size_t i = 0; i < texts.size(); ++i) {
    const Grid g = testing::TextGrid(texts[i]);
    in.rows = g.rows();
    in.cols = g.cols();
    in.hypotheses.push_back({"h" + std::to_string(i), weights[i], g});
  }
  in.normalise_weights = true;
  return testing::Valid(MapSet::Create(std::move(in)));
}

// A seeded random map set: fixed obstacles plus a few random rectangles per hypothesis, with a
// start and goal free and connected in every hypothesis. Returns false when the draw failed.
struct ExactScenario {
  MapSetInput input;
  int start = 0, goal = 0;
};

bool DrawExactScenario(std::mt19937& rng, int rows, int cols, int n, double fixed_density,
                       int max_rects, int max_side, ExactScenario* out) {
  std::uniform_real_distribution<double> u01(0, 1);
  std::uniform_int_distribution<int> rr(0, rows - 1), rc(0, cols - 1);
  std::uniform_int_distribution<int> rects(1, max_rects), side(1, max_side);
  Grid fixed(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) fixed.SetBlocked(r, c, u01(rng) < fixed_density);
  MapSetInput in;
  in.rows = rows;
  in.cols = cols;
  in.normalise_weights = true;
  for (int i = 0; i < n; ++i) {
    Grid g = fixed;
    const int k = rects(rng);
    for (int q = 0; q < k; ++q) {
      const int r0 = rr(rng), c0 = rc(rng), h = side(rng), wd = side(rng);
      for (int r = r0; r < std::min(rows, r0 + h); ++r)
        for (int c = c0; c < std::min(cols, c0 + wd); ++c) g.SetBlocked(r, c, true);
    }
    in.hypotheses.push_back({"h" + std::to_string(i), 0.1 + u01(rng), g});
  }
  for (int attempt = 0; attempt < 20; ++attempt) {
    const int s = rr(rng) * cols + rc(rng), t = rr(rng) * cols + rc(rng);
    if (s == t) continue;
    bool ok = true;
    RefWorld w;
    w.rows = rows;
    w.cols = cols;
    for (const Hypothesis& h : in.hypotheses) {
      w.blocked.push_back(h.grid.data());
      w.weight.push_back(h.weight);
    }
    for (int i = 0; i < n && ok; ++i) {
      if (w.blocked[i][s] || w.blocked[i][t]) ok = false;
      else if (!std::isfinite(RefDistance(w, i, t)[s])) ok = false;
    }
    if (!ok) continue;
    out->input = std::move(in);
    out->start = s;
    out->goal = t;
    return true;
  }
  return false;
}

MapSet Build(const ExactScenario& sc) { return testing::Valid(MapSet::Create(sc.input)); }

// Checks every property of one exact result that holds regardless of the instance.
void ExpectWellFormed(const MapSet& maps, int start, int goal, const SearchOptions& o,
                      const ExactResult& r) {
  const RefWorld w = RefOf(maps, o);
  ASSERT_GE(r.planning_path.size(), 2u);
  EXPECT_EQ(r.planning_path.front(), start);
  EXPECT_EQ(r.planning_path.back(), goal);
  EXPECT_TRUE(RefAdmissible(w, r.planning_path));
  const auto d = RefDistances(w, goal);
  EXPECT_NEAR(r.weighted_length, RefWeighted(w, d, r.planning_path), kTol);
  double bound = 0;
  for (int i = 0; i < maps.size(); ++i) bound += w.weight[i] * d[i][start];
  EXPECT_GE(r.weighted_length, bound - kTol);  // never below the clairvoyant bound B
  EXPECT_GE(r.states, r.expansions);
  EXPECT_GE(r.expansions, r.planning_path.size());
}

// ---------------------------------------------------------------- tests

TEST(ExactPlanTest, OneHypothesisGivesTheShortestPathLength) {
  const MapSet maps = NormalisedTextMaps({{
                                             "......",
                                             ".####.",
                                             ".#..#.",
                                             ".#..#.",
                                             "......",
                                         }},
                                         {1.0});
  const SearchOptions o;
  const int start = 2 * 6 + 2, goal = 0;
  // By hand: (2,2) leaves its box downwards; the corner rule forbids (3,2)->(4,1) and
  // (4,1)->(3,0) (side (3,1) is a wall), so the way is (3,2) (4,2) (4,1) (4,0) (3,0) (2,0) (1,0)
  // (0,0): 8 straight steps.
  Result<ExactResult> r = ExactPlan(maps, start, goal, o, 1000);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_NEAR(r->weighted_length, 8.0, kTol);
  AStar astar;
  Result<SearchResult> a = astar.Search(maps.grid(0), start, goal, o);
  ASSERT_TRUE(a.ok());
  EXPECT_NEAR(r->weighted_length, a->length, kTol);
  const RefWorld w = RefOf(maps, o);
  EXPECT_NEAR(RefPathLength(w, r->planning_path), r->weighted_length, kTol);
  ExpectWellFormed(maps, start, goal, o, *r);
}

TEST(ExactPlanTest, IdenticalHypothesesGiveTheShortestPathLength) {
  const std::vector<std::string> text = {
      "........", "..####..", "..#.....", "..#.###.", "....#...", "........",
  };
  for (int n : {2, 5, 17}) {
    const MapSet maps = NormalisedTextMaps(std::vector<std::vector<std::string>>(n, text),
                                           std::vector<double>(n, 1.0));
    const SearchOptions o;
    const int start = 5 * 8 + 0, goal = 2 * 8 + 3;
    Result<ExactResult> r = ExactPlan(maps, start, goal, o, 100000);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    const RefWorld w = RefOf(maps, o);
    EXPECT_NEAR(r->weighted_length, RefDistance(w, 0, goal)[start], kTol) << n;
    // Nobody can die without all dying, so the path is legal in every hypothesis.
    EXPECT_TRUE(PathLegal(maps.grid(0), r->planning_path, o));
    ExpectWellFormed(maps, start, goal, o, *r);
  }
}

// A hand-derived two-hypothesis case: two corridors from (1,0) to (1,6), the top one (length 6)
// blocked at (1,4) in hypothesis B, the bottom one (1 + 1 + 6 + 1 + 1 = 10) free in both. The
// corner rule forbids every diagonal between the corridors (the wall row 2 is a side of each).
// Top plan: A drives 6; B drives 3 to (1,3), finds (1,4) blocked and replans back along the top
// (3), down (2), along the bottom (6), up (2): 3 + 13 = 16. Any admissible path is, for L_w,
// one of these two (B can only learn of the block at (1,3)), so
//   weights 0.5/0.5: top 11, bottom 10  -> 10;   weights 0.8/0.2: top 8, bottom 10 -> 8.
TEST(ExactPlanTest, HandBuiltCorridorChoice) {
  const std::vector<std::string> a = {
      "#######", ".......", ".#####.", ".......", "#######",
  };
  std::vector<std::string> b = a;
  b[1][4] = '#';
  const SearchOptions o;
  const int start = 1 * 7 + 0, goal = 1 * 7 + 6;
  for (auto [wa, expected] : {std::pair{0.5, 10.0}, std::pair{0.8, 8.0}}) {
    const MapSet maps = NormalisedTextMaps({a, b}, {wa, 1 - wa});
    Result<ExactResult> r = ExactPlan(maps, start, goal, o, 1000);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_NEAR(r->weighted_length, expected, 1e-6) << "weight of A " << wa;
    ExpectWellFormed(maps, start, goal, o, *r);
  }
}

// Exact's path may revisit a cell (algorithms.md §7.1): probing a dead end that only one hypothesis
// blocks tells the robot which world it is in. S = (1,0), G = (1,6). Hypothesis A: the top
// corridor (length 6) is open and (0,0) is a free dead end above S. Hypothesis B: (0,0) and
// (1,5) are blocked, so B must take the bottom way (2 + 6 + 2 = 10; the corner rule forbids the
// diagonals past row 2's wall). Weights 0.5/0.5, by hand:
//   top:    A 6, B drives 4 to (1,4), replans back 4 and round 10: 18  -> L_w 12;
//   bottom: both 10                                                   -> L_w 10;
//   probe:  S -> (0,0) is illegal in B, which replans from S (10); A comes back through S
//           and takes the top: 1 + 1 + 6 = 8                           -> L_w 9.
// The clairvoyant bound is 8; 9 is the least (A pays the 2-step probe), and it needs S twice.
TEST(ExactPlanTest, ProbingADeadEndRevisitsACell) {
  const std::vector<std::string> a = {
      ".######",
      ".......",
      ".#####.",
      ".......",
  };
  std::vector<std::string> b = a;
  b[0][0] = '#';
  b[1][5] = '#';
  const MapSet maps = NormalisedTextMaps({a, b}, {0.5, 0.5});
  const int start = 1 * 7 + 0, goal = 1 * 7 + 6;
  for (Connectivity conn : {Connectivity::kEight, Connectivity::kFour}) {
    SearchOptions o;
    o.connectivity = conn;
    Result<ExactResult> r = ExactPlan(maps, start, goal, o, 1000);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_NEAR(r->weighted_length, 9.0, 1e-9);
    const Path& p = r->planning_path;
    EXPECT_EQ(std::count(p.begin(), p.end(), start), 2);
    ASSERT_GE(p.size(), 3u);
    EXPECT_EQ(p[1], 0);  // the probe cell (0,0)
    ExpectWellFormed(maps, start, goal, o, *r);
  }
}

// The core check: exact equals the brute-force optimum over all admissible paths.
TEST(ExactPlanTest, MatchesBruteForceOnTinyRandomGrids) {
  std::mt19937 rng(20261214);
  int checked = 0, improved = 0;
  for (int trial = 0; trial < 400 && checked < 120; ++trial) {
    const int rows = 5 + int(rng() % 2), cols = 5 + int(rng() % 2), n = 2 + int(rng() % 2);
    ExactScenario sc;
    if (!DrawExactScenario(rng, rows, cols, n, 0.12, 2, 2, &sc)) continue;
    const MapSet maps = Build(sc);
    SearchOptions o;
    if (trial % 5 == 4) o.connectivity = Connectivity::kFour;
    if (trial % 7 == 6) o.allow_corner_cutting = true;
    const RefWorld w = RefOf(maps, o);
    const auto d = RefDistances(w, sc.goal);

    // An upper bound U on the optimum: L_w of hypothesis 0's own shortest path. At the goal at
    // least one hypothesis of weight >= w_min is alive and has driven the whole path, so an
    // optimal path drives at most U / w_min: the enumeration bound below cannot cut it off.
    AStar astar;
    Result<SearchResult> a0 = astar.Search(maps.grid(0), sc.start, sc.goal, o);
    ASSERT_TRUE(a0.ok());
    const double upper = RefWeighted(w, d, a0->path);
    const double w_min = *std::min_element(w.weight.begin(), w.weight.end());
    const double max_len = upper / w_min + 1e-6;

    BruteForce bf{w, d, sc.goal, max_len};
    bf.best = upper + 1e-9;  // a path achieving `upper` exists, so the optimum is <= it
    std::vector<bool> alive(n, true);
    bf.Run(sc.start, alive, 0, 0);
    const double optimum = std::min(bf.best, upper);

    Result<ExactResult> r = ExactPlan(maps, sc.start, sc.goal, o, 1'000'000);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_NEAR(r->weighted_length, optimum, kTol) << "trial " << trial;
    EXPECT_LE(RefPathLength(w, r->planning_path), max_len);
    if (optimum < upper - 1e-6) ++improved;
    ExpectWellFormed(maps, sc.start, sc.goal, o, *r);
    ++checked;
  }
  EXPECT_GE(checked, 100);
  // The enumeration found something better than hypothesis 0's own path in some trials, so the
  // comparison is not trivially met by the starting bound.
  EXPECT_GT(improved, 10);
}

// Exact's L_w equals the weights times the lengths of its path repaired by RepairPath(replan).
TEST(ExactPlanTest, WeightedLengthMatchesReplanRepair) {
  std::mt19937 rng(77);
  int checked = 0;
  for (int trial = 0; trial < 100 && checked < 40; ++trial) {
    ExactScenario sc;
    if (!DrawExactScenario(rng, 12, 14, 2 + int(rng() % 4), 0.1, 4, 3, &sc)) continue;
    const MapSet maps = Build(sc);
    const SearchOptions o;
    Result<ExactResult> r = ExactPlan(maps, sc.start, sc.goal, o, 1'000'000);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    AStar ws;
    double lw = 0;
    for (int i = 0; i < maps.size(); ++i) {
      Result<RepairResult> rep =
          RepairPath(maps.grid(i), r->planning_path, RepairRule::kReplan, o, ws);
      ASSERT_TRUE(rep.ok()) << rep.status().ToString();
      EXPECT_TRUE(PathLegal(maps.grid(i), rep->obs_path, o));
      lw += maps.weight(i) * rep->length;
    }
    EXPECT_NEAR(r->weighted_length, lw, kTol) << "trial " << trial;
    ++checked;
  }
  EXPECT_GE(checked, 30);
}

// Exact is no worse than any other plan that it could have chosen (every step legal in a
// still-alive hypothesis), and no better than the clairvoyant bound.
TEST(ExactPlanTest, NoWorseThanOtherStrategiesOnRandomScenarios) {
  std::mt19937 rng(4242);
  int scenarios = 0, compared = 0, skipped = 0, strictly_better = 0;
  for (int trial = 0; trial < 600 && scenarios < 300; ++trial) {
    const int rows = 8 + int(rng() % 8), cols = 8 + int(rng() % 8), n = 2 + int(rng() % 4);
    ExactScenario sc;
    if (!DrawExactScenario(rng, rows, cols, n, 0.1, 3, 3, &sc)) continue;
    const MapSet maps = Build(sc);
    const SearchOptions o;
    const RefWorld w = RefOf(maps, o);
    const auto d = RefDistances(w, sc.goal);
    Result<ExactResult> r = ExactPlan(maps, sc.start, sc.goal, o, 1'000'000);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    ExpectWellFormed(maps, sc.start, sc.goal, o, *r);

    // Candidate plans: map k, optimistic (fixed obstacles only), pessimistic (all obstacles).
    std::vector<Path> candidates;
    AStar astar;
    for (int k = 0; k < n; ++k) {
      Result<SearchResult> a = astar.Search(maps.grid(k), sc.start, sc.goal, o);
      ASSERT_TRUE(a.ok());
      candidates.push_back(a->path);
    }
    for (const Grid* g : {&maps.fixed(), &maps.any_blocked()}) {
      Result<SearchResult> a = astar.Search(*g, sc.start, sc.goal, o);
      if (a.ok()) candidates.push_back(a->path);
    }
    FusedAStar fused;
    for (double gamma : {1.0, 1.2, 1.4}) {
      Result<FusedResult> f = fused.Search(maps, sc.start, sc.goal, o, gamma);
      if (f.ok())
        candidates.push_back(f->planning_path);  // kNotFound is allowed (algorithms.md §4.5)
    }
    bool better_than_all = true;
    for (const Path& p : candidates) {
      if (!RefAdmissible(w, p)) {
        ++skipped;
        continue;
      }
      const double lw = RefWeighted(w, d, p);
      EXPECT_LE(r->weighted_length, lw + kTol) << "trial " << trial;
      if (!(r->weighted_length < lw - 1e-6)) better_than_all = false;
      ++compared;
    }
    if (better_than_all) ++strictly_better;
    ++scenarios;
  }
  EXPECT_GE(scenarios, 250);
  EXPECT_GT(compared, 3 * scenarios);
  // Not a correctness claim, only a sign the comparison has teeth: exact should strictly beat
  // every candidate in some scenarios (it can exploit information the others ignore).
  EXPECT_GT(strictly_better, 0) << "skipped " << skipped;
}

// The same comparison on larger grids and more hypotheses (fewer scenarios), with the replan
// repair as the scorer this time.
TEST(ExactPlanTest, NoWorseThanMapKPathsOnLargerGrids) {
  std::mt19937 rng(5150);
  int scenarios = 0;
  for (int trial = 0; trial < 60 && scenarios < 20; ++trial) {
    const int side = 40 + int(rng() % 21), n = 3 + int(rng() % 6);
    ExactScenario sc;
    if (!DrawExactScenario(rng, side, side, n, 0.08, 12, 6, &sc)) continue;
    const MapSet maps = Build(sc);
    const SearchOptions o;
    Result<ExactResult> r = ExactPlan(maps, sc.start, sc.goal, o, 4'000'000);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    ExpectWellFormed(maps, sc.start, sc.goal, o, *r);
    AStar astar;
    auto replan_lw = [&](const Path& p) {
      double lw = 0;
      for (int i = 0; i < maps.size(); ++i) {
        Result<RepairResult> rep = RepairPath(maps.grid(i), p, RepairRule::kReplan, o, astar);
        EXPECT_TRUE(rep.ok()) << rep.status().ToString();
        lw += maps.weight(i) * rep->length;
      }
      return lw;
    };
    EXPECT_NEAR(r->weighted_length, replan_lw(r->planning_path), kTol);
    for (int k = 0; k < n; ++k) {
      Result<SearchResult> a = astar.Search(maps.grid(k), sc.start, sc.goal, o);
      ASSERT_TRUE(a.ok());
      // A map-k path is always admissible: hypothesis k never dies on it.
      EXPECT_LE(r->weighted_length, replan_lw(a->path) + kTol) << "trial " << trial << " map " << k;
    }
    ++scenarios;
  }
  EXPECT_GE(scenarios, 15);
}

TEST(ExactPlanTest, DeterministicAndAcceptsGivenDistanceFields) {
  std::mt19937 rng(9);
  ExactScenario sc;
  ASSERT_TRUE(DrawExactScenario(rng, 20, 20, 4, 0.1, 4, 4, &sc));
  const MapSet maps = Build(sc);
  const SearchOptions o;
  Result<ExactResult> a = ExactPlan(maps, sc.start, sc.goal, o, 1'000'000);
  ASSERT_TRUE(a.ok());
  std::vector<std::vector<double>> fields;
  for (int i = 0; i < maps.size(); ++i) {
    Result<std::vector<double>> f = DistanceField(maps.grid(i), sc.goal, o);
    ASSERT_TRUE(f.ok());
    fields.push_back(*f);
  }
  Result<ExactResult> b = ExactPlan(maps, sc.start, sc.goal, o, 1'000'000, &fields);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(a->planning_path, b->planning_path);
  EXPECT_EQ(a->weighted_length, b->weighted_length);
  EXPECT_EQ(a->states, b->states);
  EXPECT_EQ(a->expansions, b->expansions);
}

// More hypotheses than fit beside the cell index in one 64-bit tie key: the search resolves the
// remaining ties by the full mask itself. Duplicating each of three hypotheses into contiguous
// groups changes no L_w, so the 60-hypothesis answer must equal the 3-hypothesis one.
TEST(ExactPlanTest, ManyHypothesesBeyondTheCompositeTieKey) {
  std::mt19937 rng(31);
  int checked = 0;
  for (int trial = 0; trial < 60 && checked < 15; ++trial) {
    ExactScenario sc;
    if (!DrawExactScenario(rng, 10, 10, 3, 0.1, 3, 3, &sc)) continue;
    const MapSet small = Build(sc);
    ExactScenario big = sc;
    big.input.hypotheses.clear();
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 20; ++k) {
        Hypothesis h = sc.input.hypotheses[i];
        h.name += "_" + std::to_string(k);
        h.weight /= 20;
        big.input.hypotheses.push_back(h);
      }
    const MapSet large = Build(big);
    const SearchOptions o;
    Result<ExactResult> rs = ExactPlan(small, sc.start, sc.goal, o, 1'000'000);
    Result<ExactResult> rl = ExactPlan(large, sc.start, sc.goal, o, 1'000'000);
    ASSERT_TRUE(rs.ok());
    ASSERT_TRUE(rl.ok()) << rl.status().ToString();
    EXPECT_NEAR(rs->weighted_length, rl->weighted_length, 1e-7) << "trial " << trial;
    ExpectWellFormed(large, sc.start, sc.goal, o, *rl);
    ++checked;
  }
  EXPECT_GE(checked, 10);
}

// The next three run on the constructed worst case of the state count (GateMaps,
// tests/support/gate_maps.h), whose alive subsets multiply with the number of gates.
TEST(ExactPlanTest, StateBudgetIsReportedNotExceeded) {
  int start, goal;
  const MapSet maps = testing::Valid(testing::GateMaps(8, &start, &goal));
  const SearchOptions o;
  Result<ExactResult> r = ExactPlan(maps, start, goal, o, 10);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kResourceExhausted);
  EXPECT_NE(r.status().message().find("exact search exceeded its state budget of 10 states"),
            std::string::npos)
      << r.status().message();
  // With enough budget it finishes, and creates more than 10 states.
  Result<ExactResult> ok = ExactPlan(maps, start, goal, o, 10'000'000);
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_GT(ok->states, 10u);
  ExpectWellFormed(maps, start, goal, o, *ok);
  // A budget of exactly the states it needs is enough; one fewer is not.
  EXPECT_TRUE(ExactPlan(maps, start, goal, o, ok->states).ok());
  EXPECT_EQ(ExactPlan(maps, start, goal, o, ok->states - 1).status().code(),
            StatusCode::kResourceExhausted);
}

TEST(ExactPlanTest, StopCheckStopsTheSearch) {
  int start, goal;
  const MapSet maps = testing::Valid(testing::GateMaps(8, &start, &goal));
  const SearchOptions o;
  // Before anything: the first poll stops it.
  Result<ExactResult> r0 = ExactPlan(maps, start, goal, o, 100'000'000, nullptr,
                                     [] { return Status::Cancelled("client went away"); });
  ASSERT_FALSE(r0.ok());
  EXPECT_EQ(r0.status().code(), StatusCode::kCancelled);

  // Mid-search: fields given, the first poll passes and the next one (after kStopPollInterval
  // expansions) stops it. The unstopped search needs far more expansions than that.
  std::vector<std::vector<double>> fields;
  for (int i = 0; i < maps.size(); ++i) fields.push_back(*DistanceField(maps.grid(i), goal, o));
  Result<ExactResult> full = ExactPlan(maps, start, goal, o, 100'000'000, &fields);
  ASSERT_TRUE(full.ok());
  ASSERT_GT(full->expansions, std::uint64_t(2 * kStopPollInterval));
  int calls = 0;
  Result<ExactResult> r1 = ExactPlan(maps, start, goal, o, 100'000'000, &fields, [&calls] {
    return ++calls >= 2 ? Status::DeadlineExceeded("deadline passed") : Status::Ok();
  });
  ASSERT_FALSE(r1.ok());
  EXPECT_EQ(r1.status().code(), StatusCode::kDeadlineExceeded);
  EXPECT_EQ(calls, 2);
}

TEST(ExactPlanTest, EmptyStopCheckNeverStops) {
  int start, goal;
  const MapSet maps = testing::Valid(testing::GateMaps(4, &start, &goal));
  const SearchOptions o;
  Result<ExactResult> with_never =
      ExactPlan(maps, start, goal, o, 100'000'000, nullptr, NeverStop());
  ASSERT_TRUE(with_never.ok()) << with_never.status().ToString();
  // Without fields (the distance fields see the empty check too) and with them.
  Result<ExactResult> with_empty =
      ExactPlan(maps, start, goal, o, 100'000'000, nullptr, StopCheck{});
  ASSERT_TRUE(with_empty.ok()) << with_empty.status().ToString();
  EXPECT_EQ(with_empty->planning_path, with_never->planning_path);
  EXPECT_EQ(with_empty->weighted_length, with_never->weighted_length);
  std::vector<std::vector<double>> fields;
  for (int i = 0; i < maps.size(); ++i) fields.push_back(*DistanceField(maps.grid(i), goal, o));
  Result<ExactResult> given = ExactPlan(maps, start, goal, o, 100'000'000, &fields, StopCheck{});
  ASSERT_TRUE(given.ok()) << given.status().ToString();
  EXPECT_EQ(given->planning_path, with_never->planning_path);
}

TEST(ExactPlanTest, RejectsBadInputWithClearMessages) {
  const std::vector<std::string> a = {"....", "....", "...."};
  std::vector<std::string> b = a;
  b[0][3] = '#';
  std::vector<std::string> c = a;
  c[1][0] = '#';
  c[1][1] = '#';
  c[0][1] = '#';  // walls (0,0) off in hypothesis 2
  const MapSet maps = NormalisedTextMaps({a, b, c}, {1, 1, 1});
  const SearchOptions o;
  auto code = [&](int s, int g, std::uint64_t budget = 100) {
    return ExactPlan(maps, s, g, o, budget).status();
  };
  EXPECT_EQ(code(-1, 5).code(), StatusCode::kInvalidArgument);
  EXPECT_NE(code(-1, 5).message().find("start"), std::string::npos);
  EXPECT_EQ(code(5, 12).code(), StatusCode::kInvalidArgument);
  EXPECT_NE(code(5, 12).message().find("goal"), std::string::npos);
  EXPECT_EQ(code(5, 5).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(code(5, 6, 0).code(), StatusCode::kInvalidArgument);
  // Goal (0,3) blocked in hypothesis 1 "h1".
  const Status blocked = code(8, 3);
  EXPECT_EQ(blocked.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(blocked.message().find("hypothesis 1 (h1)"), std::string::npos) << blocked.message();
  EXPECT_NE(blocked.message().find("(row 0, col 3)"), std::string::npos) << blocked.message();
  // Goal (0,0) unreachable in hypothesis 2 "h2".
  const Status unreachable = code(11, 0);
  EXPECT_EQ(unreachable.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(unreachable.message().find("hypothesis 2 (h2)"), std::string::npos)
      << unreachable.message();
  // Distance fields of the wrong shape.
  std::vector<std::vector<double>> fields(2, std::vector<double>(12, 0.0));
  const Status wrong = ExactPlan(maps, 8, 11, o, 100, &fields).status();
  EXPECT_EQ(wrong.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(wrong.message().find("distance_fields"), std::string::npos) << wrong.message();
  // Fields to another goal: d_i(goal) is not 0.
  std::vector<std::vector<double>> other;
  for (int i = 0; i < 3; ++i) other.push_back(*DistanceField(maps.grid(i), 10, o));
  const Status other_goal = ExactPlan(maps, 8, 11, o, 100, &other).status();
  EXPECT_EQ(other_goal.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(other_goal.message().find("hypothesis 0 (h0) is not to the goal (row 2, col 3)"),
            std::string::npos)
      << other_goal.message();
}

}  // namespace
}  // namespace rescueplan
