// The pool of distinct sample maps and the k-medoids clustering of the hypothesis generator
// (rules in hypotheses.h). Work per k-medoids round is limited to what changed: distances to a
// medoid are computed once per medoid (cached per map), and a group whose members did not change
// keeps its medoid. A group's medoid is found with bit-sliced per-cell counters, so every step
// works on 64 cells per word operation. All of it is exact integer arithmetic: the result is the
// same as evaluating the documented rules directly.
#include "sample_clustering.h"

#include <algorithm>
#include <bit>
#include <cstring>

namespace rescueplan::detail {
namespace {

// Popcount-heavy kernels get a POPCNT clone on x86-64 (the build targets the baseline ISA, whose
// popcount is a multi-instruction sequence); the result is the same integer either way.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(__SANITIZE_THREAD__) && !defined(__SANITIZE_ADDRESS__)
#define RESCUEPLAN_POPCNT_CLONES __attribute__((target_clones("popcnt", "default")))
#else
#define RESCUEPLAN_POPCNT_CLONES
#endif

std::uint64_t HashWords(const std::uint64_t* map, int words) {
  std::uint64_t h = 0x243f6a8885a308d3ULL;
  for (int w = 0; w < words; ++w) {
    h = (h ^ map[w]) * 0x9e3779b97f4a7c15ULL;
    h ^= h >> 29;
  }
  return h;
}

// Sum over the set bits c of x of cnt_c, where cnt is held as `planes` bit planes per word
// (planes[w * P + b] is bit b of the counters of the 64 cells of word w).
RESCUEPLAN_POPCNT_CLONES
std::int64_t MaskedCounterSum(const std::uint64_t* x, const std::uint64_t* planes, int words, int P,
                              std::int64_t* ones) {
  std::int64_t acc[64] = {};
  std::int64_t bits = 0;
  for (int w = 0; w < words; ++w) {
    const std::uint64_t v = x[w];
    if (v == 0) continue;
    bits += std::popcount(v);
    const std::uint64_t* pl = planes + std::size_t(w) * P;
    for (int b = 0; b < P; ++b) acc[b] += std::popcount(v & pl[b]);
  }
  std::int64_t sum = 0;
  for (int b = 0; b < P; ++b) sum += acc[b] << b;
  *ones = bits;
  return sum;
}

// Adds `times` x (the map x) to the bit-sliced counters (no counter exceeds 2^P - 1).
void AddToCounters(const std::uint64_t* x, std::int64_t times, std::uint64_t* planes, int words,
                   int P) {
  for (int w = 0; w < words; ++w) {
    if (x[w] == 0) continue;
    std::uint64_t* pl = planes + std::size_t(w) * P;
    for (std::uint64_t t = std::uint64_t(times); t != 0; t &= t - 1) {
      std::uint64_t carry = x[w];
      for (int b = std::countr_zero(t); carry != 0 && b < P; ++b) {
        const std::uint64_t next = pl[b] & carry;
        pl[b] ^= carry;
        carry = next;
      }
    }
  }
}

// The member of a group with the least summed distance to the group's samples (ties to the
// lower first sample). The cost of member x is sum_c cnt_c + sum_{c blocked in x} (n - 2 cnt_c),
// with cnt_c the group's samples blocking cell c and n its size; the constant first term is the
// same for every member and omitted. `planes` is scratch of words x bit_width(M) entries.
int GroupMedoid(const MapPool& pool, const std::vector<int>& members,
                std::vector<std::uint64_t>* planes) {
  std::int64_t n = 0;
  for (int d : members) n += pool.count(d);
  if (n == 0) return -1;
  const int W = pool.words();
  const int P = int(std::bit_width(std::uint64_t(n)));
  std::fill_n(planes->begin(), std::size_t(W) * P, 0);
  for (int d : members) AddToCounters(pool.Map(d), pool.count(d), planes->data(), W, P);
  int best = -1;
  std::int64_t best_cost = 0;
  for (int d : members) {
    std::int64_t ones = 0;
    const std::int64_t masked = MaskedCounterSum(pool.Map(d), planes->data(), W, P, &ones);
    const std::int64_t cost = n * ones - 2 * masked;
    if (best < 0 || cost < best_cost) {
      best = d;
      best_cost = cost;
    }
  }
  return best;
}

// Fills column k of the distance cache (dist[d * K + k] = Hamming(map d, medoid)).
void DistancesTo(const MapPool& pool, int medoid, int k, int K, std::vector<std::uint32_t>* dist) {
  const std::uint64_t* m = pool.Map(medoid);
  for (int d = 0; d < pool.size(); ++d)
    (*dist)[std::size_t(d) * K + k] = std::uint32_t(Hamming(pool.Map(d), m, pool.words()));
}

// Assigns every map to its nearest medoid (ties to the medoid chosen earlier): group[d], and the
// members of each group in ascending d (= ascending first sample).
void AssignGroups(const MapPool& pool, int K, const std::vector<std::uint32_t>& dist,
                  std::vector<int>* group, std::vector<std::vector<int>>* members) {
  for (auto& m : *members) m.clear();
  for (int d = 0; d < pool.size(); ++d) {
    const std::uint32_t* row = dist.data() + std::size_t(d) * K;
    int best = 0;
    for (int k = 1; k < K; ++k)
      if (row[k] < row[best]) best = k;
    (*group)[d] = best;
    (*members)[best].push_back(d);
  }
}

}  // namespace

RESCUEPLAN_POPCNT_CLONES
std::int64_t Hamming(const std::uint64_t* a, const std::uint64_t* b, int words) {
  std::int64_t d = 0;
  for (int w = 0; w < words; ++w) d += std::popcount(a[w] ^ b[w]);
  return d;
}

std::uint64_t* MapPool::Append() {
  const std::size_t d = count_.size();
  if (d % kBlockMaps == 0)
    blocks_.push_back(std::make_unique<std::uint64_t[]>(std::size_t(kBlockMaps) * words_));
  return blocks_.back().get() + (d % kBlockMaps) * words_;
}

int MapPool::Add(const std::uint64_t* map, int m) {
  const std::uint64_t h = HashWords(map, words_);
  auto [it, fresh] = first_with_hash_.try_emplace(h, -1);
  for (int d = it->second; d >= 0; d = next_same_hash_[d]) {
    if (std::memcmp(Map(d), map, std::size_t(words_) * sizeof(std::uint64_t)) == 0) {
      count_[d] += 1;
      return d;
    }
  }
  std::memcpy(Append(), map, std::size_t(words_) * sizeof(std::uint64_t));
  const int d = size();
  count_.push_back(1);
  first_sample_.push_back(m);
  next_same_hash_.push_back(it->second);
  it->second = d;
  return d;
}

std::vector<int> SeedMedoids(const MapPool& pool, const std::vector<int>& map_of_sample, int K,
                             SplitMix64& rng) {
  const int D = pool.size();
  std::vector<int> medoids;
  medoids.push_back(map_of_sample[rng.Below(std::uint64_t(map_of_sample.size()))]);
  std::vector<std::int64_t> nearest(D);
  for (int d = 0; d < D; ++d) nearest[d] = Hamming(pool.Map(d), pool.Map(medoids[0]), pool.words());
  while (int(medoids.size()) < K) {
    std::uint64_t total = 0;
    for (int d = 0; d < D; ++d) total += std::uint64_t(pool.count(d)) * std::uint64_t(nearest[d]);
    if (total == 0) break;  // every distinct map is a medoid already
    const std::uint64_t r = rng.Below(total);
    std::uint64_t acc = 0;
    int pick = -1;
    for (int d = 0; d < D && pick < 0; ++d) {
      acc += std::uint64_t(pool.count(d)) * std::uint64_t(nearest[d]);
      if (r < acc) pick = d;
    }
    medoids.push_back(pick);
    for (int d = 0; d < D; ++d)
      nearest[d] = std::min(nearest[d], Hamming(pool.Map(d), pool.Map(pick), pool.words()));
  }
  return medoids;
}

Status RunKMedoids(const MapPool& pool, int max_iterations, const StopCheck& check,
                   std::vector<int>* medoids, std::vector<int>* group, int* iterations) {
  const int K = int(medoids->size());
  const int D = pool.size();
  group->assign(D, 0);
  std::vector<std::uint32_t> dist(std::size_t(D) * K);
  std::vector<int> dist_of(K, -1);  // the medoid whose distances column k holds
  std::int64_t samples = 0;
  for (int d = 0; d < D; ++d) samples += pool.count(d);
  std::vector<std::uint64_t> planes(
      std::size_t(pool.words()) *
      std::bit_width(std::uint64_t(std::max<std::int64_t>(samples, 1))));
  std::vector<std::vector<int>> members(K), last_members(K);
  *iterations = 0;
  for (int it = 0; it < max_iterations; ++it) {
    if (Status s = check(); !s.ok()) return s;
    ++*iterations;
    for (int k = 0; k < K; ++k) {
      if (dist_of[k] == (*medoids)[k]) continue;
      DistancesTo(pool, (*medoids)[k], k, K, &dist);
      dist_of[k] = (*medoids)[k];
    }
    AssignGroups(pool, K, dist, group, &members);
    std::vector<int> next(K, -1);
    for (int g = 0; g < K; ++g) {
      // Medoids of the last round came from last_members: the same members, the same medoid.
      if (it > 0 && members[g] == last_members[g]) {
        next[g] = (*medoids)[g];
      } else {
        next[g] = GroupMedoid(pool, members[g], &planes);
      }
    }
    std::swap(members, last_members);
    const bool stable = next == *medoids;
    *medoids = std::move(next);
    if (stable) break;
  }
  return Status::Ok();
}

}  // namespace rescueplan::detail
