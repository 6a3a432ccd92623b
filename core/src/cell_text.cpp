// Cells as text (see cell_text.h).
#include "rescueplan/core/cell_text.h"

namespace rescueplan {

std::string FormatCell(std::int64_t row, std::int64_t col) {
  // Built with append: GCC 12 warns falsely (-Wrestrict) on "(" + std::to_string(...).
  std::string s = "(row ";
  s.append(std::to_string(row)).append(", col ").append(std::to_string(col)).append(")");
  return s;
}

std::string FormatCell(Cell cell) { return FormatCell(cell.row, cell.col); }

std::string FormatCellIndex(CellIndex index, int cols) {
  return cols > 0 ? FormatCell(index / cols, index % cols) : FormatCell(index, 0);
}

int CellCharValue(char c, CellChars set) {
  switch (c) {
    case '.':
    case 'G':
    case 'S': return 0;
    case '@':
    case 'O':
    case 'T':
    case 'W': return 1;
    case '#': return set == CellChars::kText ? 1 : -1;
    default: return -1;
  }
}

const char* AcceptedCellChars(CellChars set) {
  return set == CellChars::kText ? "'.', 'G', 'S' free; '#', '@', 'O', 'T', 'W' blocked"
                                 : "'.', 'G', 'S' free; '@', 'O', 'T', 'W' blocked";
}

}  // namespace rescueplan
