// Core-private part of the hypothesis generator (hypotheses.h documents the rules): the pool of
// distinct sample maps, held as bitsets over the random cells, and the k-medoids clustering on
// it (seeding, assignment, medoid update). Everything is integer arithmetic, so any evaluation
// order gives the same result; the rules for ties are those of hypotheses.h.
//
// Memory: one bit per random cell per distinct map (in blocks, so the pool never reallocates
// and copies), plus O(maps x K) cached distances and O(log2(M) x words) counters for one group.
// Thread-safety: values; no shared state.
#pragma once

#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

#include "rescueplan/core/rng.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/stop.h"

namespace rescueplan::detail {

// The distinct sample maps, each a bitset of `words` 64-bit words over the random cells, in the
// order of their first sample.
class MapPool {
 public:
  explicit MapPool(int words) : words_(words) {}
  int words() const { return words_; }
  int size() const { return int(count_.size()); }
  const std::uint64_t* Map(int d) const {
    return blocks_[std::size_t(d) / kBlockMaps].get() + std::size_t(d % kBlockMaps) * words_;
  }
  std::int64_t count(int d) const { return count_[d]; }
  int first_sample(int d) const { return first_sample_[d]; }
  // Adds sample m's map (`words` words): pooled with an identical earlier map, else appended.
  // Returns the map's index.
  int Add(const std::uint64_t* map, int m);

 private:
  static constexpr int kBlockMaps = 64;
  std::uint64_t* Append();
  int words_ = 0;
  std::vector<std::unique_ptr<std::uint64_t[]>> blocks_;
  std::vector<std::int64_t> count_;  // samples with map d
  std::vector<int> first_sample_;    // lowest sample index with map d (increasing in d)
  std::vector<int> next_same_hash_;  // chain of maps with an equal hash, -1 ends it
  std::unordered_map<std::uint64_t, int> first_with_hash_;
};

std::int64_t Hamming(const std::uint64_t* a, const std::uint64_t* b, int words);

// k-medians++ seeding (hypotheses.h): fewer than K medoids when every distinct map is one.
std::vector<int> SeedMedoids(const MapPool& pool, const std::vector<int>& map_of_sample, int K,
                             SplitMix64& rng);

// Alternating k-medoids until no medoid changes or max_iterations rounds. `group` receives each
// map's final group; `iterations` the rounds run.
Status RunKMedoids(const MapPool& pool, int max_iterations, const StopCheck& check,
                   std::vector<int>* medoids, std::vector<int>* group, int* iterations);

}  // namespace rescueplan::detail
