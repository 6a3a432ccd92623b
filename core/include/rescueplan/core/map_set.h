// MapSet: N hypotheses (possible worlds) of one size, resolution and origin, with weights that
// sum to 1 (algorithms.md §1). Fixed and random obstacles are derived here, never trusted from
// input.
//
// Build one with MapSet::Create, which validates and derives; a MapSet is immutable afterwards,
// so const access from many threads is safe.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/grid.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/stop.h"

namespace rescueplan {

// Most hypotheses one map set may hold: per-cell hypothesis masks are 64-bit words, and the
// exact strategy's alive sets are 64-bit masks.
inline constexpr int kMaxHypotheses = 64;
// Most cells one grid may hold (8192 x 8192): cell indices are 32-bit, and a map set of 64
// hypotheses this large already needs ~4.5 GB. Larger inputs get kResourceExhausted.
inline constexpr std::size_t kMaxGridCells = std::size_t(1) << 26;

struct Hypothesis {
  std::string name;   // Free text, e.g. "map1"; empty names become "map<k>" (1-based).
  double weight = 0;  // Subjective probability w_i, finite and > 0.
  Grid grid;          // Occupancy of this world (after the fixed layer is OR-ed in).
};

// Input of MapSet::Create.
struct MapSetInput {
  int rows = 0;
  int cols = 0;
  double resolution = 1.0;  // Metres per cell side, finite and > 0.
  double origin_x = 0.0;    // World x (metres) of the outer corner of cell (rows-1, 0) ...
  double origin_y = 0.0;    // ... i.e. the lower-left corner of the grid, ROS map_server style.
  std::vector<Hypothesis> hypotheses;
  // Optional explicit fixed-obstacle layer (empty, or rows x cols): OR-ed into every hypothesis.
  Grid fixed_layer;
  // When true, weights are divided by their sum; when false they must sum to 1 within 1e-6.
  bool normalise_weights = false;
};

// Sets to's rows, cols, resolution, origin_x and origin_y from `from`'s, read as fields (a
// MapSetInput, a HypothesisPrior) or as accessors (a MapSet, a proto message).
template <class From, class To>
void CopyGeometry(const From& from, To* to) {
  if constexpr (requires { from.rows(); }) {
    to->rows = from.rows();
    to->cols = from.cols();
    to->resolution = from.resolution();
    to->origin_x = from.origin_x();
    to->origin_y = from.origin_y();
  } else {
    to->rows = from.rows;
    to->cols = from.cols;
    to->resolution = from.resolution;
    to->origin_x = from.origin_x;
    to->origin_y = from.origin_y;
  }
}

class MapSet;
// An input with `maps`' size, resolution and origin and normalise_weights set, no hypotheses:
// the start of a map set derived from another (the effective map sets of the mission loop).
MapSetInput InputLike(const MapSet& maps);

class MapSet {
 public:
  // Validates the input (kInvalidArgument naming the field: a size that differs, a weight that is
  // not finite or not > 0, weights not summing to 1 within 1e-6 unless normalising, more than
  // kMaxHypotheses, no hypotheses, bad resolution) and derives the obstacle layers.
  // Also kInvalidArgument: rows or cols < 1, origin not finite, a fixed layer that is neither
  // empty nor rows x cols. kResourceExhausted: more than kMaxGridCells cells.
  // Checks run in this order: sizes, resolution, origin, hypothesis count, then per hypothesis
  // (in index order) its grid size and weight, then the weight sum, then the fixed layer.
  // Cell values other than 0 are read as blocked and stored as 1.
  static Result<MapSet> Create(MapSetInput input);

  int rows() const { return rows_; }
  int cols() const { return cols_; }
  std::size_t cells() const { return std::size_t(rows_) * cols_; }
  double resolution() const { return resolution_; }
  double origin_x() const { return origin_x_; }
  double origin_y() const { return origin_y_; }
  int size() const { return int(hypotheses_.size()); }  // N
  const Hypothesis& hypothesis(int i) const { return hypotheses_[i]; }
  const std::vector<Hypothesis>& hypotheses() const { return hypotheses_; }
  double weight(int i) const { return hypotheses_[i].weight; }
  const Grid& grid(int i) const { return hypotheses_[i].grid; }

  // Cells blocked in every hypothesis (fixed obstacles).
  const Grid& fixed() const { return fixed_; }
  // Cells blocked in at least one hypothesis (fixed or random): the pessimistic world.
  const Grid& any_blocked() const { return any_blocked_; }
  // Bit i set when the cell is blocked in hypothesis i (row-major), for vectorised searches.
  const std::vector<std::uint64_t>& blocked_mask() const { return mask_; }
  // Mask with the low N bits set.
  std::uint64_t all_mask() const { return all_mask_; }
  bool IsRandomObstacle(CellIndex index) const {
    return mask_[index] != 0 && mask_[index] != all_mask_;
  }

  // Bytes held by this map set (for session memory accounting).
  std::size_t MemoryBytes() const;

  // Changes for the owner of a private, non-const map set that follows small changes instead of
  // rebuilding it (the mission loop's BeliefFields::EffectiveMapSet). A map set shared as const
  // is never changed. Both leave it exactly as Create would have built it from the changed input.
  // Sets cell `index` of hypothesis i and re-derives that cell's fixed, any-blocked and mask.
  void SetCell(int i, CellIndex index, bool blocked);
  // Replaces the weights by `weights` (size() entries, finite and > 0) divided by their sum, as
  // Create does with normalise_weights. kInvalidArgument (map set unchanged) otherwise.
  Status SetWeights(const std::vector<double>& weights);
  // Moves the hypotheses out (their grids to reuse in another map set); leaves this map set
  // without hypotheses, to be destroyed.
  std::vector<Hypothesis> TakeHypotheses() { return std::move(hypotheses_); }

  // World frame (metres) <-> cell, ROS map_server style: (origin_x, origin_y) is the lower-left
  // corner of the grid, i.e. the outer corner of cell (rows-1, 0); x grows with col, y grows
  // upwards (towards row 0). Cell (r, c) covers x in [origin_x + c*res, origin_x + (c+1)*res)
  // and y in [origin_y + (rows-1-r)*res, origin_y + (rows-r)*res): half-open, so a point on a
  // shared edge belongs to the cell right of it / above it, and the top and right outer edges
  // are outside. Its centre is (origin_x + (c+0.5)*res, origin_y + (rows-r-0.5)*res).
  // CellAt returns false (and leaves *out alone) when the point is outside the grid or not
  // finite.
  bool CellAt(double x, double y, Cell* out) const;
  void CellCentre(Cell c, double* x, double* y) const;

 private:
  int rows_ = 0, cols_ = 0;
  double resolution_ = 1.0, origin_x_ = 0.0, origin_y_ = 0.0;
  std::vector<Hypothesis> hypotheses_;
  Grid fixed_, any_blocked_;
  std::vector<std::uint64_t> mask_;
  std::uint64_t all_mask_ = 0;
};

// algorithms.md §2 request checks, in this order, each naming the hypothesis (by 0-based index and
// name) and cell: start or goal outside the grid (kInvalidArgument); start equals goal
// (kInvalidArgument); start or goal blocked in some hypothesis (kFailedPrecondition); goal not
// reachable from start in some hypothesis (kFailedPrecondition, checked with traditional A*).
//
// The reachability check is a traditional A* per hypothesis, i.e. opt_path_i itself: when
// `optimal_paths` is not null it receives those N results (in hypothesis order) on success, so a
// planner need not search them again.
Status ValidateRequest(const MapSet& maps, Cell start, Cell goal, const SearchOptions& options,
                       const StopCheck& stop = NeverStop(),
                       std::vector<SearchResult>* optimal_paths = nullptr);

}  // namespace rescueplan
