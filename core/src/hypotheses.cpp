// The hypothesis generator (algorithms.md §8). The random generator, draw order, seeding and
// k-medoids rules are documented in hypotheses.h; this file keeps to them exactly, because the
// committed scenario files were made with them.
//
// Sample maps are held as bitsets over the "random cells" (cells covered by some uncertain
// obstacle and not fixed), so the Hamming distance of two maps is a popcount of their xor and
// overlapping obstacles count each cell once. Identical maps are pooled with a multiplicity
// (sample_clustering.h: the pool and the k-medoids rounds), so memory is one bit per random cell
// per distinct map plus O(K x cells) for the output.
#include "rescueplan/core/hypotheses.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <utility>

#include "rescueplan/core/rng.h"
#include "prior_checks.h"
#include "sample_clustering.h"

namespace rescueplan {
namespace {

std::string ObstacleName(std::size_t j, const UncertainObstacle& o) {
  std::string s = "prior.obstacles[" + std::to_string(j) + "]";
  if (!o.name.empty()) s += " (\"" + o.name + "\")";
  return s;
}

Status ValidatePrior(const HypothesisPrior& prior, const GeneratorOptions& options) {
  if (Status s = ValidatePriorGrid(prior.rows, prior.cols, prior.fixed, std::int64_t(1) << 30);
      !s.ok())
    return s;
  const std::int64_t cells = std::int64_t(prior.rows) * prior.cols;
  for (std::size_t j = 0; j < prior.obstacles.size(); ++j) {
    const UncertainObstacle& o = prior.obstacles[j];
    if (!std::isfinite(o.probability) || o.probability < 0 || o.probability > 1)
      return Status::InvalidArgument(ObstacleName(j, o) + ".probability must be in [0, 1], got " +
                                     FullPrecision(o.probability));
    if (o.cells.empty()) return Status::InvalidArgument(ObstacleName(j, o) + ".cells is empty");
    for (std::size_t k = 0; k < o.cells.size(); ++k)
      if (o.cells[k] < 0 || o.cells[k] >= cells)
        return Status::InvalidArgument(ObstacleName(j, o) + ".cells[" + std::to_string(k) +
                                       "] = " + std::to_string(o.cells[k]) + " is outside the " +
                                       std::to_string(prior.rows) + " x " +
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

// The cells that can differ between sample maps: covered by an obstacle and not fixed, numbered
// in order of first appearance (obstacle order, then cell order). Each obstacle is stored as
// (word, mask) spans over that numbering, so drawing it ORs a few words into the sample map.
struct RandomCells {
  std::vector<CellIndex> cells;         // random cell r is cells[r]
  std::vector<std::size_t> span_begin;  // obstacle j's spans are [span_begin[j], span_begin[j+1])
  std::vector<std::uint32_t> span_word;
  std::vector<std::uint64_t> span_mask;
  int words() const { return std::max(1, (int(cells.size()) + 63) / 64); }
};

RandomCells FindRandomCells(const HypothesisPrior& prior) {
  const bool has_fixed = prior.fixed.size() != 0;
  std::vector<int> compact(std::size_t(prior.rows) * prior.cols, -1);
  RandomCells out;
  out.span_begin.reserve(prior.obstacles.size() + 1);
  for (const UncertainObstacle& o : prior.obstacles) {
    out.span_begin.push_back(out.span_word.size());
    const std::size_t first = out.span_word.size();
    for (CellIndex c : o.cells) {
      if (has_fixed && prior.fixed.Blocked(c)) continue;
      if (compact[c] < 0) {
        compact[c] = int(out.cells.size());
        out.cells.push_back(c);
      }
      const std::uint32_t word = std::uint32_t(compact[c]) >> 6;
      const std::uint64_t bit = std::uint64_t(1) << (compact[c] & 63);
      if (out.span_word.size() > first && out.span_word.back() == word) {
        out.span_mask.back() |= bit;
      } else {
        out.span_word.push_back(word);
        out.span_mask.push_back(bit);
      }
    }
  }
  out.span_begin.push_back(out.span_word.size());
  return out;
}

// Phase 1: the M draws, in the documented order; each sample's map is pooled as soon as it is
// drawn. `map_of_sample[m]` receives the pool index of sample m's map.
Status DrawSamples(const HypothesisPrior& prior, const RandomCells& random, int M, SplitMix64& rng,
                   const StopCheck& check, GeneratorTrace* trace, detail::MapPool* pool,
                   std::vector<int>* map_of_sample) {
  const int J = int(prior.obstacles.size());
  map_of_sample->assign(M, 0);
  std::vector<std::uint64_t> scratch(pool->words());
  std::vector<std::uint8_t> present(trace != nullptr ? J : 0);
  // u < p with u = k * 2^-53 (SplitMix64::Uniform) is k < p * 2^53 (exact: scaling by a power of
  // two), i.e. k < ceil(p * 2^53) for the integer k: one integer compare per draw.
  std::vector<std::uint64_t> threshold(J);
  for (int j = 0; j < J; ++j)
    threshold[j] = std::uint64_t(std::ceil(prior.obstacles[j].probability * 0x1.0p53));
  if (trace != nullptr) trace->samples.reserve(M);
  for (int m = 0; m < M; ++m) {
    if ((m & 4095) == 4095)
      if (Status s = check(); !s.ok()) return s;
    std::fill(scratch.begin(), scratch.end(), 0);
    for (int j = 0; j < J; ++j) {
      const bool is_present = (rng.Next() >> 11) < threshold[j];
      if (trace != nullptr) present[j] = is_present ? 1 : 0;
      if (is_present)
        for (std::size_t s = random.span_begin[j]; s < random.span_begin[j + 1]; ++s)
          scratch[random.span_word[s]] |= random.span_mask[s];
    }
    if (trace != nullptr) trace->samples.push_back(present);
    (*map_of_sample)[m] = pool->Add(scratch.data(), m);
  }
  return Status::Ok();
}

// Phase 4: one hypothesis per group (none is empty: each medoid is in its own group, at distance
// 0, and distinct maps are at distance > 0), descending weight then lowest sample index; fills
// the trace's clustering fields.
Result<MapSet> MedoidsToHypotheses(const HypothesisPrior& prior, const RandomCells& random,
                                   const detail::MapPool& pool, const std::vector<int>& medoids,
                                   const std::vector<int>& group,
                                   const std::vector<int>& map_of_sample, GeneratorTrace* trace) {
  const int K = int(medoids.size());
  const int M = int(map_of_sample.size());
  const bool has_fixed = prior.fixed.size() != 0;
  std::vector<int> group_first(K, M);
  std::vector<std::int64_t> group_size(K, 0);
  for (int d = 0; d < pool.size(); ++d) {
    group_size[group[d]] += pool.count(d);
    group_first[group[d]] = std::min(group_first[group[d]], pool.first_sample(d));
  }
  std::vector<int> order;
  for (int k = 0; k < K; ++k)
    if (group_size[k] > 0) order.push_back(k);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    if (group_size[a] != group_size[b]) return group_size[a] > group_size[b];
    return group_first[a] < group_first[b];
  });

  MapSetInput input;
  CopyGeometry(prior, &input);
  if (has_fixed) input.fixed_layer = prior.fixed;
  for (std::size_t i = 0; i < order.size(); ++i) {
    const int k = order[i];
    Hypothesis h;
    h.name = "map" + std::to_string(i + 1);
    h.weight = double(group_size[k]) / double(M);
    h.grid = has_fixed ? prior.fixed : Grid(prior.rows, prior.cols);
    const std::uint64_t* map = pool.Map(medoids[k]);
    for (int w = 0; w < pool.words(); ++w)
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
    for (int k : order) trace->medoid_sample.push_back(pool.first_sample(medoids[k]));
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

std::int64_t EstimateGeneratorBytes(const HypothesisPrior& prior, const GeneratorOptions& options) {
  const std::int64_t cells =
      std::clamp<std::int64_t>(std::int64_t(prior.rows) * prior.cols, 1, std::int64_t(1) << 30);
  std::int64_t listed = 0;
  for (const UncertainObstacle& o : prior.obstacles) listed += std::int64_t(o.cells.size());
  const std::int64_t random = std::min(cells, listed);
  const std::int64_t words = std::max<std::int64_t>(1, (random + 63) / 64);
  const std::int64_t M = std::clamp(options.samples, 1, kMaxGeneratorSamples);
  const std::int64_t K = std::clamp(options.clusters, 1, kMaxHypotheses);
  const std::int64_t J = std::int64_t(prior.obstacles.size());
  // Pool: the maps, their counts, first samples and hash index (about 48 bytes per map).
  const std::int64_t pool = M * (words * 8 + 48);
  // Random-cell numbering (4 bytes per cell while it is built), the obstacles' spans, one
  // sample's map and the sample -> map table.
  const std::int64_t draw = cells * 4 + random * 4 + listed * 12 + J * 9 + words * 8 + M * 4;
  // k-medoids: the distance cache, group tables, and one group's bit-sliced counters.
  const std::int64_t cluster =
      M * K * 4 + M * 12 + words * 8 * std::int64_t(std::bit_width(std::uint64_t(M)));
  // Output: K grids of one byte per cell and the map set's own layers (masks of 8 bytes, fixed
  // and any-blocked grids, the fixed layer passed in).
  const std::int64_t output = (K + 12) * cells;
  return pool + draw + cluster + output;
}

Result<MapSet> GenerateHypotheses(const HypothesisPrior& prior, const GeneratorOptions& options,
                                  const StopCheck& stop) {
  return GenerateHypothesesWithTrace(prior, options, nullptr, stop);
}

Result<MapSet> GenerateHypothesesWithTrace(const HypothesisPrior& prior,
                                           const GeneratorOptions& options, GeneratorTrace* trace,
                                           const StopCheck& stop) {
  const StopCheck& check = OrNeverStop(stop);
  if (Status s = ValidatePrior(prior, options); !s.ok()) return s;
  if (Status s = check(); !s.ok()) return s;
  if (trace != nullptr) *trace = GeneratorTrace();

  const RandomCells random = FindRandomCells(prior);
  SplitMix64 rng(options.seed);  // one stream: the draws, then the seeding
  detail::MapPool pool(random.words());
  std::vector<int> map_of_sample;
  if (Status s =
          DrawSamples(prior, random, options.samples, rng, check, trace, &pool, &map_of_sample);
      !s.ok())
    return s;
  std::vector<int> medoids = detail::SeedMedoids(pool, map_of_sample, options.clusters, rng);
  std::vector<int> group;
  int iterations = 0;
  if (Status s =
          detail::RunKMedoids(pool, options.max_iterations, check, &medoids, &group, &iterations);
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
