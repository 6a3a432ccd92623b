// Drawing a map set and a plan as SVG, in the style of the paper's figures: one panel per
// hypothesis (titled with its name and weight), fixed obstacles black, random obstacles present in
// that hypothesis gray, free cells white, the start red, the goal blue, the planning path dashed
// purple on every panel, and that hypothesis' obs_path and opt_path each in their own colour
// (warm colours for obs paths, cool ones for opt paths, one per hypothesis), with a legend that
// lists only what is drawn. Line widths and markers scale with the panel, so small cells still
// show them.
// Obstacle cells are merged into horizontal runs so 512 x 512 maps stay a few MB.
//
// Thread-safety: pure functions.
#pragma once

#include <string>
#include <vector>

#include "rescueplan/core/map_set.h"
#include "rescueplan/core/status.h"
#include "rescueplan/v1/planner.pb.h"

namespace rescueplan::client {

struct RenderOptions {
  double panel_pixels = 480;  // Longest side of one panel's grid, pixels.
  int columns = 3;            // Panels per row (fewer when there are fewer hypotheses).
  std::string title;          // Optional heading above the panels.
  // The session's posterior weights, one per hypothesis in map set order, when the session has a
  // belief: the panels then say "posterior w = ..., prior ...". Empty: the prior weights.
  std::vector<double> posterior;
};

// `plan` may be null (maps only). Every panel is a <g class="panel" id="panel-K"> (K 1-based).
std::string RenderSvg(const MapSet& maps, const rescueplan::v1::PlanResponse* plan,
                      const RenderOptions& options);

// Converts an SVG file to PNG with rsvg-convert (librsvg2-bin). kFailedPrecondition when
// rsvg-convert is not installed, kInternal when it fails.
Status ConvertSvgToPng(const std::string& svg_path, const std::string& png_path);

}  // namespace rescueplan::client
