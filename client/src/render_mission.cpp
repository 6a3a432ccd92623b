// SVG figure of one mission (see render_mission.h).
#include "rescueplan/client/render_mission.h"

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "rescueplan/client/svg_text.h"
#include "rescueplan/core/cell_text.h"

namespace rescueplan::client {
namespace {

constexpr const char* kTruthColour = "#263238";
constexpr const char* kHypothesisColour = "#1565c0";
constexpr const char* kDrivenColour = "#2e7d32";
constexpr const char* kStartColour = "#e53935";
constexpr const char* kGoalColour = "#1e40ff";
constexpr const char* kDeathColour = "#ef6c00";

// Locale-independent fixed-point number with two decimals.
std::string N(double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

// Horizontal runs of cells with the same non-zero `level`, one rect each, in `cls`.
void Runs(std::ostringstream& svg, const std::vector<int>& level, int rows, int cols, double x0,
          double y0, double s, const char* cls, const char* colour, int levels) {
  for (int r = 0; r < rows; ++r) {
    int c = 0;
    while (c < cols) {
      const int v = level[std::size_t(r) * cols + c];
      int e = c + 1;
      while (e < cols && level[std::size_t(r) * cols + e] == v) ++e;
      if (v > 0) {
        svg << "<rect class=\"" << cls << "\" x=\"" << N(x0 + c * s) << "\" y=\"" << N(y0 + r * s)
            << "\" width=\"" << N((e - c) * s) << "\" height=\"" << N(s) << "\" fill=\"" << colour
            << "\"";
        if (levels > 0) svg << " fill-opacity=\"" << N(0.08 + 0.32 * v / levels) << "\"";
        svg << "/>\n";
      }
      c = e;
    }
  }
}

Status Check(const MissionDrawing& d) {
  const Grid& t = d.truth;
  if (t.rows() < 1 || t.cols() < 1)
    return Status::InvalidArgument("mission drawing: empty true map");
  for (std::size_t i = 0; i < d.hypotheses.size(); ++i)
    if (d.hypotheses[i].rows() != t.rows() || d.hypotheses[i].cols() != t.cols())
      return Status::InvalidArgument("mission drawing: hypothesis " + std::to_string(i) +
                                     " is not the true map's size");
  auto cell = [&](Cell c, const std::string& what) {
    return t.Inside(c) ? Status::Ok()
                       : Status::InvalidArgument("mission drawing: " + what + " " + FormatCell(c) +
                                                 " is outside the grid");
  };
  if (Status s = cell(d.start, "start"); !s.ok()) return s;
  if (Status s = cell(d.goal, "goal"); !s.ok()) return s;
  for (int v : d.driven)
    if (v < 0 || std::size_t(v) >= t.size())
      return Status::InvalidArgument("mission drawing: driven cell index " + std::to_string(v) +
                                     " is outside the grid");
  for (const HypothesisDeath& x : d.deaths) {
    if (Status s = cell(x.robot, "death position"); !s.ok()) return s;
    if (Status s = cell(x.cell, "death cell"); !s.ok()) return s;
  }
  return Status::Ok();
}

std::string HypothesisLabel(const MissionDrawing& d, int k) {
  if (k >= 0 && std::size_t(k) < d.names.size() && !d.names[k].empty()) return d.names[k];
  return "h" + std::to_string(k + 1);
}

void Deaths(std::ostringstream& svg, const MissionDrawing& d, double x0, double y0, double s) {
  const double arm = std::max(2.0, s * 0.45);
  for (std::size_t k = 0; k < d.deaths.size(); ++k) {
    const HypothesisDeath& x = d.deaths[k];
    const double rx = x0 + (x.robot.col + 0.5) * s, ry = y0 + (x.robot.row + 0.5) * s;
    const double cx = x0 + (x.cell.col + 0.5) * s, cy = y0 + (x.cell.row + 0.5) * s;
    svg << "<g class=\"death\" data-hypothesis=\"" << x.hypothesis << "\">";
    svg << "<line x1=\"" << N(rx) << "\" y1=\"" << N(ry) << "\" x2=\"" << N(cx) << "\" y2=\""
        << N(cy) << "\" stroke=\"" << kDeathColour
        << "\" stroke-width=\"1\" stroke-dasharray=\"2,2\"/>";
    svg << "<path d=\"M" << N(rx - arm) << ',' << N(ry - arm) << " L" << N(rx + arm) << ','
        << N(ry + arm) << " M" << N(rx - arm) << ',' << N(ry + arm) << " L" << N(rx + arm) << ','
        << N(ry - arm) << "\" stroke=\"" << kDeathColour << "\" stroke-width=\"2\"/>";
    svg << "<circle cx=\"" << N(cx) << "\" cy=\"" << N(cy) << "\" r=\"" << N(s * 0.55)
        << "\" fill=\"none\" stroke=\"" << kDeathColour << "\" stroke-width=\"1.5\"/>";
    svg << "<text x=\"" << N(rx + arm + 2) << "\" y=\"" << N(ry - arm - 2 + 11.0 * (k % 3))
        << "\" font-family=\"sans-serif\" font-size=\"11\" fill=\"" << kDeathColour << "\">"
        << EscapeSvgText(HypothesisLabel(d, x.hypothesis)) << " @" << x.step << "</text></g>\n";
  }
}

void Legend(std::ostringstream& svg, double x, double y, bool hypotheses) {
  struct Entry {
    const char* label;
    const char* colour;
    int kind;  // 0 box, 1 line, 2 dot, 3 cross
  };
  std::vector<Entry> entries = {{"true obstacle", kTruthColour, 0}};
  if (hypotheses) entries.push_back({"hypotheses' obstacles (darker: more)", kHypothesisColour, 0});
  entries.push_back({"driven path", kDrivenColour, 1});
  entries.push_back({"start", kStartColour, 2});
  entries.push_back({"goal", kGoalColour, 2});
  entries.push_back({"hypothesis died (robot; ring: cell it got wrong)", kDeathColour, 3});
  svg << "<g class=\"legend\" font-family=\"sans-serif\" font-size=\"12\">\n";
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const double ex = x + (i % 2) * 300, ey = y + (i / 2) * 18;
    const Entry& e = entries[i];
    if (e.kind == 0)
      svg << "<rect x=\"" << N(ex) << "\" y=\"" << N(ey) << "\" width=\"12\" height=\"12\" fill=\""
          << e.colour << "\"" << (i == 1 ? " fill-opacity=\"0.3\"" : "") << "/>";
    else if (e.kind == 1)
      svg << "<line x1=\"" << N(ex) << "\" y1=\"" << N(ey + 6) << "\" x2=\"" << N(ex + 12)
          << "\" y2=\"" << N(ey + 6) << "\" stroke=\"" << e.colour << "\" stroke-width=\"3\"/>";
    else if (e.kind == 2)
      svg << "<circle cx=\"" << N(ex + 6) << "\" cy=\"" << N(ey + 6) << "\" r=\"5\" fill=\""
          << e.colour << "\"/>";
    else
      svg << "<path d=\"M" << N(ex + 1) << ',' << N(ey + 1) << " L" << N(ex + 11) << ','
          << N(ey + 11) << " M" << N(ex + 1) << ',' << N(ey + 11) << " L" << N(ex + 11) << ','
          << N(ey + 1) << "\" stroke=\"" << e.colour << "\" stroke-width=\"2\"/>";
    svg << "<text x=\"" << N(ex + 18) << "\" y=\"" << N(ey + 11) << "\">" << e.label << "</text>\n";
  }
  svg << "</g>\n";
}

}  // namespace

MissionDrawing MissionDrawingOf(const MapSet* maps, const Grid& truth, Cell start, Cell goal,
                                const MissionResult& result) {
  MissionDrawing d;
  d.truth = truth;
  if (maps)
    for (int i = 0; i < maps->size(); ++i) {
      d.hypotheses.push_back(maps->grid(i));
      d.names.push_back(maps->hypothesis(i).name);
    }
  d.start = start;
  d.goal = goal;
  d.driven = result.driven;
  d.deaths = result.deaths;
  return d;
}

Result<std::string> RenderMissionSvg(const MissionDrawing& d, double pixels) {
  if (Status s = Check(d); !s.ok()) return s;
  const int rows = d.truth.rows(), cols = d.truth.cols();
  const double s = std::min(16.0, std::max(1.0, pixels) / std::max(rows, cols));
  const double margin = 16, title_h = d.title.empty() ? 0 : 26;
  const double x0 = margin, y0 = margin + title_h;
  const int legend_lines = 3;  // Up to six entries in two columns.
  // 15 px sans-serif averages under 8 px per character: room for the title.
  const double width = std::max(
      {x0 + cols * s + margin, 2 * margin + 600, 2 * margin + 8.0 * double(d.title.size())});
  const double height = y0 + rows * s + 14 + legend_lines * 18 + margin;
  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << N(width) << "\" height=\""
      << N(height) << "\" viewBox=\"0 0 " << N(width) << ' ' << N(height) << "\">\n";
  svg << "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
  if (!d.title.empty())
    svg << "<text x=\"" << N(margin) << "\" y=\"" << N(margin + 14)
        << "\" font-family=\"sans-serif\" font-size=\"15\">" << EscapeSvgText(d.title)
        << "</text>\n";
  svg << "<rect x=\"" << N(x0) << "\" y=\"" << N(y0) << "\" width=\"" << N(cols * s)
      << "\" height=\"" << N(rows * s) << "\" fill=\"#ffffff\" stroke=\"#9e9e9e\"/>\n";
  // Hypotheses faintly: the number of hypotheses blocking each cell.
  std::vector<int> level(d.truth.size(), 0);
  for (const Grid& h : d.hypotheses)
    for (std::size_t i = 0; i < level.size(); ++i) level[i] += h.Blocked(int(i));
  Runs(svg, level, rows, cols, x0, y0, s, "hypothesis-obstacle", kHypothesisColour,
       int(d.hypotheses.size()));
  for (std::size_t i = 0; i < level.size(); ++i) level[i] = d.truth.Blocked(int(i));
  Runs(svg, level, rows, cols, x0, y0, s, "truth-obstacle", kTruthColour, 0);
  if (!d.driven.empty()) {
    svg << "<polyline class=\"driven\" fill=\"none\" stroke=\"" << kDrivenColour
        << "\" stroke-width=\"" << N(std::max(1.5, s * 0.35))
        << "\" stroke-linejoin=\"round\" stroke-linecap=\"round\" points=\"";
    for (std::size_t k = 0; k < d.driven.size(); ++k)
      svg << (k ? " " : "") << N(x0 + (d.driven[k] % cols + 0.5) * s) << ','
          << N(y0 + (d.driven[k] / cols + 0.5) * s);
    svg << "\"/>\n";
  }
  Deaths(svg, d, x0, y0, s);
  const double rad = std::max(3.0, s * 0.6);
  svg << "<circle class=\"start\" cx=\"" << N(x0 + (d.start.col + 0.5) * s) << "\" cy=\""
      << N(y0 + (d.start.row + 0.5) * s) << "\" r=\"" << N(rad) << "\" fill=\"" << kStartColour
      << "\"/>\n";
  svg << "<circle class=\"goal\" cx=\"" << N(x0 + (d.goal.col + 0.5) * s) << "\" cy=\""
      << N(y0 + (d.goal.row + 0.5) * s) << "\" r=\"" << N(rad) << "\" fill=\"" << kGoalColour
      << "\"/>\n";
  Legend(svg, margin, y0 + rows * s + 14, !d.hypotheses.empty());
  svg << "</svg>\n";
  return svg.str();
}

}  // namespace rescueplan::client
