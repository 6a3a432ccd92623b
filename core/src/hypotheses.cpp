// The hypothesis generator (SPEC 8). The random generator, draw order, seeding and k-medoids
// rules are documented in hypotheses.h; this file keeps to them exactly, because the committed
// scenario files were made with them.
//
// Sample maps are held as bitsets over the "random cells" (cells covered by some uncertain
// obstacle and not fixed), so the Hamming distance of two maps is a popcount of their xor and
// overlapping obstacles count each cell once. Identical maps are pooled with a multiplicity.
#include "rescueplan/core/hypotheses.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <utility>

#include "rescueplan/core/rng.h"

namespace rescueplan {
namespace {

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string ObstacleName(std::size_t j, const UncertainObstacle& o) {
  std::string s = "prior.obstacles[" + std::to_string(j) + "]";
  if (!o.name.empty()) s += " (\"" + o.name + "\")";
  return s;
}

Status ValidatePrior(const HypothesisPrior& prior, const GeneratorOptions& options) {
  if (prior.rows < 1 || prior.cols < 1)
    return Status::InvalidArgument("prior.rows and prior.cols must be >= 1, got " +
                                   std::to_string(prior.rows) + " x " +
                                   std::to_string(prior.cols));
  if (std::int64_t(prior.rows) * prior.cols > std::int64_t(1) << 30)
    return Status::InvalidArgument("prior grid of " + std::to_string(prior.rows) + " x " +
                                   std::to_string(prior.cols) + " cells is too large");
  const bool no_fixed = prior.fixed.rows() == 0 && prior.fixed.cols() == 0;
  if (!no_fixed && (prior.fixed.rows() != prior.rows || prior.fixed.cols() != prior.cols))
    return Status::InvalidArgument("prior.fixed is " + std::to_string(prior.fixed.rows()) + " x " +
                                   std::to_string(prior.fixed.cols()) + ", expected " +
                                   std::to_string(prior.rows) + " x " +
                                   std::to_string(prior.cols) + " (or 0 x 0 for none)");
  const std::int64_t cells = std::int64_t(prior.rows) * prior.cols;
  for (std::size_t j = 0; j < prior.obstacles.size(); ++j) {
    const UncertainObstacle& o = prior.obstacles[j];
    if (!std::isfinite(o.probability) || o.probability < 0 || o.probability > 1)
      return Status::InvalidArgument(ObstacleName(j, o) + ".probability must be in [0, 1], got " +
                                     Num(o.probability));
    if (o.cells.empty())
      return Status::InvalidArgument(ObstacleName(j, o) + ".cells is empty");
    for (std::size_t k = 0; k < o.cells.size(); ++k)
      if (o.cells[k] < 0 || o.cells[k] >= cells)
        return Status::InvalidArgument(ObstacleName(j, o) + ".cells[" + std::to_string(k) +
                                       "] = " + std::to_string(o.cells[k]) +
                                       " is outside the " + std::to_string(prior.rows) + " x " +
                                       std::to_string(prior.cols) + " grid");
  }
  if (options.samples < 1 || options.samples > kMaxGeneratorSamples)
    return Status::InvalidArgument("samples must be in 1 .. " +
                                   std::to_string(kMaxGeneratorSamples) + ", got " +
                                   std::to_string(options.samples));
  if (options.clusters < 1 || options.clusters > kMaxHypotheses)
    return Status::InvalidArgument("clusters must be in 1 .. " + std::to_string(kMaxHypotheses) +
                                   ", got " + std::to_string(options.clusters));
  if (options.max_iterations < 1)
    return Status::InvalidArgument("max_iterations must be >= 1, got " +
                                   std::to_string(options.max_iterations));
  return Status::Ok();
}

// The distinct sample maps, each a bitset over the random cells.
struct MapPool {
  int words = 0;                       // 64-bit words per map
  std::vector<std::uint64_t> bits;     // map d at [d * words, (d + 1) * words)
  std::vector<std::int64_t> count;     // samples with map d
  std::vector<int> first_sample;       // lowest sample index with map d (increasing in d)
  const std::uint64_t* Map(int d) const { return bits.data() + std::size_t(d) * words; }
  int size() const { return int(count.size()); }
};

std::int64_t Hamming(const std::uint64_t* a, const std::uint64_t* b, int words) {
  std::int64_t d = 0;
  for (int w = 0; w < words; ++w) d += std::popcount(a[w] ^ b[w]);
  return d;
}

// The cells that can differ between sample maps: covered by an obstacle and not fixed.
struct RandomCells {
  std::vector<CellIndex> cells;                 // random cell r is cells[r]
  std::vector<std::vector<int>> obstacle_bits;  // obstacle j covers random cells obstacle_bits[j]
};

RandomCells FindRandomCells(const HypothesisPrior& prior) {
  const bool has_fixed = prior.fixed.size() != 0;
  std::vector<int> compact(std::size_t(prior.rows) * prior.cols, -1);
  RandomCells out;
  out.obstacle_bits.resize(prior.obstacles.size());
  for (std::size_t j = 0; j < prior.obstacles.size(); ++j) {
    for (CellIndex c : prior.obstacles[j].cells) {
      if (has_fixed && prior.fixed.Blocked(c)) continue;
      if (compact[c] < 0) {
        compact[c] = int(out.cells.size());
        out.cells.push_back(c);
      }
      out.obstacle_bits[j].push_back(compact[c]);
    }
  }
  return out;
}

// Phase 1: the M draws, in the documented order; each sample's map is pooled as soon as it is
// drawn. `map_of_sample[m]` receives the pool index of sample m's map.
Status DrawSamples(const HypothesisPrior& prior, const RandomCells& random, int M,
                   SplitMix64& rng, const StopCheck& check, GeneratorTrace* trace, MapPool* pool,
                   std::vector<int>* map_of_sample) {
  const int J = int(prior.obstacles.size());
  pool->words = std::max(1, (int(random.cells.size()) + 63) / 64);
  std::map<std::vector<std::uint64_t>, int> index_of_map;
  map_of_sample->assign(M, 0);
  std::vector<std::uint64_t> scratch(pool->words);
  std::vector<std::uint8_t> present(J);
  if (trace != nullptr) trace->samples.reserve(M);
  for (int m = 0; m < M; ++m) {
    if ((m & 4095) == 4095)
      if (Status s = check(); !s.ok()) return s;
    std::fill(scratch.begin(), scratch.end(), 0);
    for (int j = 0; j < J; ++j) {
      const double u = rng.Uniform();
      present[j] = u < prior.obstacles[j].probability ? 1 : 0;
      if (present[j])
        for (int b : random.obstacle_bits[j]) scratch[b >> 6] |= std::uint64_t(1) << (b & 63);
    }
    if (trace != nullptr) trace->samples.push_back(present);
    auto [it, inserted] = index_of_map.try_emplace(scratch, pool->size());
    if (inserted) {
      pool->bits.insert(pool->bits.end(), scratch.begin(), scratch.end());
      pool->count.push_back(0);
      pool->first_sample.push_back(m);
    }
    pool->count[it->second] += 1;
    (*map_of_sample)[m] = it->second;
  }
  return Status::Ok();
}

// Phase 2: k-medians++ seeding. First the map of a uniformly drawn sample (an integer draw in
// [0, M)), then maps drawn with probability proportional to count x distance to the nearest
// chosen medoid; fewer than K when every distinct map is a medoid already.
std::vector<int> SeedMedoids(const MapPool& pool, const std::vector<int>& map_of_sample, int K,
                             SplitMix64& rng) {
  const int D = pool.size();
  std::vector<int> medoids;
  medoids.push_back(map_of_sample[rng.Below(std::uint64_t(map_of_sample.size()))]);
  std::vector<std::int64_t> nearest(D);
  for (int d = 0; d < D; ++d) nearest[d] = Hamming(pool.Map(d), pool.Map(medoids[0]), pool.words);
  while (int(medoids.size()) < K) {
    std::uint64_t total = 0;
    for (int d = 0; d < D; ++d) total += std::uint64_t(pool.count[d]) * std::uint64_t(nearest[d]);
    if (total == 0) break;  // every distinct map is a medoid already
    const std::uint64_t r = rng.Below(total);
    std::uint64_t acc = 0;
    int pick = -1;
    for (int d = 0; d < D && pick < 0; ++d) {
      acc += std::uint64_t(pool.count[d]) * std::uint64_t(nearest[d]);
      if (r < acc) pick = d;
    }
    medoids.push_back(pick);
    for (int d = 0; d < D; ++d)
      nearest[d] = std::min(nearest[d], Hamming(pool.Map(d), pool.Map(pick), pool.words));
  }
  return medoids;
}

// Assigns every map to its nearest medoid (ties to the medoid chosen earlier): group[d], and the
// members of each group in ascending d (= ascending first sample).
void AssignGroups(const MapPool& pool, const std::vector<int>& medoids, std::vector<int>* group,
                  std::vector<std::vector<int>>* members) {
  const int K = int(medoids.size());
  for (auto& m : *members) m.clear();
  for (int d = 0; d < pool.size(); ++d) {
    int best = 0;
    std::int64_t best_dist = Hamming(pool.Map(d), pool.Map(medoids[0]), pool.words);
    for (int k = 1; k < K; ++k) {
      const std::int64_t dist = Hamming(pool.Map(d), pool.Map(medoids[k]), pool.words);
      if (dist < best_dist) {
        best = k;
        best_dist = dist;
      }
    }
    (*group)[d] = best;
    (*members)[best].push_back(d);
  }
}

// The member of a group with the least summed distance to the group's samples (ties to the
// lower first sample). The cost of member x is sum_c cnt_c + sum_{c blocked in x} (n - 2 cnt_c),
// with cnt_c the group's samples blocking cell c and n its size, so one update is linear in the
// group; `cnt` is scratch of one entry per random cell.
int GroupMedoid(const MapPool& pool, const std::vector<int>& members,
                std::vector<std::int64_t>* cnt) {
  std::fill(cnt->begin(), cnt->end(), 0);
  std::int64_t n = 0;
  for (int d : members) {
    n += pool.count[d];
    const std::uint64_t* map = pool.Map(d);
    for (int w = 0; w < pool.words; ++w)
      for (std::uint64_t bits = map[w]; bits != 0; bits &= bits - 1)
        (*cnt)[w * 64 + std::countr_zero(bits)] += pool.count[d];
  }
  int best = -1;
  std::int64_t best_cost = 0;
  for (int d : members) {
    const std::uint64_t* map = pool.Map(d);
    std::int64_t cost = 0;  // the constant sum_c cnt_c is the same for every member: omitted
    for (int w = 0; w < pool.words; ++w)
      for (std::uint64_t bits = map[w]; bits != 0; bits &= bits - 1)
        cost += n - 2 * (*cnt)[w * 64 + std::countr_zero(bits)];
    if (best < 0 || cost < best_cost) {
      best = d;
      best_cost = cost;
    }
  }
  return best;
}

// Phase 3: alternating k-medoids until no medoid changes or max_iterations rounds. `group`
// receives each map's final group; `iterations` the rounds run.
Status RunKMedoids(const MapPool& pool, int random_cell_count, int max_iterations,
                   const StopCheck& check, std::vector<int>* medoids, std::vector<int>* group,
                   int* iterations) {
  const int K = int(medoids->size());
  group->assign(pool.size(), 0);
  std::vector<std::int64_t> cnt(std::max(random_cell_count, 1));
  std::vector<std::vector<int>> members(K);
  *iterations = 0;
  for (int it = 0; it < max_iterations; ++it) {
    if (Status s = check(); !s.ok()) return s;
    ++*iterations;
    AssignGroups(pool, *medoids, group, &members);
    std::vector<int> next(K, -1);
    for (int g = 0; g < K; ++g) next[g] = GroupMedoid(pool, members[g], &cnt);
    const bool stable = next == *medoids;
    *medoids = std::move(next);
    if (stable) break;
  }
  return Status::Ok();
}

// Phase 4: one hypothesis per group (none is empty: each medoid is in its own group, at distance
// 0, and distinct maps are at distance > 0), descending weight then lowest sample index; fills
// the trace's clustering fields.
Result<MapSet> MedoidsToHypotheses(const HypothesisPrior& prior, const RandomCells& random,
                                   const MapPool& pool, const std::vector<int>& medoids,
                                   const std::vector<int>& group,
                                   const std::vector<int>& map_of_sample,
                                   GeneratorTrace* trace) {
  const int K = int(medoids.size());
  const int M = int(map_of_sample.size());
  const bool has_fixed = prior.fixed.size() != 0;
  std::vector<int> group_first(K, M);
  std::vector<std::int64_t> group_size(K, 0);
  for (int d = 0; d < pool.size(); ++d) {
    group_size[group[d]] += pool.count[d];
    group_first[group[d]] = std::min(group_first[group[d]], pool.first_sample[d]);
  }
  std::vector<int> order;
  for (int k = 0; k < K; ++k)
    if (group_size[k] > 0) order.push_back(k);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    if (group_size[a] != group_size[b]) return group_size[a] > group_size[b];
    return group_first[a] < group_first[b];
  });

  MapSetInput input;
  input.rows = prior.rows;
  input.cols = prior.cols;
  input.resolution = prior.resolution;
  input.origin_x = prior.origin_x;
  input.origin_y = prior.origin_y;
  if (has_fixed) input.fixed_layer = prior.fixed;
  for (std::size_t i = 0; i < order.size(); ++i) {
    const int k = order[i];
    Hypothesis h;
    h.name = "map" + std::to_string(i + 1);
    h.weight = double(group_size[k]) / double(M);
    h.grid = has_fixed ? prior.fixed : Grid(prior.rows, prior.cols);
    const std::uint64_t* map = pool.Map(medoids[k]);
    for (int w = 0; w < pool.words; ++w)
      for (std::uint64_t bits = map[w]; bits != 0; bits &= bits - 1)
        h.grid.SetBlocked(random.cells[w * 64 + std::countr_zero(bits)], true);
    input.hypotheses.push_back(std::move(h));
  }
  Result<MapSet> maps = MapSet::Create(std::move(input));
  if (!maps.ok()) return maps.status();

  if (trace != nullptr) {
    std::vector<int> rank(K, -1);
    for (std::size_t i = 0; i < order.size(); ++i) rank[order[i]] = int(i);
    trace->hypothesis_of_sample.resize(M);
    for (int m = 0; m < M; ++m) trace->hypothesis_of_sample[m] = rank[group[map_of_sample[m]]];
    for (int k : order) trace->medoid_sample.push_back(pool.first_sample[medoids[k]]);
  }
  return maps;
}

}  // namespace

std::vector<CellIndex> RectangleCells(int rows, int cols, int row0, int col0, int height,
                                      int width) {
  std::vector<CellIndex> out;
  if (rows <= 0 || cols <= 0 || height <= 0 || width <= 0) return out;
  const std::int64_t r_lo = std::max<std::int64_t>(row0, 0);
  const std::int64_t r_hi = std::min<std::int64_t>(std::int64_t(row0) + height, rows);
  const std::int64_t c_lo = std::max<std::int64_t>(col0, 0);
  const std::int64_t c_hi = std::min<std::int64_t>(std::int64_t(col0) + width, cols);
  for (std::int64_t r = r_lo; r < r_hi; ++r)
    for (std::int64_t c = c_lo; c < c_hi; ++c) out.push_back(CellIndex(r * cols + c));
  return out;
}

Result<MapSet> GenerateHypotheses(const HypothesisPrior& prior, const GeneratorOptions& options,
                                  const StopCheck& stop) {
  return GenerateHypothesesWithTrace(prior, options, nullptr, stop);
}

Result<MapSet> GenerateHypothesesWithTrace(const HypothesisPrior& prior,
                                           const GeneratorOptions& options, GeneratorTrace* trace,
                                           const StopCheck& stop) {
  const StopCheck& check = stop ? stop : NeverStop();
  if (Status s = ValidatePrior(prior, options); !s.ok()) return s;
  if (Status s = check(); !s.ok()) return s;
  if (trace != nullptr) *trace = GeneratorTrace();

  const RandomCells random = FindRandomCells(prior);
  SplitMix64 rng(options.seed);  // one stream: the draws, then the seeding
  MapPool pool;
  std::vector<int> map_of_sample;
  if (Status s = DrawSamples(prior, random, options.samples, rng, check, trace, &pool,
                             &map_of_sample);
      !s.ok())
    return s;
  std::vector<int> medoids = SeedMedoids(pool, map_of_sample, options.clusters, rng);
  std::vector<int> group;
  int iterations = 0;
  if (Status s = RunKMedoids(pool, int(random.cells.size()), options.max_iterations, check,
                             &medoids, &group, &iterations);
      !s.ok())
    return s;
  Result<MapSet> maps =
      MedoidsToHypotheses(prior, random, pool, medoids, group, map_of_sample, trace);
  if (maps.ok() && trace != nullptr) {
    trace->distinct_maps = pool.size();
    trace->iterations = iterations;
  }
  return maps;
}

}  // namespace rescueplan
