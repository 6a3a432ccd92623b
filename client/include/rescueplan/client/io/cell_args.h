// Cells and points written as text on the command line or in path files: "44,4" or "44 4" is a
// cell (row, col), "12.5,3" a point (x, y) in metres. Strict: no trailing characters, no
// out-of-range integers, finite numbers only.
//
// Thread-safety: pure functions.
#pragma once

#include <string>
#include <utility>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/status.h"

namespace rescueplan::client {

// "44,4" or "44 4" -> Cell (row, col); kInvalidArgument naming `what` otherwise.
Result<Cell> ParseCellArg(const std::string& text, const std::string& what);
// "12.5,3" -> (x, y) in metres.
Result<std::pair<double, double>> ParsePointArg(const std::string& text, const std::string& what);

}  // namespace rescueplan::client
