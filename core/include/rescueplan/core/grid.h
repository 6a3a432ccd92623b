// Grid geometry: cells, the move model and its corner rule, heuristics and the Grid occupancy
// raster. A cell is (row, col), 0-based, row 0 at the top, col 0 at the left (algorithms.md §2).
// Cells are addressed by their row-major index `row * cols + col` (a CellIndex) everywhere inside
// the core. All search lengths inside the core are in cell units (a straight step costs 1); reports
// multiply by the map set's resolution to give metres.
//
// Thread-safety: Grid is a value; const access is safe from many threads.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "rescueplan/core/cell.h"
#include "rescueplan/core/options.h"
#include "rescueplan/core/status.h"

namespace rescueplan {

// Cell, CellIndex and kMaxAddressableCells: cell.h.

inline constexpr double kSqrt2 = 1.41421356237309504880;
// Two costs are equal when they differ by at most this (algorithms.md §3 tie rule).
inline constexpr double kCostEpsilon = 1e-9;

// An exact path cost (algorithms.md §3): `straight` steps of 1 and `diagonal` steps of sqrt(2),
// worth straight + diagonal * sqrt(2). `straight == kUnreachedSteps` means unreachable (+inf).
// GoalField stores these; A* and DistanceField compare the same order as integer keys.
struct StepCount {
  std::uint32_t straight = 0;
  std::uint32_t diagonal = 0;
};
inline constexpr std::uint32_t kUnreachedSteps = 0xffffffffu;

// Neighbour offsets in the fixed generation order used by every search (algorithms.md §3): the four
// straight moves N, W, E, S first, then the diagonals NW, NE, SW, SE. 4-connected searches use
// the first four only.
struct Offset {
  int dr;
  int dc;
};
inline constexpr Offset kNeighbourOffsets[8] = {{-1, 0},  {0, -1}, {0, 1},  {1, 0},
                                                {-1, -1}, {-1, 1}, {1, -1}, {1, 1}};
inline constexpr int NeighbourCount(Connectivity c) { return c == Connectivity::kEight ? 8 : 4; }

// The move model's distance D between two cells (octile for 8-connected, Manhattan for
// 4-connected), in cell units. It is also the default heuristic.
inline double MoveDistance(int dr, int dc, Connectivity c) {
  const double ar = dr < 0 ? -dr : dr;
  const double ac = dc < 0 ? -dc : dc;
  if (c == Connectivity::kFour) return ar + ac;
  const double lo = ar < ac ? ar : ac;
  const double hi = ar < ac ? ac : ar;
  return (hi - lo) + kSqrt2 * lo;
}

// algorithms.md §2's corner rule, the one definition every search and check uses: a diagonal move
// from (r, c) by (dr, dc) into a free target is legal when corner cutting is allowed, and otherwise
// only when both side cells (r + dr, c) and (r, c + dc) are free. This returns where the side
// cells let the move pass. `Bits` is bool for one world, or a per-hypothesis mask (bit i =
// hypothesis i) for the multi-map searches, which so get every hypothesis at once.
// `sides_inside`: where the side cells (and hence the target) are inside the grid; the
// `*_free` arguments: where each side cell is inside and free. Both a side cell's freedom and
// the target's own state are the caller's to test (the searches have them at hand already).
template <typename Bits>
constexpr Bits CornerRulePasses(Bits sides_inside, Bits side_row_free, Bits side_col_free,
                                bool allow_corner_cutting) {
  return allow_corner_cutting ? sides_inside : Bits(side_row_free & side_col_free);
}

// h(n) for the chosen heuristic, in cell units.
inline double HeuristicDistance(int dr, int dc, const SearchOptions& o) {
  if (o.heuristic == Heuristic::kEuclidean) return std::sqrt(double(dr) * dr + double(dc) * dc);
  return MoveDistance(dr, dc, o.connectivity);
}

// Occupancy raster of one world: 1 byte per cell, 1 = blocked, 0 = free.
class Grid {
 public:
  Grid() = default;
  // A free rows x cols grid. Precondition: rows, cols >= 0 and rows * cols <=
  // kMaxAddressableCells; a violation prints the sizes and aborts (in every build). Sizes from
  // outside the program go through Create instead.
  Grid(int rows, int cols) : rows_(rows), cols_(cols), blocked_(CheckedCells(rows, cols), 0) {}
  // The same, as a Result: kInvalidArgument for a negative side, kResourceExhausted for more
  // cells than a CellIndex can address.
  static Result<Grid> Create(int rows, int cols);

  int rows() const { return rows_; }
  int cols() const { return cols_; }
  std::size_t size() const { return blocked_.size(); }
  bool Inside(int r, int c) const { return r >= 0 && c >= 0 && r < rows_ && c < cols_; }
  bool Inside(Cell c) const { return Inside(c.row, c.col); }
  CellIndex Index(int r, int c) const { return r * cols_ + c; }
  CellIndex Index(Cell c) const { return Index(c.row, c.col); }
  Cell CellOf(CellIndex index) const { return {index / cols_, index % cols_}; }

  bool Blocked(CellIndex index) const { return blocked_[index] != 0; }
  bool Blocked(int r, int c) const { return blocked_[Index(r, c)] != 0; }
  void SetBlocked(int r, int c, bool b) { blocked_[Index(r, c)] = b ? 1 : 0; }
  void SetBlocked(CellIndex index, bool b) { blocked_[index] = b ? 1 : 0; }
  const std::vector<std::uint8_t>& data() const { return blocked_; }
  std::vector<std::uint8_t>& data() { return blocked_; }

  // Whether the move from cell `from` (inside) by offset (dr, dc) is legal here: the target is
  // inside and free and, for a diagonal, CornerRulePasses. `from` itself is not checked
  // for being free (the fused path may stand on a random obstacle of this world).
  bool MoveLegal(int from_r, int from_c, int dr, int dc, bool allow_corner_cutting) const {
    const int r = from_r + dr, c = from_c + dc;
    if (!Inside(r, c) || Blocked(r, c)) return false;
    if (dr == 0 || dc == 0) return true;
    return CornerRulePasses(true, !Blocked(from_r + dr, from_c), !Blocked(from_r, from_c + dc),
                            allow_corner_cutting);
  }

  // Text rows, '#' blocked and '.' free, one line per row (for tests and messages).
  std::string ToText() const;
  // Parses rows of '.'/'#' (also MovingAI characters). kInvalidArgument names the bad row.
  static Result<Grid> FromText(const std::vector<std::string>& rows);

 private:
  // rows * cols, or a printed message and abort when the constructor's precondition fails.
  static std::size_t CheckedCells(int rows, int cols);

  int rows_ = 0;
  int cols_ = 0;
  std::vector<std::uint8_t> blocked_;
};

// A path: the sequence of cell indices c_0 .. c_k. It may visit a cell twice (algorithms.md §5).
using Path = std::vector<CellIndex>;

// L(P) in cell units: the sum of step lengths (1 or sqrt(2)). Multiply by resolution for metres.
double PathLengthCells(const Path& path, int cols);

// Whether every step of `path` is a legal move in `grid` under `options` (and c_0 is free).
bool PathLegal(const Grid& grid, const Path& path, const SearchOptions& options);

}  // namespace rescueplan
