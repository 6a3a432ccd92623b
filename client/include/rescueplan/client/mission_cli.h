// Pieces of the mission subcommands (`simulate`, `observe`, and `render --mission-json`) that are
// worth testing on their own: strategy names, the true-map reader, requests built from command
// line values, the text reports, and the drawing of a SimulateMission response.
//
// Thread-safety: pure functions.
#pragma once

#include <string>
#include <vector>

#include "rescueplan/client/plan_options.h"
#include "rescueplan/client/render_mission.h"
#include "rescueplan/core/grid.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/status.h"
#include "rescueplan/v1/planner.pb.h"

namespace rescueplan::client {

// "freespace", "most-likely" (or "most_likely"), "pessimistic", "fused", "exact", "auto";
// kInvalidArgument naming the value otherwise.
Result<rescueplan::v1::Strategy> ParseMissionStrategy(const std::string& text);
// "on-change" / "every-step".
Result<rescueplan::v1::ReplanRule> ParseReplanRule(const std::string& text);

// A map file of any client format (by extension: .map, .yaml/.yml, .txt) as a grid.
Result<Grid> ReadGridFile(const std::string& path);
// The grid as a CellLayer (one byte per cell).
rescueplan::v1::CellLayer ToCellLayer(const Grid& grid);

// The observed cells of `observe`: "R,C" cells and a patch of text rows ('.' free, '#' blocked,
// '?' not observed) whose first character is cell `patch_at` (ignored without rows).
Status AddObservedCells(const std::vector<std::string>& free_cells,
                        const std::vector<std::string>& blocked_cells, const std::string& patch_at,
                        const std::vector<std::string>& patch_rows,
                        rescueplan::v1::ObserveRequest* request);

// Human-readable reports.
std::string FormatSimulateText(const rescueplan::v1::SimulateMissionResponse& r, const MapSet* maps,
                               int sensor_radius, bool with_trace);
std::string FormatObserveText(const rescueplan::v1::ObserveResponse& r);

// The drawing of a mission response in `truth` (the hypotheses from `maps` when not null).
// kInvalidArgument when the response's cells do not fit the truth.
Result<MissionDrawing> DrawingOfResponse(const rescueplan::v1::SimulateMissionResponse& r,
                                         const Grid& truth, const MapSet* maps);

// Writes the drawing to `path`: SVG, or PNG (by extension) through rsvg-convert.
Status WriteMissionFigure(const MissionDrawing& drawing, const std::string& path);

// `render --mission-json FILE --truth FILE`: draws a saved `simulate --json` response in its true
// map, with the target's hypotheses faintly when a map source or session is given. Returns the
// exit code (failures printed as one line). mission_commands.cpp.
int RenderMissionJson(const TargetOptions& target, const std::string& json_path,
                      const std::string& truth_path, const std::string& output,
                      const std::string& title);

}  // namespace rescueplan::client
