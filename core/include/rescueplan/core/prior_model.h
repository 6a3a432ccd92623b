// PriorModel: the command team's prior as a validated value (algorithms.md §8 and §10.14): a
// fixed layer plus uncertain obstacles, each a set of covered cells with a presence probability,
// obstacles independent of each other. It is the same description GenerateHypotheses draws from
// (HypothesisPrior), kept with a per-cell index of the obstacles that cover each cell, which the
// posterior (posterior.h) conditions on.
//
// A session that only has K weighted hypotheses gets a model derived from them by
// PriorModel::FromHypotheses (the rule is written at that function and in algorithms.md §10.14).
//
// Thread-safety: immutable after Create / FromHypotheses; const access from many threads is safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/hypotheses.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/status.h"

namespace rescueplan {

// How FromHypotheses turns the random cells of K hypotheses into uncertain obstacles.
enum class DeriveRule {
  // Every random cell is its own one-cell obstacle (the default).
  kPerCell,
  // 8-connected random cells blocked in exactly the same hypotheses form one obstacle (a heap
  // of rubble that is in some maps and not in others stays one object).
  kConnectedSameMask,
};

struct DeriveOptions {
  DeriveRule rule = DeriveRule::kPerCell;
};

class PriorModel {
 public:
  PriorModel() = default;

  // Validates `prior` (kInvalidArgument naming the field: rows or cols < 1, more than
  // kMaxGridCells cells, a fixed layer neither 0 x 0 nor rows x cols, an obstacle without cells,
  // a cell outside the grid, a probability not finite or outside [0, 1]) and builds the index.
  // An obstacle listing a cell twice covers it once.
  static Result<PriorModel> Create(HypothesisPrior prior);

  // The derived-model rule, with weights w_i of the map set (they sum to 1):
  // - a cell blocked in every hypothesis (MapSet::fixed) is fixed;
  // - a cell blocked in some but not all hypotheses (a random cell) is covered by one uncertain
  //   obstacle whose probability is the weighted blocked frequency sum_{i blocks c} w_i, which
  //   is in (0, 1); kPerCell: one obstacle per random cell, in ascending cell index, named
  //   "r<row>c<col>"; kConnectedSameMask: one obstacle per 8-connected set of random cells with
  //   the same set of blocking hypotheses, ordered by its lowest cell index, named after it;
  // - every other cell is free.
  // Size, resolution and origin are the map set's. Drawing from the derived model reproduces
  // each cell's blocked frequency but not the hypotheses' correlations between obstacles (the
  // mixture of posterior.h keeps the hypotheses themselves for that).
  static Result<PriorModel> FromHypotheses(const MapSet& maps, const DeriveOptions& options = {});

  const HypothesisPrior& prior() const { return prior_; }
  int rows() const { return prior_.rows; }
  int cols() const { return prior_.cols; }
  std::size_t cells() const { return std::size_t(prior_.rows) * std::size_t(prior_.cols); }
  int obstacle_count() const { return int(prior_.obstacles.size()); }
  const UncertainObstacle& obstacle(int j) const { return prior_.obstacles[j]; }
  double probability(int j) const { return prior_.obstacles[j].probability; }
  // Obstacle j's cells, ascending and without repeats.
  std::span<const CellIndex> obstacle_cells(int j) const {
    return {obstacle_cells_.data() + obstacle_begin_[j],
            obstacle_cells_.data() + obstacle_begin_[j + 1]};
  }
  bool IsFixed(CellIndex c) const { return has_fixed_ && prior_.fixed.Blocked(c); }
  // The obstacles covering cell c, ascending (empty when none does). O(log covered cells).
  std::span<const int> Covering(CellIndex c) const;

  // The map of one world: the fixed layer plus the cells of every obstacle j with present[j]
  // != 0 (present has obstacle_count() entries).
  Grid WorldGrid(std::span<const std::uint8_t> present) const;

  // Bytes held (for a caller's memory budget).
  std::size_t MemoryBytes() const;

 private:
  HypothesisPrior prior_;
  bool has_fixed_ = false;
  std::vector<std::size_t> obstacle_begin_;  // obstacle j: [begin[j], begin[j+1]) in cells_
  std::vector<CellIndex> obstacle_cells_;
  std::vector<CellIndex> covered_;        // cells covered by some obstacle, ascending
  std::vector<std::size_t> cover_begin_;  // covered_[k]'s obstacles: [begin[k], begin[k+1])
  std::vector<int> cover_obstacle_;
};

}  // namespace rescueplan
