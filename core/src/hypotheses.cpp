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

namespace rescueplan {
namespace {

// SplitMix64 (Steele, Lea, Flood 2014): tiny, fast, and its output is fixed by its definition,
// so the same seed gives the same samples on every platform.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // u in [0, 1) from the top 53 bits: exact in a double.
  double Uniform() { return double(Next() >> 11) * 0x1.0p-53; }
  // Unbiased integer in [0, bound), bound >= 1: reject the lowest 2^64 mod bound outputs.
  std::uint64_t Below(std::uint64_t bound) {
    const std::uint64_t threshold = (0 - bound) % bound;
    for (;;) {
      const std::uint64_t x = Next();
      if (x >= threshold) return x % bound;
    }
  }

 private:
  std::uint64_t state_;
};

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

}  // namespace

std::vector<int> RectangleCells(int rows, int cols, int row0, int col0, int height, int width) {
  std::vector<int> out;
  if (rows <= 0 || cols <= 0 || height <= 0 || width <= 0) return out;
  const std::int64_t r_lo = std::max<std::int64_t>(row0, 0);
  const std::int64_t r_hi = std::min<std::int64_t>(std::int64_t(row0) + height, rows);
  const std::int64_t c_lo = std::max<std::int64_t>(col0, 0);
  const std::int64_t c_hi = std::min<std::int64_t>(std::int64_t(col0) + width, cols);
  for (std::int64_t r = r_lo; r < r_hi; ++r)
    for (std::int64_t c = c_lo; c < c_hi; ++c) out.push_back(int(r * cols + c));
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

  const int cells = prior.rows * prior.cols;
  const bool has_fixed = prior.fixed.size() != 0;
  const int J = int(prior.obstacles.size());
  const int M = options.samples;

  // Random cells: covered by an obstacle and not fixed (fixed cells never differ between maps).
  std::vector<int> compact(cells, -1);
  std::vector<int> random_cells;
  std::vector<std::vector<int>> obstacle_bits(J);
  for (int j = 0; j < J; ++j) {
    for (int c : prior.obstacles[j].cells) {
      if (has_fixed && prior.fixed.Blocked(c)) continue;
      if (compact[c] < 0) {
        compact[c] = int(random_cells.size());
        random_cells.push_back(c);
      }
      obstacle_bits[j].push_back(compact[c]);
    }
  }
  const int R = int(random_cells.size());
  MapPool pool;
  pool.words = std::max(1, (R + 63) / 64);

  // Draws, in the documented order; each sample's map is pooled as soon as it is drawn.
  SplitMix64 rng(options.seed);
  std::map<std::vector<std::uint64_t>, int> index_of_map;
  std::vector<int> map_of_sample(M);
  std::vector<std::uint64_t> scratch(pool.words);
  std::vector<std::uint8_t> present(J);
  if (trace != nullptr) {
    *trace = GeneratorTrace();
    trace->samples.reserve(M);
  }
  for (int m = 0; m < M; ++m) {
    if ((m & 4095) == 4095)
      if (Status s = check(); !s.ok()) return s;
    std::fill(scratch.begin(), scratch.end(), 0);
    for (int j = 0; j < J; ++j) {
      const double u = rng.Uniform();
      present[j] = u < prior.obstacles[j].probability ? 1 : 0;
      if (present[j])
        for (int b : obstacle_bits[j]) scratch[b >> 6] |= std::uint64_t(1) << (b & 63);
    }
    if (trace != nullptr) trace->samples.push_back(present);
    auto [it, inserted] = index_of_map.try_emplace(scratch, pool.size());
    if (inserted) {
      pool.bits.insert(pool.bits.end(), scratch.begin(), scratch.end());
      pool.count.push_back(0);
      pool.first_sample.push_back(m);
    }
    pool.count[it->second] += 1;
    map_of_sample[m] = it->second;
  }
  index_of_map.clear();
  const int D = pool.size();

  // k-medians++ seeding: first the map of a uniformly drawn sample (an integer draw in [0, M)),
  // then maps drawn with
  // probability proportional to count x distance to the nearest chosen medoid.
  std::vector<int> medoids;
  medoids.push_back(map_of_sample[rng.Below(std::uint64_t(M))]);
  std::vector<std::int64_t> nearest(D);
  for (int d = 0; d < D; ++d) nearest[d] = Hamming(pool.Map(d), pool.Map(medoids[0]), pool.words);
  while (int(medoids.size()) < options.clusters) {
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
  const int K = int(medoids.size());

  // Alternating k-medoids. The cost of member x as medoid of group g is the summed distance to
  // the group's samples: sum_c cnt_c + sum_{c blocked in x} (n - 2 cnt_c), with cnt_c the
  // group's samples blocking cell c and n its size, so one update is linear in the group.
  std::vector<int> group(D, 0);
  std::vector<std::int64_t> cnt(std::max(R, 1));
  std::vector<std::vector<int>> members(K);
  int iterations = 0;
  for (int it = 0; it < options.max_iterations; ++it) {
    if (Status s = check(); !s.ok()) return s;
    ++iterations;
    for (auto& m : members) m.clear();
    for (int d = 0; d < D; ++d) {
      int best = 0;
      std::int64_t best_dist = Hamming(pool.Map(d), pool.Map(medoids[0]), pool.words);
      for (int k = 1; k < K; ++k) {
        const std::int64_t dist = Hamming(pool.Map(d), pool.Map(medoids[k]), pool.words);
        if (dist < best_dist) {
          best = k;
          best_dist = dist;
        }
      }
      group[d] = best;
      members[best].push_back(d);  // ascending d = ascending first sample
    }
    std::vector<int> next(K, -1);
    for (int g = 0; g < K; ++g) {
      std::fill(cnt.begin(), cnt.end(), 0);
      std::int64_t n = 0;
      for (int d : members[g]) {
        n += pool.count[d];
        const std::uint64_t* map = pool.Map(d);
        for (int w = 0; w < pool.words; ++w)
          for (std::uint64_t bits = map[w]; bits != 0; bits &= bits - 1)
            cnt[w * 64 + std::countr_zero(bits)] += pool.count[d];
      }
      std::int64_t best_cost = 0;
      for (int d : members[g]) {  // ties keep the member with the lower first sample
        const std::uint64_t* map = pool.Map(d);
        std::int64_t cost = 0;  // the constant sum_c cnt_c is the same for every member: omitted
        for (int w = 0; w < pool.words; ++w)
          for (std::uint64_t bits = map[w]; bits != 0; bits &= bits - 1)
            cost += n - 2 * cnt[w * 64 + std::countr_zero(bits)];
        if (next[g] < 0 || cost < best_cost) {
          next[g] = d;
          best_cost = cost;
        }
      }
    }
    const bool stable = next == medoids;
    medoids = std::move(next);
    if (stable) break;
  }

  // Hypotheses: one per group (none is empty: each medoid is in its own group, at distance 0,
  // and distinct maps are at distance > 0), descending weight then lowest sample index.
  std::vector<int> group_first(K, M);
  std::vector<std::int64_t> group_size(K, 0);
  for (int d = 0; d < D; ++d) {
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
  std::vector<int> rank(K, -1);
  for (std::size_t i = 0; i < order.size(); ++i) rank[order[i]] = int(i);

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
        h.grid.SetBlocked(random_cells[w * 64 + std::countr_zero(bits)], true);
    input.hypotheses.push_back(std::move(h));
  }
  Result<MapSet> maps = MapSet::Create(std::move(input));
  if (!maps.ok()) return maps.status();

  if (trace != nullptr) {
    trace->hypothesis_of_sample.resize(M);
    for (int m = 0; m < M; ++m) trace->hypothesis_of_sample[m] = rank[group[map_of_sample[m]]];
    for (int k : order) trace->medoid_sample.push_back(pool.first_sample[medoids[k]]);
    trace->distinct_maps = D;
    trace->iterations = iterations;
  }
  return maps;
}

}  // namespace rescueplan
