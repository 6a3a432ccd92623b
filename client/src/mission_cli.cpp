// Helpers of the mission subcommands (see mission_cli.h).
#include "rescueplan/client/mission_cli.h"

#include <cstdio>
#include <sstream>

#include "rescueplan/client/common.h"
#include "rescueplan/client/io/map_formats.h"
#include "rescueplan/client/render_svg.h"
#include "rescueplan/core/cell_text.h"

namespace rescueplan::client {
namespace {

namespace pb = rescueplan::v1;

std::string CellText(const pb::Cell& c) { return FormatCell(c.row(), c.col()); }

std::string Name(const MapSet* maps, int i) {
  if (maps && i >= 0 && i < maps->size()) return maps->hypothesis(i).name;
  return "h" + std::to_string(i + 1);
}

Result<Cell> CellOf(const pb::Cell& c, const Grid& g, const std::string& what) {
  if (!g.Inside(c.row(), c.col()))
    return Status::InvalidArgument("the mission's " + what + " " + CellText(c) +
                                   " is outside the " + std::to_string(g.rows()) + " x " +
                                   std::to_string(g.cols()) +
                                   " true map (simulated on another map?)");
  return Cell{c.row(), c.col()};
}

// Each ROW,COL argument of `flag` parsed and appended to `out`.
Status AddCellArgs(const std::vector<std::string>& args, const std::string& flag,
                   google::protobuf::RepeatedPtrField<pb::Cell>* out) {
  for (const std::string& t : args) {
    Result<Cell> c = ParseCellArg(t, flag);
    if (!c.ok()) return c.status();
    pb::Cell* cell = out->Add();
    cell->set_row(c->row);
    cell->set_col(c->col);
  }
  return Status::Ok();
}

}  // namespace

Result<pb::Strategy> ParseMissionStrategy(const std::string& text) {
  if (text == "freespace") return pb::STRATEGY_FREESPACE;
  if (text == "most-likely" || text == "most_likely") return pb::STRATEGY_MOST_LIKELY;
  if (text == "pessimistic") return pb::STRATEGY_PESSIMISTIC;
  if (text == "fused") return pb::STRATEGY_FUSED;
  if (text == "exact") return pb::STRATEGY_EXACT;
  if (text == "auto") return pb::STRATEGY_AUTO;
  return Status::InvalidArgument(
      "--strategy must be freespace, most-likely, pessimistic, fused, exact or auto, got '" + text +
      "'");
}

Result<pb::ReplanRule> ParseReplanRule(const std::string& text) {
  if (text == "on-change" || text == "on_change") return pb::REPLAN_RULE_ON_CHANGE;
  if (text == "every-step" || text == "every_step") return pb::REPLAN_RULE_EVERY_STEP;
  return Status::InvalidArgument("--replan must be on-change or every-step, got '" + text + "'");
}

Result<Grid> ReadGridFile(const std::string& path) {
  Result<MapFileFormat> format = InferMapFormat(path);
  if (!format.ok()) return format.status();
  Result<LoadedMap> map = ReadMapFile(path, *format);
  if (!map.ok()) return map.status();
  return std::move(map->grid);
}

pb::CellLayer ToCellLayer(const Grid& grid) {
  pb::CellLayer layer;
  std::string bytes(grid.size(), '\0');
  for (std::size_t i = 0; i < grid.size(); ++i) bytes[i] = grid.data()[i] ? 1 : 0;
  layer.set_cells(std::move(bytes));
  return layer;
}

Status AddObservedCells(const std::vector<std::string>& free_cells,
                        const std::vector<std::string>& blocked_cells, const std::string& patch_at,
                        const std::vector<std::string>& patch_rows, pb::ObserveRequest* request) {
  if (Status s = AddCellArgs(free_cells, "--free", request->mutable_free_cells()); !s.ok())
    return s;
  if (Status s = AddCellArgs(blocked_cells, "--blocked", request->mutable_blocked_cells()); !s.ok())
    return s;
  if (patch_rows.empty()) {
    if (!patch_at.empty())
      return Status::InvalidArgument("--patch-at needs --patch-row or --patch-file");
    return Status::Ok();
  }
  if (patch_at.empty())
    return Status::InvalidArgument("a patch needs --patch-at ROW,COL (its top-left cell)");
  Result<Cell> at = ParseCellArg(patch_at, "--patch-at");
  if (!at.ok()) return at.status();
  pb::ObservedPatch* p = request->add_patches();
  p->mutable_top_left()->set_row(at->row);
  p->mutable_top_left()->set_col(at->col);
  for (const std::string& row : patch_rows) p->add_rows(row);
  return Status::Ok();
}

std::string FormatSimulateText(const pb::SimulateMissionResponse& r, const MapSet* maps,
                               int sensor_radius, bool with_trace) {
  std::ostringstream out;
  out << "mission on session " << r.session_id() << ": strategy " << r.strategy_label()
      << ", sensor radius " << sensor_radius << ", start " << CellText(r.start()) << ", goal "
      << CellText(r.goal()) << "\n";
  out << "reached goal: " << (r.reached_goal() ? "yes" : "no") << " after " << r.steps() << " steps"
      << (r.step_bound_hit() ? " (stopped by the step bound)" : "") << "\n";
  out << "driven " << Fixed(r.driven_length(), 2) << " m, optimal " << Fixed(r.optimal_length(), 2)
      << " m, ratio " << Fixed(r.ratio(), 4) << "\n";
  out << "replans " << r.replans() << ", plans on the belief fallback " << r.belief_fallback_plans()
      << ", strategy fallbacks " << r.strategy_fallback_plans() << ", planning "
      << Fixed(r.planning_seconds(), 3) << " s\n";
  out << "hypotheses died: " << r.deaths_size() << " of " << r.final_weights_size() << "\n";
  for (const pb::HypothesisDeath& d : r.deaths())
    out << "  " << (d.name().empty() ? Name(maps, d.index()) : d.name()) << ": step " << d.step()
        << ", robot " << CellText(d.robot()) << ", wrong cell " << CellText(d.cell()) << "\n";
  out << "final weights:";
  for (int i = 0; i < r.final_weights_size(); ++i)
    out << " " << Name(maps, i) << " " << Fixed(r.final_weights(i), 4);
  out << "\n";
  if (with_trace)
    for (const pb::BeliefTracePoint& t : r.trace()) {
      out << "  trace step " << t.step() << ", known " << t.known_cells() << ":";
      for (double w : t.weights()) out << " " << Fixed(w, 4);
      out << "\n";
    }
  if (r.driven_path_size() > 0) {
    out << "driven path:";
    for (const pb::Cell& c : r.driven_path()) out << " " << c.row() << "," << c.col();
    out << "\n";
  }
  return out.str();
}

std::string FormatObserveText(const pb::ObserveResponse& r) {
  std::ostringstream out;
  const pb::BeliefInfo& b = r.belief();
  out << "session " << r.session_id() << ", robot " << CellText(r.robot()) << ": observed "
      << r.observed_cells() << " cells, " << r.changed_cells() << " changed\n";
  out << "belief generation " << b.generation() << ", eps " << Fixed(b.mismatch_factor(), 3)
      << ", known " << b.known_cells() << " cells (" << b.known_free_cells() << " free, "
      << b.known_blocked_cells() << " blocked), usable " << (b.usable() ? "yes" : "no") << "\n";
  out << "  index  name  prior  posterior  consistent  wrong  right\n";
  for (const pb::HypothesisBelief& h : b.hypotheses())
    out << "  " << h.index() << "  " << h.name() << "  " << Fixed(h.prior_weight(), 4) << "  "
        << Fixed(h.weight(), 6) << "  " << (h.consistent() ? "yes" : "no") << "  "
        << h.wrong_cells() << "  " << h.right_cells() << (h.negligible() ? "  negligible" : "")
        << "\n";
  if (r.has_plan()) {
    const pb::PlanResponse& p = r.plan();
    const pb::StrategyReport& s = p.primary();
    out << "plan: " << s.label() << " (planner " << p.belief().planner() << ")"
        << (p.belief().belief_fallback() ? ", belief fallback: " + p.belief().fallback_reason()
                                         : "")
        << (p.belief().strategy_fallback() ? ", strategy fallback" : "") << "\n";
    out << "  length " << Fixed(s.summary().planning_length(), 2) << " m, expected (L_w) "
        << Fixed(s.summary().weighted_length(), 2) << " m\n";
    if (s.planning_path_size() > 0) {
      out << "  path:";
      for (const pb::Cell& c : s.planning_path()) out << " " << c.row() << "," << c.col();
      out << "\n";
    }
  }
  return out.str();
}

Result<MissionDrawing> DrawingOfResponse(const pb::SimulateMissionResponse& r, const Grid& truth,
                                         const MapSet* maps) {
  MissionDrawing d;
  d.truth = truth;
  if (maps) {
    if (maps->rows() != truth.rows() || maps->cols() != truth.cols())
      return Status::InvalidArgument("the hypotheses are " + std::to_string(maps->rows()) + " x " +
                                     std::to_string(maps->cols()) + ", the true map " +
                                     std::to_string(truth.rows()) + " x " +
                                     std::to_string(truth.cols()));
    for (int i = 0; i < maps->size(); ++i) {
      d.hypotheses.push_back(maps->grid(i));
      d.names.push_back(maps->hypothesis(i).name);
    }
  }
  Result<Cell> s = CellOf(r.start(), truth, "start");
  if (!s.ok()) return s.status();
  Result<Cell> g = CellOf(r.goal(), truth, "goal");
  if (!g.ok()) return g.status();
  d.start = *s;
  d.goal = *g;
  for (const pb::Cell& c : r.driven_path()) {
    Result<Cell> x = CellOf(c, truth, "driven cell");
    if (!x.ok()) return x.status();
    d.driven.push_back(truth.Index(*x));
  }
  for (const pb::HypothesisDeath& x : r.deaths()) {
    HypothesisDeath death;
    death.hypothesis = x.index();
    death.step = x.step();
    Result<Cell> robot = CellOf(x.robot(), truth, "death position");
    if (!robot.ok()) return robot.status();
    Result<Cell> cell = CellOf(x.cell(), truth, "death cell");
    if (!cell.ok()) return cell.status();
    death.robot = *robot;
    death.cell = *cell;
    d.deaths.push_back(death);
  }
  d.title = r.strategy_label() + ": driven " + Fixed(r.driven_length(), 2) + " m, optimal " +
            Fixed(r.optimal_length(), 2) + " m, ratio " + Fixed(r.ratio(), 3) + ", " +
            std::to_string(r.deaths_size()) + " hypotheses died" +
            (r.reached_goal() ? "" : " (goal not reached)");
  return d;
}

Status WriteMissionFigure(const MissionDrawing& drawing, const std::string& path) {
  Result<std::string> svg = RenderMissionSvg(drawing);
  if (!svg.ok()) return svg.status();
  const bool png = path.size() >= 4 && (path.compare(path.size() - 4, 4, ".png") == 0 ||
                                        path.compare(path.size() - 4, 4, ".PNG") == 0);
  if (!png) return WriteWholeFile(path, *svg);
  const std::string tmp = path + ".tmp.svg";
  if (Status s = WriteWholeFile(tmp, *svg); !s.ok()) return s;
  const Status s = ConvertSvgToPng(tmp, path);
  std::remove(tmp.c_str());
  return s;
}

}  // namespace rescueplan::client
