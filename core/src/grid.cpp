#include "rescueplan/core/grid.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "rescueplan/core/cell_text.h"

namespace rescueplan {

namespace {

// Why rows x cols is not a valid grid size, or empty when it is.
std::string GridSizeProblem(std::int64_t rows, std::int64_t cols) {
  if (rows < 0 || cols < 0)
    return "grid of " + std::to_string(rows) + " x " + std::to_string(cols) +
           " cells: rows and cols must be >= 0";
  if (rows * cols > kMaxAddressableCells)
    return "grid of " + std::to_string(rows) + " x " + std::to_string(cols) + " = " +
           std::to_string(rows * cols) + " cells has more cells than a 32-bit cell index can " +
           "address (" + std::to_string(kMaxAddressableCells) + ")";
  return "";
}

}  // namespace

std::size_t Grid::CheckedCells(int rows, int cols) {
  const std::string problem = GridSizeProblem(rows, cols);
  if (!problem.empty()) {
    std::fprintf(stderr, "rescueplan: Grid constructed with a bad size: %s\n", problem.c_str());
    std::fflush(stderr);
    std::abort();
  }
  return std::size_t(rows) * std::size_t(cols);
}

Result<Grid> Grid::Create(int rows, int cols) {
  const std::string problem = GridSizeProblem(rows, cols);
  if (problem.empty()) return Grid(rows, cols);
  if (rows < 0 || cols < 0) return Status::InvalidArgument(problem);
  return Status::ResourceExhausted(problem);
}

std::string Grid::ToText() const {
  std::string out;
  out.reserve(std::size_t(rows_) * (cols_ + 1));
  for (int r = 0; r < rows_; ++r) {
    for (int c = 0; c < cols_; ++c) out.push_back(Blocked(r, c) ? '#' : '.');
    out.push_back('\n');
  }
  return out;
}

Result<Grid> Grid::FromText(const std::vector<std::string>& rows) {
  if (rows.empty()) return Status::InvalidArgument("grid text has no rows");
  // A trailing '\r' (text written on Windows) is not a cell.
  auto width_of = [](const std::string& s) {
    return s.size() - (!s.empty() && s.back() == '\r' ? 1 : 0);
  };
  const std::size_t cols = width_of(rows[0]);
  if (cols == 0) return Status::InvalidArgument("grid text row 0 is empty");
  if (rows.size() > (std::size_t(1) << 26) / cols) {
    return Status::InvalidArgument("grid text is too large: " + std::to_string(rows.size()) +
                                   " x " + std::to_string(cols) + " cells");
  }
  Grid grid(int(rows.size()), int(cols));
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const std::size_t w = width_of(rows[r]);
    if (w != cols) {
      return Status::InvalidArgument("grid text row " + std::to_string(r) + " has " +
                                     std::to_string(w) + " characters, expected " +
                                     std::to_string(cols));
    }
    for (std::size_t c = 0; c < cols; ++c) {
      const int v = CellCharValue(rows[r][c]);
      if (v < 0) {
        return Status::InvalidArgument("grid text row " + std::to_string(r) + ", column " +
                                       std::to_string(c) + ": unknown character '" +
                                       std::string(1, rows[r][c]) + "' (expected " +
                                       AcceptedCellChars() + ")");
      }
      grid.SetBlocked(int(r), int(c), v == 1);
    }
  }
  return grid;
}

double PathLengthCells(const Path& path, int cols) {
  // Summed from the start in path order, the same order in which a search accumulates g, so a
  // path's length and the search's g(goal) agree to the last bit.
  double length = 0;
  for (std::size_t j = 1; j < path.size(); ++j) {
    const int ra = path[j - 1] / cols, ca = path[j - 1] % cols;
    const int rb = path[j] / cols, cb = path[j] % cols;
    const int dr = std::abs(rb - ra), dc = std::abs(cb - ca);
    if (dr + dc == 1) {
      length += 1.0;
    } else if (dr == 1 && dc == 1) {
      length += kSqrt2;
    } else if (dr != 0 || dc != 0) {
      length += std::sqrt(double(dr) * dr + double(dc) * dc);  // not a move; still a length
    }
  }
  return length;
}

bool PathLegal(const Grid& grid, const Path& path, const SearchOptions& options) {
  if (path.empty()) return false;
  const int n = int(grid.size());
  if (path[0] < 0 || path[0] >= n || grid.Blocked(path[0])) return false;
  const bool eight = options.connectivity == Connectivity::kEight;
  for (std::size_t j = 1; j < path.size(); ++j) {
    if (path[j] < 0 || path[j] >= n) return false;
    const Cell a = grid.CellOf(path[j - 1]);
    const Cell b = grid.CellOf(path[j]);
    const int dr = b.row - a.row, dc = b.col - a.col;
    if (dr < -1 || dr > 1 || dc < -1 || dc > 1 || (dr == 0 && dc == 0)) return false;
    if (!eight && dr != 0 && dc != 0) return false;
    if (!grid.MoveLegal(a.row, a.col, dr, dc, options.allow_corner_cutting)) return false;
  }
  return true;
}

}  // namespace rescueplan
