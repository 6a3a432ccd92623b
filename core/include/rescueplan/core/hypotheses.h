// The hypothesis generator (algorithms.md §8, paper section 2.1): from a prior of fixed obstacles
// plus uncertain obstacles (each a set of cells with a probability of being present), draw M sample
// maps, cluster them into K groups by Hamming distance (k-medoids), and return each group's
// medoid with weight group size / M (empty groups dropped, identical medoids merged).
//
// Determinism: same version, same seed, same output on every platform. Everything below uses
// integer arithmetic except the one comparison u < p_j, so no standard-library distribution
// (whose output differs between implementations) is involved:
// - Random generator: SplitMix64 (Steele, Lea, Flood 2014; state += 0x9e3779b97f4a7c15, then
//   the xor-shift-multiply finaliser with 0xbf58476d1ce4e5b9 and 0x94d049bb133111eb), its state
//   starting at GeneratorOptions::seed. A uniform u in [0, 1) is the top 53 bits of one output
//   times 2^-53.
// - Draw order: for sample m = 0 .. M-1, for obstacle j = 0 .. J-1 in prior order, one draw u;
//   obstacle j is present in sample m when u < p_j (so p = 1 is always, p = 0 never present).
// - Distance: the Hamming distance between two sample maps is the number of cells whose state
//   differs (cell level: an obstacle's cells that are fixed, or also covered by another present
//   obstacle, do not count twice). Samples with identical maps are pooled (multiplicity), so
//   two medoids are never the same map and no group is ever empty.
// - Initial medoids (k-medians++ seeding, the same generator continuing after the draws): the
//   first is the map of sample number Below(M); each next one is a distinct map drawn with
//   probability proportional to (its number of samples) x (its distance to the nearest medoid
//   chosen so far), by r = Below(total) and a scan of the maps in order of their first sample
//   (the first whose running sum exceeds r). Below(n) is an unbiased integer in [0, n): draw
//   outputs until one is >= 2^64 mod n, and take it modulo n. Seeding stops early when every
//   distinct map is a medoid (then fewer than K hypotheses result).
// - k-medoids (alternating): assign every map to its nearest medoid (ties to the medoid chosen
//   earlier), then make each group's medoid the member with the least summed distance to the
//   group's samples (ties to the member whose first sample is lower); stop when no medoid
//   changes or after max_iterations rounds. Weights are group sizes (in samples) / M.
// - Output order: descending weight, then the group's lowest sample index; named "map1", "map2"
//   .. in that order. The fixed layer is the prior's fixed obstacles.
// Memory: see EstimateGeneratorBytes.
// Thread-safety: pure functions.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/stop.h"

namespace rescueplan {

struct UncertainObstacle {
  std::string name;              // Optional, e.g. "rubble-3".
  std::vector<CellIndex> cells;  // Row-major cell indices covered by the obstacle.
  double probability = 0.5;      // Chance the obstacle is present, in [0, 1].
};

// A rectangle of cells [row0, row0 + height) x [col0, col0 + width) as an obstacle's cell list,
// row-major, clipped to the rows x cols grid (empty when nothing is inside or a side is <= 0).
std::vector<CellIndex> RectangleCells(int rows, int cols, int row0, int col0, int height,
                                      int width);

struct HypothesisPrior {
  int rows = 0, cols = 0;
  double resolution = 1.0;
  double origin_x = 0.0, origin_y = 0.0;
  Grid fixed;                                // Fixed obstacles (rows x cols).
  std::vector<UncertainObstacle> obstacles;  // Uncertain obstacles.
};

// Most samples one call may draw (bounds the memory and time of the clustering).
inline constexpr int kMaxGeneratorSamples = 100000;

struct GeneratorOptions {
  int samples = 200;        // M: sample maps drawn, 1 .. kMaxGeneratorSamples.
  int clusters = 3;         // K: groups (hypotheses at most), 1 .. kMaxHypotheses.
  std::uint64_t seed = 1;   // Seed of the random generator.
  int max_iterations = 50;  // k-medoids iterations bound, >= 1.
};

// What the generator did, for tests and for tools that show the clustering.
struct GeneratorTrace {
  // samples[m][j] = 1 when obstacle j is present in sample m (draw order above).
  std::vector<std::vector<std::uint8_t>> samples;
  // Index (into the returned map set) of the hypothesis whose group holds sample m.
  std::vector<int> hypothesis_of_sample;
  // For each returned hypothesis: the lowest-numbered sample whose map is its medoid.
  std::vector<int> medoid_sample;
  int distinct_maps = 0;  // Distinct sample maps (cell level).
  int iterations = 0;     // k-medoids rounds run.
};

// kInvalidArgument naming the bad field (probability outside [0, 1], cell outside the grid, an
// obstacle without cells, samples or clusters out of range, max_iterations < 1, rows or cols
// < 1, fixed layer of the wrong size; a fixed layer of 0 x 0 means no fixed obstacles);
// MapSet::Create's statuses; stop-check statuses.
Result<MapSet> GenerateHypotheses(const HypothesisPrior& prior, const GeneratorOptions& options,
                                  const StopCheck& stop = NeverStop());
// An upper estimate of the bytes GenerateHypotheses holds at its peak for this request, for a
// caller's memory budget: the pool of distinct sample maps (one bit per random cell per sample:
// samples x min(cells, listed obstacle cells) / 8), its index, the clustering's caches
// (O(samples x clusters)), the per-cell scratch and the returned map set (O(clusters x cells)).
// Excludes a GeneratorTrace. O(obstacles); meaningful for any prior that passes validation
// (out-of-range counts are clamped to their limits).
std::int64_t EstimateGeneratorBytes(const HypothesisPrior& prior, const GeneratorOptions& options);

// The same, also filling `trace` (when not null) with the samples and the clustering.
Result<MapSet> GenerateHypothesesWithTrace(const HypothesisPrior& prior,
                                           const GeneratorOptions& options, GeneratorTrace* trace,
                                           const StopCheck& stop = NeverStop());

}  // namespace rescueplan
