// SVG figures of map sets and plans (see render_svg.h).
#include "render_svg.h"

#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <sstream>

#include "common.h"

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

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string N(double v) { return Fixed(v, 2); }

// Polyline through the centres of `cells`, offset to the panel at (x0, y0).
void Polyline(std::ostringstream& svg, const google::protobuf::RepeatedPtrField<pb::Cell>& cells,
              double x0, double y0, double s, const char* colour, double width, bool dashed,
              const char* cls) {
  if (cells.empty()) return;
  svg << "<polyline class=\"" << cls << "\" fill=\"none\" stroke=\"" << colour
      << "\" stroke-width=\"" << N(width) << "\" stroke-linejoin=\"round\" stroke-linecap=\"round\"";
  if (dashed) svg << " stroke-dasharray=\"" << N(width * 2.5) << "," << N(width * 1.5) << "\"";
  svg << " points=\"";
  for (int k = 0; k < cells.size(); ++k) {
    if (k) svg << ' ';
    svg << N(x0 + (cells[k].col() + 0.5) * s) << ',' << N(y0 + (cells[k].row() + 0.5) * s);
  }
  svg << "\"/>\n";
}

}  // namespace

std::string RenderSvg(const MapSet& maps, const pb::PlanResponse* plan, const RenderOptions& o) {
  const int n = maps.size();
  const int rows = maps.rows(), cols = maps.cols();
  const double s = std::min(16.0, o.panel_pixels / std::max(rows, cols));  // pixels per cell
  const double pw = cols * s, ph = rows * s;
  const double margin = 16, title_h = 22, gap = 18;
  const int per_row = std::max(1, std::min(o.columns, n));
  const int panel_rows = (n + per_row - 1) / per_row;
  const double header_h = o.title.empty() ? 0 : 28;
  const double line_w = std::max(1.0, s * 0.35);

  // Legend entries: (label, kind, colour).
  struct Entry {
    std::string label;
    int kind;  // 0 box, 1 line, 2 dashed line, 3 dot
    std::string colour;
  };
  std::vector<Entry> legend{{"fixed obstacle", 0, kFixedColour},
                            {"random obstacle", 0, kRandomColour},
                            {"free", 0, "#ffffff"},
                            {"start", 3, kStartColour},
                            {"goal", 3, kGoalColour}};
  if (plan != nullptr) {
    legend.push_back({"planning path " + plan->primary().label(), 2, kPlanningColour});
    for (int i = 0; i < n; ++i) {
      legend.push_back({"obs_path " + maps.hypothesis(i).name, 1, kObsColours[i % 8]});
      legend.push_back({"opt_path " + maps.hypothesis(i).name, 1, kOptColours[i % 8]});
    }
  }
  // Legend entries flow left to right and wrap; widths estimated from the label length (about
  // 7.5 px per character at 13 px), so long labels never overlap.
  const double legend_item_h = 20;
  const double width = std::max(2 * margin + per_row * pw + (per_row - 1) * gap, 480.0);
  std::vector<std::pair<double, double>> legend_at;  // (x, y offset from legend_top)
  {
    double x = margin, y = 0;
    for (const Entry& e : legend) {
      const double w = 24 + 7.5 * double(e.label.size()) + 18;
      if (x > margin && x + w > width - margin) {
        x = margin;
        y += legend_item_h;
      }
      legend_at.push_back({x, y});
      x += w;
    }
  }
  const double legend_h = legend_at.empty() ? 0 : legend_at.back().second + legend_item_h;
  const double panels_top = margin + header_h;
  const double legend_top = panels_top + panel_rows * (title_h + ph) + (panel_rows - 1) * gap + gap;
  const double height = legend_top + legend_h + margin;

  std::ostringstream svg;
  svg << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" << N(width)
      << "\" height=\"" << N(height) << "\" viewBox=\"0 0 " << N(width) << ' ' << N(height)
      << "\" font-family=\"DejaVu Sans, Arial, sans-serif\" font-size=\"13\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
  if (!o.title.empty())
    svg << "<text x=\"" << N(margin) << "\" y=\"" << N(margin + 16) << "\" font-size=\"16\">"
        << Escape(o.title) << "</text>\n";

  for (int i = 0; i < n; ++i) {
    const double x0 = margin + (i % per_row) * (pw + gap);
    const double ty = panels_top + (i / per_row) * (title_h + ph + gap);
    const double y0 = ty + title_h;
    const Hypothesis& h = maps.hypothesis(i);
    svg << "<g class=\"panel\" id=\"panel-" << (i + 1) << "\">\n";
    std::string title = h.name + "  (w = " + Fixed(h.weight, 3) + ")";
    if (plan != nullptr && i < plan->primary().hypotheses_size() && plan->primary().has_path())
      title += "  obs " + Fixed(plan->primary().hypotheses(i).obs_length(), 2) + " m, opt " +
               Fixed(plan->primary().hypotheses(i).opt_length(), 2) + " m";
    svg << "<text x=\"" << N(x0) << "\" y=\"" << N(ty + 15) << "\">" << Escape(title)
        << "</text>\n";
    svg << "<rect x=\"" << N(x0) << "\" y=\"" << N(y0) << "\" width=\"" << N(pw) << "\" height=\""
        << N(ph) << "\" fill=\"#ffffff\" stroke=\"#444444\" stroke-width=\"1\"/>\n";
    // Obstacles as horizontal runs of one kind (1 fixed, 2 random present here); crisp edges so
    // neighbouring runs show no anti-aliased seams.
    const Grid& g = h.grid;
    svg << "<g shape-rendering=\"crispEdges\">\n";
    for (int r = 0; r < rows; ++r) {
      int c = 0;
      while (c < cols) {
        const int idx = g.Index(r, c);
        const int kind = !g.Blocked(idx) ? 0 : (maps.fixed().Blocked(idx) ? 1 : 2);
        int e = c + 1;
        while (e < cols) {
          const int j = g.Index(r, e);
          const int k2 = !g.Blocked(j) ? 0 : (maps.fixed().Blocked(j) ? 1 : 2);
          if (k2 != kind) break;
          ++e;
        }
        if (kind != 0)
          svg << "<rect x=\"" << N(x0 + c * s) << "\" y=\"" << N(y0 + r * s) << "\" width=\""
              << N((e - c) * s) << "\" height=\"" << N(s) << "\" fill=\""
              << (kind == 1 ? kFixedColour : kRandomColour) << "\"/>\n";
        c = e;
      }
    }
    svg << "</g>\n";
    if (plan != nullptr) {
      if (i < plan->hypotheses_size())
        Polyline(svg, plan->hypotheses(i).opt_path(), x0, y0, s, kOptColours[i % 8], line_w, false,
                 "opt-path");
      if (i < plan->primary().hypotheses_size())
        Polyline(svg, plan->primary().hypotheses(i).obs_path(), x0, y0, s, kObsColours[i % 8],
                 line_w, false, "obs-path");
      Polyline(svg, plan->primary().planning_path(), x0, y0, s, kPlanningColour, line_w * 0.8, true,
               "planning-path");
      const double rad = std::max(2.5, s * 0.6);
      for (const auto& [cell, colour] : {std::pair{&plan->start(), kStartColour},
                                         std::pair{&plan->goal(), kGoalColour}})
        svg << "<circle cx=\"" << N(x0 + (cell->col() + 0.5) * s) << "\" cy=\""
            << N(y0 + (cell->row() + 0.5) * s) << "\" r=\"" << N(rad) << "\" fill=\"" << colour
            << "\" stroke=\"#ffffff\" stroke-width=\"1\"/>\n";
    }
    svg << "</g>\n";
  }

  svg << "<g class=\"legend\">\n";
  for (std::size_t k = 0; k < legend.size(); ++k) {
    const double x = legend_at[k].first;
    const double y = legend_top + legend_at[k].second;
    const Entry& e = legend[k];
    switch (e.kind) {
      case 0:
        svg << "<rect x=\"" << N(x) << "\" y=\"" << N(y + 3) << "\" width=\"14\" height=\"14\" fill=\""
            << e.colour << "\" stroke=\"#444444\" stroke-width=\"1\"/>\n";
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
    svg << "<text x=\"" << N(x + 24) << "\" y=\"" << N(y + 15) << "\">" << Escape(e.label)
        << "</text>\n";
  }
  svg << "</g>\n</svg>\n";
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
    return Status::FailedPrecondition(
        "cannot run rsvg-convert to make the PNG (" + std::string(std::strerror(rc)) +
        "); install librsvg2-bin, or write an .svg");
  int wstatus = 0;
  if (waitpid(pid, &wstatus, 0) < 0)
    return Status::Internal("waiting for rsvg-convert failed: " + std::string(std::strerror(errno)));
  if (!WIFEXITED(wstatus) || WEXITSTATUS(wstatus) != 0)
    return Status::Internal("rsvg-convert failed to convert " + svg_path + " to " + png_path);
  return Status::Ok();
}

}  // namespace rescueplan::client
