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

// Sizes that scale with the drawn map: a line or marker is at least a fixed share of the map's
// longest side, so a 256 x 256 map at 2 px a cell still shows them, and grows with the cell.
struct Sizes {
  double line = 0, marker = 0, arm = 0, thin = 0;
};
Sizes SizesFor(double s, int rows, int cols) {
  const double side = s * std::max(rows, cols);
  Sizes z;
  z.line = std::max(s * 0.35, side / 250);
  z.marker = std::max(s * 0.6, side / 80);
  z.arm = std::max(s * 0.45, side / 110);
  z.thin = std::max(1.0, side / 400);
  return z;
}

// An axis-aligned box, pixels.
struct Box {
  double x0, y0, x1, y1;
  bool Overlaps(const Box& o) const { return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1; }
};
Box Around(double cx, double cy, double r) { return {cx - r, cy - r, cx + r, cy + r}; }

constexpr double kLabelFont = 11;
// 11 px sans-serif averages under 6.5 px per character.
double LabelWidth(const std::string& text) { return 6.5 * double(text.size()) + 2; }

// Where a label of `width` x kLabelFont goes near (ax, ay): the first of the candidate places
// around the anchor, at growing distances, that covers no marker and no earlier label, kept
// inside [0, max_x] x [0, max_y]; the first candidate when none is free.
Box PlaceLabel(double ax, double ay, double gap, double width, const std::vector<Box>& taken,
               double max_x, double max_y) {
  const double h = kLabelFont + 2;
  Box first{};
  bool have_first = false;
  for (int ring = 0; ring < 8; ++ring) {
    const double d = gap + ring * h;
    const Box candidates[] = {{ax + d, ay - h / 2, ax + d + width, ay + h / 2},      // right
                              {ax - d - width, ay - h / 2, ax - d, ay + h / 2},      // left
                              {ax - width / 2, ay - d - h, ax + width / 2, ay - d},  // above
                              {ax - width / 2, ay + d, ax + width / 2, ay + d + h},  // below
                              {ax + d, ay - d - h, ax + d + width, ay - d},          // above right
                              {ax + d, ay + d, ax + d + width, ay + d + h},          // below right
                              {ax - d - width, ay - d - h, ax - d, ay - d},          // above left
                              {ax - d - width, ay + d, ax - d, ay + d + h}};         // below left
    for (const Box& b : candidates) {
      if (b.x0 < 0 || b.y0 < 0 || b.x1 > max_x || b.y1 > max_y) continue;
      if (!have_first) {
        first = b;
        have_first = true;
      }
      bool free = true;
      for (const Box& t : taken)
        if (b.Overlaps(t)) {
          free = false;
          break;
        }
      if (free) return b;
    }
  }
  return have_first ? first : Box{ax + gap, ay - h / 2, ax + gap + width, ay + h / 2};
}

// Death marks (a cross at the robot, a ring on the cell it got wrong); their labels come later
// (DeathLabels), once every marker's place is known.
void Deaths(std::ostringstream& svg, const MissionDrawing& d, double x0, double y0, double s,
            const Sizes& z) {
  const double arm = z.arm;
  for (std::size_t k = 0; k < d.deaths.size(); ++k) {
    const HypothesisDeath& x = d.deaths[k];
    const double rx = x0 + (x.robot.col + 0.5) * s, ry = y0 + (x.robot.row + 0.5) * s;
    const double cx = x0 + (x.cell.col + 0.5) * s, cy = y0 + (x.cell.row + 0.5) * s;
    svg << "<g class=\"death\" data-hypothesis=\"" << x.hypothesis << "\">";
    svg << "<line x1=\"" << N(rx) << "\" y1=\"" << N(ry) << "\" x2=\"" << N(cx) << "\" y2=\""
        << N(cy) << "\" stroke=\"" << kDeathColour << "\" stroke-width=\"" << N(z.thin)
        << "\" stroke-dasharray=\"" << N(2 * z.thin) << ',' << N(2 * z.thin) << "\"/>";
    svg << "<path d=\"M" << N(rx - arm) << ',' << N(ry - arm) << " L" << N(rx + arm) << ','
        << N(ry + arm) << " M" << N(rx - arm) << ',' << N(ry + arm) << " L" << N(rx + arm) << ','
        << N(ry - arm) << "\" stroke=\"" << kDeathColour << "\" stroke-width=\"" << N(2 * z.thin)
        << "\"/>";
    svg << "<circle cx=\"" << N(cx) << "\" cy=\"" << N(cy) << "\" r=\""
        << N(std::max(s * 0.55, z.marker * 0.8)) << "\" fill=\"none\" stroke=\"" << kDeathColour
        << "\" stroke-width=\"" << N(1.5 * z.thin) << "\"/></g>\n";
  }
}

// Each death's label "name @step" beside its cross, placed so that it covers neither the start,
// the goal, a cross or ring, nor another label; drawn last, with a white halo.
void DeathLabels(std::ostringstream& svg, const MissionDrawing& d, double x0, double y0, double s,
                 const Sizes& z, double max_x, double max_y) {
  std::vector<Box> taken;
  auto centre = [&](Cell c) { return std::pair{x0 + (c.col + 0.5) * s, y0 + (c.row + 0.5) * s}; };
  for (Cell c : {d.start, d.goal}) {
    const auto [cx, cy] = centre(c);
    taken.push_back(Around(cx, cy, z.marker + 1));
  }
  for (const HypothesisDeath& x : d.deaths) {
    const auto [rx, ry] = centre(x.robot);
    taken.push_back(Around(rx, ry, z.arm + 1));
    const auto [cx, cy] = centre(x.cell);
    taken.push_back(Around(cx, cy, std::max(s * 0.55, z.marker * 0.8) + 1));
  }
  for (const HypothesisDeath& x : d.deaths) {
    const std::string text = HypothesisLabel(d, x.hypothesis) + " @" + std::to_string(x.step);
    const auto [rx, ry] = centre(x.robot);
    const Box b = PlaceLabel(rx, ry, z.arm + 2, LabelWidth(text), taken, max_x, max_y);
    taken.push_back(b);
    svg << "<text class=\"death-label\" x=\"" << N(b.x0 + 1) << "\" y=\"" << N(b.y1 - 3)
        << "\" font-family=\"sans-serif\" font-size=\"" << N(kLabelFont) << "\" fill=\""
        << kDeathColour << "\" stroke=\"#ffffff\" stroke-width=\"3\" paint-order=\"stroke\">"
        << EscapeSvgText(text) << "</text>\n";
  }
}

// The legend lists only what the figure draws.
void Legend(std::ostringstream& svg, double x, double y, const MissionDrawing& d) {
  const bool hypotheses = !d.hypotheses.empty();
  struct Entry {
    const char* label;
    const char* colour;
    int kind;  // 0 box, 1 line, 2 dot, 3 cross
  };
  std::vector<Entry> entries = {{"true obstacle", kTruthColour, 0}};
  if (hypotheses) entries.push_back({"hypotheses' obstacles (darker: more)", kHypothesisColour, 0});
  if (!d.driven.empty()) entries.push_back({"driven path", kDrivenColour, 1});
  entries.push_back({"start", kStartColour, 2});
  entries.push_back({"goal", kGoalColour, 2});
  if (!d.deaths.empty())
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
  const Sizes z = SizesFor(s, rows, cols);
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
        << "\" stroke-width=\"" << N(z.line)
        << "\" stroke-linejoin=\"round\" stroke-linecap=\"round\" points=\"";
    for (std::size_t k = 0; k < d.driven.size(); ++k)
      svg << (k ? " " : "") << N(x0 + (d.driven[k] % cols + 0.5) * s) << ','
          << N(y0 + (d.driven[k] / cols + 0.5) * s);
    svg << "\"/>\n";
  }
  Deaths(svg, d, x0, y0, s, z);
  const double rad = z.marker;
  svg << "<circle class=\"start\" cx=\"" << N(x0 + (d.start.col + 0.5) * s) << "\" cy=\""
      << N(y0 + (d.start.row + 0.5) * s) << "\" r=\"" << N(rad) << "\" fill=\"" << kStartColour
      << "\"/>\n";
  svg << "<circle class=\"goal\" cx=\"" << N(x0 + (d.goal.col + 0.5) * s) << "\" cy=\""
      << N(y0 + (d.goal.row + 0.5) * s) << "\" r=\"" << N(rad) << "\" fill=\"" << kGoalColour
      << "\"/>\n";
  DeathLabels(svg, d, x0, y0, s, z, width, y0 + rows * s + 12);
  Legend(svg, margin, y0 + rows * s + 14, d);
  svg << "</svg>\n";
  return svg.str();
}

}  // namespace rescueplan::client
