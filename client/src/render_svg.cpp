// SVG figures of map sets and plans (see render_svg.h).
#include "rescueplan/client/render_svg.h"

#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <sstream>

#include "rescueplan/client/common.h"
#include "rescueplan/client/svg_text.h"

extern char** environ;

namespace rescueplan::client {
namespace {

namespace pb = rescueplan::v1;

// One colour per hypothesis, cycling: warm for obs paths, cool for opt paths, so an obs and an
// opt path never share a colour and neighbouring panels differ.
constexpr const char* kObsColours[] = {"#e65100", "#c62828", "#f9a825", "#6d4c41",
                                       "#ff8f00", "#bf360c", "#8d6e63", "#f06292"};
constexpr const char* kOptColours[] = {"#2e7d32", "#0277bd", "#00838f", "#558b2f",
                                       "#283593", "#00695c", "#1e88e5", "#43a047"};
constexpr const char* kPlanningColour = "#6a1b9a";
constexpr const char* kFixedColour = "#000000";
constexpr const char* kRandomColour = "#9e9e9e";
constexpr const char* kStartColour = "#e53935";
constexpr const char* kGoalColour = "#1e40ff";

std::string N(double v) { return Fixed(v, 2); }

// Polyline through the centres of `cells`, offset to the panel at (x0, y0).
void Polyline(std::ostringstream& svg, const google::protobuf::RepeatedPtrField<pb::Cell>& cells,
              double x0, double y0, double s, const char* colour, double width, bool dashed,
              const char* cls) {
  if (cells.empty()) return;
  svg << "<polyline class=\"" << cls << "\" fill=\"none\" stroke=\"" << colour
      << "\" stroke-width=\"" << N(width)
      << "\" stroke-linejoin=\"round\" stroke-linecap=\"round\"";
  if (dashed) svg << " stroke-dasharray=\"" << N(width * 2.5) << "," << N(width * 1.5) << "\"";
  svg << " points=\"";
  for (int k = 0; k < cells.size(); ++k) {
    if (k) svg << ' ';
    svg << N(x0 + (cells[k].col() + 0.5) * s) << ',' << N(y0 + (cells[k].row() + 0.5) * s);
  }
  svg << "\"/>\n";
}

// Legend entries: (label, kind, colour).
struct LegendEntry {
  std::string label;
  int kind;  // 0 box, 1 line, 2 dashed line, 3 dot
  std::string colour;
};

// Where everything goes, in pixels.
struct Layout {
  int n = 0, rows = 0, cols = 0;
  double s = 0;           // Pixels per cell.
  double pw = 0, ph = 0;  // Panel size.
  double margin = 16, title_h = 22, gap = 18;
  int per_row = 1, panel_rows = 1;
  double header_h = 0;
  double line_w = 1;       // Path width: scales with the cell and with the panel.
  double marker_r = 3;     // Start and goal radius.
  double marker_ring = 1;  // Their white outline.
  double width = 0, height = 0;
  double panels_top = 0, legend_top = 0;
  std::vector<std::pair<double, double>> legend_at;  // (x, y offset from legend_top)
};

// True when some hypothesis has a cell of `kind` (1 fixed obstacle, 2 random obstacle).
bool AnyCellOfKind(const MapSet& maps, int kind) {
  for (int i = 0; i < maps.size(); ++i) {
    const Grid& g = maps.hypothesis(i).grid;
    for (int idx = 0; idx < g.rows() * g.cols(); ++idx)
      if (g.Blocked(idx) && (maps.fixed().Blocked(idx) ? 1 : 2) == kind) return true;
  }
  return false;
}

// The legend lists exactly what the panels draw: obstacle kinds that occur, start and goal only
// with a plan, and each path only when some panel draws it.
std::vector<LegendEntry> Legend(const MapSet& maps, const pb::PlanResponse* plan) {
  std::vector<LegendEntry> legend;
  if (AnyCellOfKind(maps, 1)) legend.push_back({"fixed obstacle", 0, kFixedColour});
  if (AnyCellOfKind(maps, 2)) legend.push_back({"random obstacle", 0, kRandomColour});
  legend.push_back({"free", 0, "#ffffff"});
  if (plan == nullptr) return legend;
  legend.push_back({"start", 3, kStartColour});
  legend.push_back({"goal", 3, kGoalColour});
  if (plan->primary().planning_path_size() > 0)
    legend.push_back({"planning path " + plan->primary().label(), 2, kPlanningColour});
  for (int i = 0; i < maps.size(); ++i) {
    if (i < plan->primary().hypotheses_size() && plan->primary().hypotheses(i).obs_path_size() > 0)
      legend.push_back({"obs_path " + maps.hypothesis(i).name, 1, kObsColours[i % 8]});
    if (i < plan->hypotheses_size() && plan->hypotheses(i).opt_path_size() > 0)
      legend.push_back({"opt_path " + maps.hypothesis(i).name, 1, kOptColours[i % 8]});
  }
  return legend;
}

Layout MakeLayout(const MapSet& maps, const std::vector<LegendEntry>& legend,
                  const RenderOptions& o) {
  Layout l;
  l.n = maps.size();
  l.rows = maps.rows();
  l.cols = maps.cols();
  l.s = std::min(16.0, o.panel_pixels / std::max(l.rows, l.cols));
  l.pw = l.cols * l.s;
  l.ph = l.rows * l.s;
  l.per_row = std::max(1, std::min(o.columns, l.n));
  l.panel_rows = (l.n + l.per_row - 1) / l.per_row;
  l.header_h = o.title.empty() ? 0 : 28;
  // Lines and markers are at least a share of the panel's longest side, so they stay visible when
  // a cell is under 2 px (a 256 x 256 map in a 480 px panel), and grow with the cell otherwise.
  const double side = std::max(l.pw, l.ph);
  l.line_w = std::max(l.s * 0.35, side / 240);
  l.marker_r = std::max(l.s * 0.6, side / 70);
  l.marker_ring = std::max(1.0, l.marker_r / 4);
  // Legend entries flow left to right and wrap; widths estimated from the label length (about
  // 7.5 px per character at 13 px), so long labels never overlap.
  const double legend_item_h = 20;
  l.width = std::max(2 * l.margin + l.per_row * l.pw + (l.per_row - 1) * l.gap, 480.0);
  double x = l.margin, y = 0;
  for (const LegendEntry& e : legend) {
    const double w = 24 + 7.5 * double(e.label.size()) + 18;
    if (x > l.margin && x + w > l.width - l.margin) {
      x = l.margin;
      y += legend_item_h;
    }
    l.legend_at.push_back({x, y});
    x += w;
  }
  const double legend_h = l.legend_at.empty() ? 0 : l.legend_at.back().second + legend_item_h;
  l.panels_top = l.margin + l.header_h;
  l.legend_top =
      l.panels_top + l.panel_rows * (l.title_h + l.ph) + (l.panel_rows - 1) * l.gap + l.gap;
  l.height = l.legend_top + legend_h + l.margin;
  return l;
}

void WriteHeader(std::ostringstream& svg, const Layout& l, const std::string& title) {
  svg << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" << N(l.width)
      << "\" height=\"" << N(l.height) << "\" viewBox=\"0 0 " << N(l.width) << ' ' << N(l.height)
      << "\" font-family=\"DejaVu Sans, Arial, sans-serif\" font-size=\"13\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
  if (!title.empty())
    svg << "<text x=\"" << N(l.margin) << "\" y=\"" << N(l.margin + 16) << "\" font-size=\"16\">"
        << EscapeSvgText(title) << "</text>\n";
}

// 0 free, 1 fixed obstacle, 2 random obstacle present in `g`.
int CellKind(const MapSet& maps, const Grid& g, int idx) {
  return !g.Blocked(idx) ? 0 : (maps.fixed().Blocked(idx) ? 1 : 2);
}

// Obstacles as horizontal runs of one kind; crisp edges so neighbouring runs show no
// anti-aliased seams.
void WriteObstacles(std::ostringstream& svg, const MapSet& maps, const Grid& g, const Layout& l,
                    double x0, double y0) {
  svg << "<g shape-rendering=\"crispEdges\">\n";
  for (int r = 0; r < l.rows; ++r) {
    int c = 0;
    while (c < l.cols) {
      const int kind = CellKind(maps, g, g.Index(r, c));
      int e = c + 1;
      while (e < l.cols && CellKind(maps, g, g.Index(r, e)) == kind) ++e;
      if (kind != 0)
        svg << "<rect x=\"" << N(x0 + c * l.s) << "\" y=\"" << N(y0 + r * l.s) << "\" width=\""
            << N((e - c) * l.s) << "\" height=\"" << N(l.s) << "\" fill=\""
            << (kind == 1 ? kFixedColour : kRandomColour) << "\"/>\n";
      c = e;
    }
  }
  svg << "</g>\n";
}

// Hypothesis i's opt and obs paths, the planning path, start and goal.
void WritePlanOverlay(std::ostringstream& svg, const pb::PlanResponse& plan, int i, const Layout& l,
                      double x0, double y0) {
  if (i < plan.hypotheses_size())
    Polyline(svg, plan.hypotheses(i).opt_path(), x0, y0, l.s, kOptColours[i % 8], l.line_w, false,
             "opt-path");
  if (i < plan.primary().hypotheses_size())
    Polyline(svg, plan.primary().hypotheses(i).obs_path(), x0, y0, l.s, kObsColours[i % 8],
             l.line_w, false, "obs-path");
  Polyline(svg, plan.primary().planning_path(), x0, y0, l.s, kPlanningColour, l.line_w * 0.8, true,
           "planning-path");
  for (const auto& [cell, colour] :
       {std::pair{&plan.start(), kStartColour}, std::pair{&plan.goal(), kGoalColour}})
    svg << "<circle cx=\"" << N(x0 + (cell->col() + 0.5) * l.s) << "\" cy=\""
        << N(y0 + (cell->row() + 0.5) * l.s) << "\" r=\"" << N(l.marker_r) << "\" fill=\"" << colour
        << "\" stroke=\"#ffffff\" stroke-width=\"" << N(l.marker_ring) << "\"/>\n";
}

void WritePanel(std::ostringstream& svg, const MapSet& maps, const pb::PlanResponse* plan, int i,
                const Layout& l, const RenderOptions& o) {
  const double x0 = l.margin + (i % l.per_row) * (l.pw + l.gap);
  const double ty = l.panels_top + (i / l.per_row) * (l.title_h + l.ph + l.gap);
  const double y0 = ty + l.title_h;
  const Hypothesis& h = maps.hypothesis(i);
  svg << "<g class=\"panel\" id=\"panel-" << (i + 1) << "\">\n";
  std::string title = i < int(o.posterior.size())
                          ? h.name + "  (posterior w = " + Fixed(o.posterior[i], 3) + ", prior " +
                                Fixed(h.weight, 3) + ")"
                          : h.name + "  (w = " + Fixed(h.weight, 3) + ")";
  if (plan != nullptr && i < plan->primary().hypotheses_size() && plan->primary().has_path())
    title += "  obs " + Fixed(plan->primary().hypotheses(i).obs_length(), 2) + " m, opt " +
             Fixed(plan->primary().hypotheses(i).opt_length(), 2) + " m";
  svg << "<text x=\"" << N(x0) << "\" y=\"" << N(ty + 15) << "\">" << EscapeSvgText(title)
      << "</text>\n";
  svg << "<rect x=\"" << N(x0) << "\" y=\"" << N(y0) << "\" width=\"" << N(l.pw) << "\" height=\""
      << N(l.ph) << "\" fill=\"#ffffff\" stroke=\"#444444\" stroke-width=\"1\"/>\n";
  WriteObstacles(svg, maps, h.grid, l, x0, y0);
  if (plan != nullptr) WritePlanOverlay(svg, *plan, i, l, x0, y0);
  svg << "</g>\n";
}

void WriteLegend(std::ostringstream& svg, const std::vector<LegendEntry>& legend, const Layout& l) {
  svg << "<g class=\"legend\">\n";
  for (std::size_t k = 0; k < legend.size(); ++k) {
    const double x = l.legend_at[k].first;
    const double y = l.legend_top + l.legend_at[k].second;
    const LegendEntry& e = legend[k];
    switch (e.kind) {
      case 0:
        svg << "<rect x=\"" << N(x) << "\" y=\"" << N(y + 3)
            << "\" width=\"14\" height=\"14\" fill=\"" << e.colour
            << "\" stroke=\"#444444\" stroke-width=\"1\"/>\n";
        break;
      case 1:
      case 2:
        svg << "<line x1=\"" << N(x) << "\" y1=\"" << N(y + 10) << "\" x2=\"" << N(x + 18)
            << "\" y2=\"" << N(y + 10) << "\" stroke=\"" << e.colour << "\" stroke-width=\"3\""
            << (e.kind == 2 ? " stroke-dasharray=\"5,3\"" : "") << "/>\n";
        break;
      default:
        svg << "<circle cx=\"" << N(x + 7) << "\" cy=\"" << N(y + 10) << "\" r=\"6\" fill=\""
            << e.colour << "\"/>\n";
    }
    svg << "<text x=\"" << N(x + 24) << "\" y=\"" << N(y + 15) << "\">" << EscapeSvgText(e.label)
        << "</text>\n";
  }
  svg << "</g>\n";
}

}  // namespace

std::string RenderSvg(const MapSet& maps, const pb::PlanResponse* plan, const RenderOptions& o) {
  const std::vector<LegendEntry> legend = Legend(maps, plan);
  const Layout layout = MakeLayout(maps, legend, o);
  std::ostringstream svg;
  WriteHeader(svg, layout, o.title);
  for (int i = 0; i < maps.size(); ++i) WritePanel(svg, maps, plan, i, layout, o);
  WriteLegend(svg, legend, layout);
  svg << "</svg>\n";
  return svg.str();
}

Status ConvertSvgToPng(const std::string& svg_path, const std::string& png_path) {
  std::vector<std::string> args{"rsvg-convert", "-o", png_path, svg_path};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, "rsvg-convert", nullptr, nullptr, argv.data(), environ);
  if (rc != 0)
    return Status::FailedPrecondition("cannot run rsvg-convert to make the PNG (" +
                                      std::string(std::strerror(rc)) +
                                      "); install librsvg2-bin, or write an .svg");
  int wstatus = 0;
  if (waitpid(pid, &wstatus, 0) < 0)
    return Status::Internal("waiting for rsvg-convert failed: " +
                            std::string(std::strerror(errno)));
  if (!WIFEXITED(wstatus) || WEXITSTATUS(wstatus) != 0)
    return Status::Internal("rsvg-convert failed to convert " + svg_path + " to " + png_path);
  return Status::Ok();
}

}  // namespace rescueplan::client
