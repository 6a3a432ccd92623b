// Drawing one closed-loop mission (algorithms.md §10) as SVG: the TRUE world's obstacles dark,
// every hypothesis' obstacles faintly underneath (a cell blocked in more hypotheses is darker), the
// driven path, the start (red) and goal (blue), and for each hypothesis that died a cross where
// the robot stood and a ring on the first observed cell it got wrong, labelled "h<k> @<step>".
// A legend and optional title below / above the grid. Obstacle cells are merged into horizontal
// runs so large maps stay small files.
//
// The input is a plain struct so the drawing can come from a core MissionResult (MissionDrawingOf)
// or from a saved `simulate --json` response alike.
// Thread-safety: pure functions.
#pragma once

#include <string>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/mission.h"
#include "rescueplan/core/status.h"

namespace rescueplan::client {

struct MissionDrawing {
  Grid truth;                      // The true world (required, rows x cols >= 1).
  std::vector<Grid> hypotheses;    // The hypotheses (same size; may be empty).
  std::vector<std::string> names;  // Their names ("map1" ...); may be empty.
  Cell start, goal;
  Path driven;  // Row-major cell indices, start .. end.
  std::vector<HypothesisDeath> deaths;
  std::string title;  // Optional heading.
};

// The drawing of a finished mission; `maps` may be null (no hypotheses drawn).
MissionDrawing MissionDrawingOf(const MapSet* maps, const Grid& truth, Cell start, Cell goal,
                                const MissionResult& result);

// kInvalidArgument when the truth is empty, a hypothesis has another size, or a path cell, the
// start, the goal or a death lies outside the grid.
Result<std::string> RenderMissionSvg(const MissionDrawing& drawing, double pixels = 600);

}  // namespace rescueplan::client
