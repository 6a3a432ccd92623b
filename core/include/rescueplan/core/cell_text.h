// Cells as text, one way everywhere: FormatCell writes a cell in messages and reports as
// "(row 0, col 49)", and CellCharValue is THE table of text-row characters, used by
// Grid::FromText, the MovingAI reader, the API's uploads and the client's map readers.
//
// Characters (algorithms.md §3's MovingAI set, plus '#' outside MovingAI files):
//   free:    '.' 'G' 'S'
//   blocked: '@' 'O' 'T' 'W', and '#' (text rows, uploads; not in a MovingAI .map)
//
// Thread-safety: pure functions.
#pragma once

#include <cstdint>
#include <string>

#include "rescueplan/core/cell.h"

namespace rescueplan {

// "(row 0, col 49)". 64-bit, so a cell computed outside the grid (an observed patch reaching
// past INT_MAX) is shown as computed, not wrapped.
std::string FormatCell(std::int64_t row, std::int64_t col);
std::string FormatCell(Cell cell);
// The cell of row-major `index` in a grid of `cols` columns.
std::string FormatCellIndex(CellIndex index, int cols);

// Which characters a reader accepts: MovingAI .map files are strict; text rows and uploads also
// take '#'.
enum class CellChars { kMovingAi, kText };

// 0 free, 1 blocked, -1 not a cell character of `set`.
int CellCharValue(char c, CellChars set = CellChars::kText);

// Every accepted character in words, for error messages, e.g. "'.', 'G', 'S' free; '#', '@',
// 'O', 'T', 'W' blocked".
const char* AcceptedCellChars(CellChars set = CellChars::kText);

}  // namespace rescueplan
