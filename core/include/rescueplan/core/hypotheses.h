// The hypothesis generator (SPEC 8, paper section 2.1): from a prior of fixed obstacles plus
// uncertain obstacles (each a set of cells with a probability of being present), draw M sample
// maps, cluster them into K groups by Hamming distance (k-medoids), and return each group's
// medoid with weight group size / M (empty groups dropped, identical medoids merged).
//
// Determinism: same version, same seed, same output on every platform. The random generator and
// draw order are documented in the implementation and docs/decisions.md.
// Thread-safety: a pure function.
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
  std::string name;          // Optional, e.g. "rubble-3".
  std::vector<int> cells;    // Row-major cell indices covered by the obstacle.
  double probability = 0.5;  // Chance the obstacle is present, in [0, 1].
};

// A rectangle of cells [row0, row0 + height) x [col0, col0 + width) as an obstacle's cell list.
std::vector<int> RectangleCells(int rows, int cols, int row0, int col0, int height, int width);

struct HypothesisPrior {
  int rows = 0, cols = 0;
  double resolution = 1.0;
  double origin_x = 0.0, origin_y = 0.0;
  Grid fixed;                                // Fixed obstacles (rows x cols).
  std::vector<UncertainObstacle> obstacles;  // Uncertain obstacles.
};

struct GeneratorOptions {
  int samples = 200;        // M: sample maps drawn, >= 1.
  int clusters = 3;         // K: groups (hypotheses at most), 1 .. kMaxHypotheses.
  std::uint64_t seed = 1;   // Seed of the random generator.
  int max_iterations = 50;  // k-medoids iterations bound.
};

// kInvalidArgument naming the bad field (probability outside [0, 1], cell outside the grid,
// samples < 1, clusters out of range, fixed layer of the wrong size).
Result<MapSet> GenerateHypotheses(const HypothesisPrior& prior, const GeneratorOptions& options,
                                  const StopCheck& stop = NeverStop());

}  // namespace rescueplan
