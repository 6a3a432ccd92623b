// Reading a path to score (`rescueplan evaluate --path FILE`). Two formats, told apart by the
// first non-blank character:
// - text: one cell per line, "row col" or "row,col" (0-based); blank lines and lines starting
//   with '#' are skipped;
// - JSON ('[' or '{'): a list of cells [{"row": 44, "col": 4}, ...], an object {"path": [...]}
//   (an EvaluatePathRequest), or a saved `plan --json` response (its primary planning_path).
// JSON is read with protobuf's parser. Errors name the file and, for text, the line.
//
// Thread-safety: pure functions.
#pragma once

#include <string>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/status.h"

namespace rescueplan::client {

Result<std::vector<Cell>> ParsePathText(const std::string& text, const std::string& name);
Result<std::vector<Cell>> ReadPathFile(const std::string& path);

}  // namespace rescueplan::client
