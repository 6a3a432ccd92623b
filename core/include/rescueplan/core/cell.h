// A cell of a grid and its row-major index: (row, col), 0-based, row 0 at the top, col 0 at the
// left (algorithms.md §2), addressed inside the core as `row * cols + col`. Apart from grid.h so
// that what only names cells (cell_text.h) needs no Grid.
//
// Thread-safety: plain values.
#pragma once

#include <cstdint>
#include <limits>

namespace rescueplan {

// A row-major cell index, row * cols + col. 32 bits, so a Grid holds at most
// kMaxAddressableCells cells (MapSet's kMaxGridCells is a smaller, memory-based limit).
using CellIndex = std::int32_t;
inline constexpr std::int64_t kMaxAddressableCells =
    std::int64_t(std::numeric_limits<CellIndex>::max()) + 1;

struct Cell {
  int row = 0;
  int col = 0;
  friend bool operator==(const Cell&, const Cell&) = default;
};

}  // namespace rescueplan
