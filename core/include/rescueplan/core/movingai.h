// Readers for the MovingAI benchmark formats (Sturtevant 2012): `.map` grids and `.scen` query
// lists. Errors are kInvalidArgument with the 1-based line number and what is wrong (wrong
// header, short or long rows, unknown characters, too few or too many rows, bad numbers, wrong
// column count), never a crash. CRLF line endings are accepted; a file that cannot be opened is
// kInvalidArgument too ("<path>: cannot open file"), since kNotFound means "no path" here.
//
// Thread-safety: pure functions.
#pragma once

#include <string>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/status.h"

namespace rescueplan {

// `.map`: "type octile", "height H", "width W", "map", then H rows of W characters.
// '.', 'G', 'S' are free; '@', 'O', 'T', 'W' are blocked.
Result<Grid> ParseMovingAiMap(const std::string& text);
Result<Grid> ReadMovingAiMap(const std::string& path);  // Error messages start with the path.

struct ScenQuery {
  int bucket = 0;
  std::string map;  // Map path as written in the file.
  int map_width = 0, map_height = 0;
  Cell start, goal;  // (row, col): the file's y is the row, x the column.
  double optimal_length = 0;
  std::string optimal_text;  // The length as printed, for the precision rule of algorithms.md §3.
};

// `.scen`: "version 1" (or "version 1.0") then rows of 9 tab-separated columns (a row without
// any tab may be space-separated); blank lines are skipped. Coordinates must lie inside the
// row's stated map width and height.
Result<std::vector<ScenQuery>> ParseMovingAiScen(const std::string& text);
Result<std::vector<ScenQuery>> ReadMovingAiScen(const std::string& path);

// One unit of the last printed digit of `printed` ("3.82843" -> 1e-5, "4786" -> 1).
double LastDigitUnit(const std::string& printed);

// How a path's length compares with a query's printed optimum (algorithms.md §3: within one unit of
// the last printed digit). Berlin_1_256.map.scen was generated with sqrt(2) rounded to 1.414213562,
// which puts long paths up to 6.6 units below the true length, so a second reading counts too:
// the printed value recomputed from the path's own straight and diagonal step counts with that
// rounded sqrt(2). Both readings need the right step counts, so neither hides a wrong path
// (docs/decisions.md).
enum class ScenVerdict {
  kMatch = 0,              // Within one unit with the true sqrt(2).
  kMatchRoundedSqrt2 = 1,  // Within one unit only with sqrt(2) = 1.414213562.
  kMismatch = 2,           // Neither.
};
struct ScenCheck {
  ScenVerdict verdict = ScenVerdict::kMismatch;
  long straight = 0, diagonal = 0;  // Step counts of the path.
  double length = 0;                // straight + diagonal * sqrt(2), cell units.
  double error_units = 0;           // |difference| in units of the last digit, for the reading
                                    // that matched (the true one when neither did).
};
// `path` is a chain of cell indices on a grid `cols` wide (a one-cell path has length 0).
ScenCheck CheckScenLength(const ScenQuery& query, const Path& path, int cols);

}  // namespace rescueplan
