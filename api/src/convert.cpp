// Conversions between rescueplan.v1 messages and core types (see convert.h).
#include "rescueplan/api/convert.h"

#include <algorithm>
#include <cmath>
#include <string_view>

#include "rescueplan/api/safe_text.h"
#include "rescueplan/core/belief.h"
#include "rescueplan/core/cell_text.h"

namespace rescueplan::api {
namespace {

// ResolveStartGoal for any request with start / start_world and goal / goal_world fields.
template <typename Request>
Status ResolveRequestEnds(const Request& r, const MapSet& maps, Cell* start, Cell* goal) {
  Result<Cell> s = ResolveLocation(r.has_start(), r.start(), r.has_start_world(), r.start_world(),
                                   maps, "start");
  if (!s.ok()) return s.status();
  Result<Cell> g =
      ResolveLocation(r.has_goal(), r.goal(), r.has_goal_world(), r.goal_world(), maps, "goal");
  if (!g.ok()) return g.status();
  *start = *s;
  *goal = *g;
  return Status::Ok();
}

void FillPriorBelief(const MapSet& maps, pb::BeliefInfo* out) {
  double largest = 0;
  for (int i = 0; i < maps.size(); ++i) largest = std::max(largest, maps.weight(i));
  for (int i = 0; i < maps.size(); ++i) {
    pb::HypothesisBelief* h = out->add_hypotheses();
    h->set_index(i);
    h->set_name(maps.hypothesis(i).name);
    h->set_prior_weight(maps.weight(i));
    h->set_weight(maps.weight(i));
    h->set_consistent(true);
    h->set_negligible(maps.weight(i) <= kNegligibleRelativeWeight * largest);
  }
  out->set_usable(true);
}

void FillKnownRows(const Belief& belief, int rows, int cols, pb::BeliefInfo* out) {
  const std::vector<std::int8_t>& overlay = belief.overlay();
  for (int r = 0; r < rows; ++r) {
    std::string row(std::size_t(cols), '?');
    for (int c = 0; c < cols; ++c) {
      const std::int8_t v = overlay[std::size_t(r) * std::size_t(cols) + std::size_t(c)];
      if (v == 0) row[std::size_t(c)] = '.';
      else if (v == 1) row[std::size_t(c)] = '#';
    }
    out->add_known_rows(std::move(row));
  }
}

}  // namespace

void FillTurns(const TurnStats& t, pb::TurnStats* out) {
  out->set_turns(t.turns);
  out->set_sharp_turns(t.sharp_turns);
  out->set_angle_std_deg(t.angle_std);
  out->set_consecutive_turns(t.consecutive_turns);
}

void FillPath(const Path& path, int cols, google::protobuf::RepeatedPtrField<pb::Cell>* out) {
  out->Reserve(int(path.size()));
  for (int index : path) {
    pb::Cell* c = out->Add();
    c->set_row(index / cols);
    c->set_col(index % cols);
  }
}

Result<Cell> ResolveLocation(bool has_cell, const pb::Cell& cell, bool has_world,
                             const pb::WorldPoint& world, const MapSet& maps,
                             const std::string& field) {
  if (has_cell) {
    if (cell.row() < 0 || cell.col() < 0 || cell.row() >= maps.rows() || cell.col() >= maps.cols())
      return Status::InvalidArgument(field + " " + FormatCell(cell.row(), cell.col()) +
                                     " is outside the grid (" + std::to_string(maps.rows()) +
                                     " rows x " + std::to_string(maps.cols()) + " cols)");
    return Cell{cell.row(), cell.col()};
  }
  if (has_world) {
    if (!std::isfinite(world.x()) || !std::isfinite(world.y()) ||
        std::fabs(world.x()) > kMaxAbsWorld || std::fabs(world.y()) > kMaxAbsWorld)
      return Status::InvalidArgument(field +
                                     "_world x and y must be finite with |x|, |y| <= "
                                     "1e+12 m, got (" +
                                     FormatNumber(world.x()) + ", " + FormatNumber(world.y()) +
                                     ")");
    Cell c;
    if (!maps.CellAt(world.x(), world.y(), &c)) {
      const double w = maps.cols() * maps.resolution(), h = maps.rows() * maps.resolution();
      return Status::InvalidArgument(
          field + "_world (" + FormatNumber(world.x()) + ", " + FormatNumber(world.y()) +
          ") m is outside the grid, which covers x in [" + FormatNumber(maps.origin_x()) + ", " +
          FormatNumber(maps.origin_x() + w) + ") and y in [" + FormatNumber(maps.origin_y()) +
          ", " + FormatNumber(maps.origin_y() + h) + ")");
    }
    return c;
  }
  return Status::InvalidArgument(field + " is required (give " + field + " as a cell or " + field +
                                 "_world as a point in metres)");
}

Status ResolveStartGoal(const pb::PlanRequest& request, const MapSet& maps, Cell* start,
                        Cell* goal) {
  return ResolveRequestEnds(request, maps, start, goal);
}

Status ResolveStartGoal(const pb::SimulateMissionRequest& request, const MapSet& maps, Cell* start,
                        Cell* goal) {
  return ResolveRequestEnds(request, maps, start, goal);
}

Status CheckName(const std::string& name, const std::string& field) {
  if (name.size() > kMaxNameBytes)
    return Status::InvalidArgument(field + " is " + std::to_string(name.size()) +
                                   " bytes, at most " + std::to_string(kMaxNameBytes) +
                                   " are allowed: " + Quoted(name));
  for (char c : name)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      return Status::InvalidArgument(field + " must not hold control characters: " + Quoted(name));
  return Status::Ok();
}

Status CheckMismatchFactor(double eps, const std::string& field) {
  if (std::isfinite(eps) && eps >= 0 && eps < 1) return Status::Ok();
  return Status::InvalidArgument(field + " must be finite and in [0, 1), got " + FormatNumber(eps));
}

Status ToSessionGeometry(const pb::CreateSessionRequest& r, const Limits& limits,
                         SessionGeometry* g, std::int64_t* ttl_s) {
  if (r.rows() < 1)
    return Status::InvalidArgument("rows must be >= 1, got " + std::to_string(r.rows()));
  if (r.cols() < 1)
    return Status::InvalidArgument("cols must be >= 1, got " + std::to_string(r.cols()));
  const std::int64_t cells = std::int64_t(r.rows()) * r.cols();
  if (cells > limits.max_cells)
    return Status::ResourceExhausted("grid of " + std::to_string(r.rows()) + " x " +
                                     std::to_string(r.cols()) + " = " + std::to_string(cells) +
                                     " cells is above the server's limit of " +
                                     std::to_string(limits.max_cells) + " cells (--max-cells)");
  const double res = r.resolution() == 0 ? 1.0 : r.resolution();
  if (!std::isfinite(res) || res < kMinResolution || res > kMaxResolution)
    return Status::InvalidArgument(
        "resolution must be finite and in [1e-06, 1e+06] metres per "
        "cell (0 means 1.0), got " +
        FormatNumber(r.resolution()));
  if (!std::isfinite(r.origin_x()) || std::fabs(r.origin_x()) > kMaxAbsOrigin)
    return Status::InvalidArgument("origin_x must be finite with |origin_x| <= 1e+09 m, got " +
                                   FormatNumber(r.origin_x()));
  if (!std::isfinite(r.origin_y()) || std::fabs(r.origin_y()) > kMaxAbsOrigin)
    return Status::InvalidArgument("origin_y must be finite with |origin_y| <= 1e+09 m, got " +
                                   FormatNumber(r.origin_y()));
  if (r.label().size() > kMaxLabelBytes)
    return Status::InvalidArgument("label is " + std::to_string(r.label().size()) +
                                   " bytes, at most 256 are allowed");
  const std::int64_t ttl = r.ttl_seconds() == 0 ? limits.default_ttl_s : r.ttl_seconds();
  if (ttl > limits.max_ttl_s)
    return Status::InvalidArgument("ttl_seconds " + std::to_string(ttl) +
                                   " is above the server's maximum of " +
                                   std::to_string(limits.max_ttl_s) + " (--max-session-ttl-s)");
  *g = SessionGeometry{r.rows(), r.cols(), res, r.origin_x(), r.origin_y()};
  *ttl_s = ttl;
  return Status::Ok();
}

Result<Grid> ToGrid(const pb::CellLayer& layer, const SessionGeometry& g,
                    const std::string& field) {
  Grid grid(g.rows, g.cols);
  const int used =
      (layer.rows_size() > 0) + (!layer.cells().empty()) + (layer.blocked_cells_size() > 0);
  if (used > 1)
    return Status::InvalidArgument(field + ": give rows, cells or blocked_cells, not several");
  if (layer.rows_size() > 0) {
    if (layer.rows_size() != g.rows)
      return Status::InvalidArgument(field + ": " + std::to_string(layer.rows_size()) +
                                     " rows given, the session has " + std::to_string(g.rows));
    for (int r = 0; r < g.rows; ++r) {
      const std::string& row = layer.rows(r);
      if (int(row.size()) != g.cols)
        return Status::InvalidArgument(field + " row " + std::to_string(r) + ": " +
                                       std::to_string(row.size()) + " characters, expected " +
                                       std::to_string(g.cols) + " (cols)");
      for (int c = 0; c < g.cols; ++c) {
        const int v = CellCharValue(row[c]);
        if (v < 0)
          return Status::InvalidArgument(field + " row " + std::to_string(r) + " col " +
                                         std::to_string(c) + ": unknown character " +
                                         Quoted(std::string_view(&row[c], 1)) + " (use " +
                                         AcceptedCellChars() + ")");
        grid.SetBlocked(r, c, v == 1);
      }
    }
  } else if (!layer.cells().empty()) {
    if (layer.cells().size() != grid.size())
      return Status::InvalidArgument(
          field + ".cells: " + std::to_string(layer.cells().size()) +
          " bytes, expected rows * cols = " + std::to_string(grid.size()));
    for (std::size_t i = 0; i < grid.size(); ++i) grid.SetBlocked(int(i), layer.cells()[i] != 0);
  } else {
    for (int k = 0; k < layer.blocked_cells_size(); ++k) {
      const pb::Cell& c = layer.blocked_cells(k);
      if (!grid.Inside(c.row(), c.col()))
        return Status::InvalidArgument(field + ".blocked_cells[" + std::to_string(k) + "] " +
                                       FormatCell(c.row(), c.col()) + " is outside the grid");
      grid.SetBlocked(c.row(), c.col(), true);
    }
  }
  return grid;
}

Result<PlanOptions> ToPlanOptions(const pb::PlanOptions& o, const Limits& limits) {
  PlanOptions out;
  out.gamma = o.gamma() == 0 ? 1.0 : o.gamma();
  if (!std::isfinite(out.gamma) || out.gamma < 1 || out.gamma > kMaxGamma)
    return Status::InvalidArgument(
        "options.gamma must be finite and in [1, 1000] (0 means 1.0), "
        "got " +
        FormatNumber(o.gamma()));
  switch (o.connectivity()) {
    case pb::CONNECTIVITY_UNSPECIFIED:
    case pb::CONNECTIVITY_EIGHT: out.search.connectivity = Connectivity::kEight; break;
    case pb::CONNECTIVITY_FOUR: out.search.connectivity = Connectivity::kFour; break;
    default:
      return Status::InvalidArgument("options.connectivity: unknown value " +
                                     std::to_string(int(o.connectivity())));
  }
  out.search.allow_corner_cutting = o.allow_corner_cutting();
  switch (o.heuristic()) {
    case pb::HEURISTIC_UNSPECIFIED:
    case pb::HEURISTIC_MOVE_MODEL: out.search.heuristic = Heuristic::kMoveModel; break;
    case pb::HEURISTIC_EUCLIDEAN: out.search.heuristic = Heuristic::kEuclidean; break;
    default:
      return Status::InvalidArgument("options.heuristic: unknown value " +
                                     std::to_string(int(o.heuristic())));
  }
  switch (o.repair()) {
    case pb::REPAIR_RULE_UNSPECIFIED:
    case pb::REPAIR_RULE_LOCAL: out.repair = RepairRule::kLocal; break;
    case pb::REPAIR_RULE_REPLAN: out.repair = RepairRule::kReplan; break;
    default:
      return Status::InvalidArgument("options.repair: unknown value " +
                                     std::to_string(int(o.repair())));
  }
  if (o.exact_state_budget() != 0) out.exact_state_budget = o.exact_state_budget();
  if (out.exact_state_budget > limits.max_exact_states)
    return Status::InvalidArgument(
        "options.exact_state_budget " + std::to_string(out.exact_state_budget) +
        " is above the server's maximum of " + std::to_string(limits.max_exact_states) +
        " (--max-exact-states)");
  if (Status s = ValidateOptions(out); !s.ok()) return s;
  return out;
}

Status ToTimeBudget(std::uint32_t time_limit_ms, const Limits& limits, std::int64_t* budget_ms) {
  const std::int64_t ms = time_limit_ms == 0 ? limits.default_plan_ms : time_limit_ms;
  if (ms > limits.max_plan_ms)
    return Status::InvalidArgument("time_limit_ms " + std::to_string(ms) +
                                   " is above the server's maximum of " +
                                   std::to_string(limits.max_plan_ms) + " ms (--max-plan-ms)");
  *budget_ms = ms;
  return Status::Ok();
}

Result<PlanRequest> ToPlanRequest(const pb::PlanRequest& r, const MapSet& maps,
                                  const Limits& limits) {
  PlanRequest out;
  if (Status s = ResolveStartGoal(r, maps, &out.start, &out.goal); !s.ok()) return s;
  Result<PlanOptions> options = ToPlanOptions(r.options(), limits);
  if (!options.ok()) return options.status();
  out.options = *options;
  switch (r.strategy()) {
    case pb::STRATEGY_UNSPECIFIED:
    case pb::STRATEGY_FUSED: out.strategy.kind = StrategyKind::kFused; break;
    case pb::STRATEGY_AUTO: out.strategy.kind = StrategyKind::kAuto; break;
    case pb::STRATEGY_MAP_K: out.strategy.kind = StrategyKind::kMapK; break;
    case pb::STRATEGY_OPTIMISTIC: out.strategy.kind = StrategyKind::kOptimistic; break;
    case pb::STRATEGY_PESSIMISTIC: out.strategy.kind = StrategyKind::kPessimistic; break;
    case pb::STRATEGY_EXACT: out.strategy.kind = StrategyKind::kExact; break;
    case pb::STRATEGY_EVALUATED:
      return Status::InvalidArgument(
          "strategy STRATEGY_EVALUATED only labels EvaluatePath "
          "responses; ask for a search strategy");
    // On the prior (no belief, or use_prior) the mission strategies are algorithms.md §7's own.
    case pb::STRATEGY_FREESPACE: out.strategy.kind = StrategyKind::kOptimistic; break;
    case pb::STRATEGY_MOST_LIKELY: out.strategy.kind = StrategyKind::kMapK; break;
    default:
      return Status::InvalidArgument("strategy: unknown value " +
                                     std::to_string(int(r.strategy())));
  }
  if (r.strategy() == pb::STRATEGY_MOST_LIKELY) {
    if (r.map_index() != 0)
      return Status::InvalidArgument("map_index is only meaningful with STRATEGY_MAP_K");
    for (int i = 1; i < maps.size(); ++i)  // The heaviest hypothesis, ties to the lower index.
      if (maps.weight(i) > maps.weight(out.strategy.map_index)) out.strategy.map_index = i;
  } else if (out.strategy.kind == StrategyKind::kMapK) {
    if (r.map_index() < 0 || r.map_index() >= maps.size())
      return Status::InvalidArgument("map_index " + std::to_string(r.map_index()) +
                                     " is out of range: the session has " +
                                     std::to_string(maps.size()) + " hypotheses (0-based index)");
    out.strategy.map_index = r.map_index();
  } else if (r.map_index() != 0) {
    return Status::InvalidArgument("map_index is only meaningful with STRATEGY_MAP_K");
  }
  // One gamma in the API: the fused primary and the "requested gamma" of auto are the same.
  out.strategy.gamma = out.options.gamma;
  out.include_baselines = r.include_baselines();
  return out;
}

Result<Path> ToPath(const google::protobuf::RepeatedPtrField<pb::Cell>& cells, const MapSet& maps,
                    const std::string& field) {
  if (std::size_t(cells.size()) > maps.cells())
    return Status::InvalidArgument(field + " has " + std::to_string(cells.size()) +
                                   " cells, more than the grid's " + std::to_string(maps.cells()) +
                                   " (rows * cols is the most a path may list)");
  Path path;
  path.reserve(cells.size());
  for (int k = 0; k < cells.size(); ++k) {
    const pb::Cell& c = cells[k];
    if (c.row() < 0 || c.col() < 0 || c.row() >= maps.rows() || c.col() >= maps.cols())
      return Status::InvalidArgument(field + "[" + std::to_string(k) + "] " +
                                     FormatCell(c.row(), c.col()) + " is outside the grid (" +
                                     std::to_string(maps.rows()) + " x " +
                                     std::to_string(maps.cols()) + ")");
    path.push_back(c.row() * maps.cols() + c.col());
  }
  if (path.size() < 2)
    return Status::InvalidArgument(field + " needs at least 2 cells (start and goal), got " +
                                   std::to_string(path.size()));
  return path;
}

Result<HypothesisPrior> ToPrior(const pb::GenerateHypothesesRequest& r, const SessionGeometry& g) {
  HypothesisPrior prior;
  CopyGeometry(g, &prior);
  Result<Grid> fixed = ToGrid(r.fixed(), g, "fixed");
  if (!fixed.ok()) return fixed.status();
  prior.fixed = std::move(fixed).value();
  for (int k = 0; k < r.obstacles_size(); ++k) {
    const pb::UncertainObstacle& o = r.obstacles(k);
    const std::string where = "obstacles[" + std::to_string(k) + "]" +
                              (o.name().empty() ? "" : " (" + Quoted(o.name()) + ")");
    if (Status s = CheckName(o.name(), where + ".name"); !s.ok()) return s;
    if (!std::isfinite(o.probability()) || o.probability() < 0 || o.probability() > 1)
      return Status::InvalidArgument(where + ".probability must be in [0, 1], got " +
                                     FormatNumber(o.probability()));
    UncertainObstacle u;
    u.name = o.name();
    u.probability = o.probability();
    for (int j = 0; j < o.rectangles_size(); ++j) {
      const pb::CellRectangle& rect = o.rectangles(j);
      if (rect.height() < 1 || rect.width() < 1 || rect.row() < 0 || rect.col() < 0 ||
          std::int64_t(rect.row()) + rect.height() > g.rows ||
          std::int64_t(rect.col()) + rect.width() > g.cols)
        return Status::InvalidArgument(
            where + ".rectangles[" + std::to_string(j) + "] (row " + std::to_string(rect.row()) +
            ", col " + std::to_string(rect.col()) + ", height " + std::to_string(rect.height()) +
            ", width " + std::to_string(rect.width()) + ") is empty or not inside the " +
            std::to_string(g.rows) + " x " + std::to_string(g.cols) + " grid");
      std::vector<int> cells =
          RectangleCells(g.rows, g.cols, rect.row(), rect.col(), rect.height(), rect.width());
      u.cells.insert(u.cells.end(), cells.begin(), cells.end());
    }
    for (int j = 0; j < o.cells_size(); ++j) {
      const pb::Cell& c = o.cells(j);
      if (c.row() < 0 || c.col() < 0 || c.row() >= g.rows || c.col() >= g.cols)
        return Status::InvalidArgument(where + ".cells[" + std::to_string(j) + "] " +
                                       FormatCell(c.row(), c.col()) + " is outside the grid");
      u.cells.push_back(c.row() * g.cols + c.col());
    }
    if (u.cells.empty())
      return Status::InvalidArgument(where + " covers no cell (give rectangles or cells)");
    prior.obstacles.push_back(std::move(u));
  }
  return prior;
}

Result<GeneratorOptions> ToGeneratorOptions(const pb::GenerateHypothesesRequest& r,
                                            const Limits& limits) {
  GeneratorOptions o;
  if (r.samples() != 0) o.samples = r.samples();
  if (r.clusters() != 0) o.clusters = r.clusters();
  if (r.max_iterations() != 0) o.max_iterations = r.max_iterations();
  o.seed = r.seed();
  if (o.samples < 1 || o.samples > kMaxGeneratorSamples)
    return Status::InvalidArgument("samples must be in 1.." + std::to_string(kMaxGeneratorSamples) +
                                   " (0 means 200), got " + std::to_string(o.samples));
  if (o.clusters < 1 || o.clusters > kMaxHypotheses)
    return Status::InvalidArgument("clusters must be in 1..64 (0 means 3), got " +
                                   std::to_string(o.clusters));
  if (o.max_iterations < 1 || o.max_iterations > kMaxGeneratorIterations)
    return Status::InvalidArgument("max_iterations must be in 1.." +
                                   std::to_string(kMaxGeneratorIterations) + " (0 means 50), got " +
                                   std::to_string(o.max_iterations));
  if (o.clusters > limits.max_hypotheses)
    return Status::ResourceExhausted(
        "clusters " + std::to_string(o.clusters) + " is above the server's limit of " +
        std::to_string(limits.max_hypotheses) + " hypotheses per session (--max-hypotheses)");
  return o;
}

pb::Cell ToProtoCell(Cell c) {
  pb::Cell out;
  out.set_row(c.row);
  out.set_col(c.col);
  return out;
}

pb::Strategy ToProtoStrategy(StrategyKind kind) {
  switch (kind) {
    case StrategyKind::kFused: return pb::STRATEGY_FUSED;
    case StrategyKind::kMapK: return pb::STRATEGY_MAP_K;
    case StrategyKind::kOptimistic: return pb::STRATEGY_OPTIMISTIC;
    case StrategyKind::kPessimistic: return pb::STRATEGY_PESSIMISTIC;
    case StrategyKind::kExact: return pb::STRATEGY_EXACT;
    case StrategyKind::kAuto: return pb::STRATEGY_AUTO;
  }
  return pb::STRATEGY_UNSPECIFIED;
}

void FillSessionInfo(const SessionSnapshot& s, bool include_rows, pb::SessionInfo* out) {
  out->set_session_id(s.id);
  out->set_label(s.label);
  out->set_rows(s.geometry.rows);
  out->set_cols(s.geometry.cols);
  out->set_resolution(s.geometry.resolution);
  out->set_origin_x(s.geometry.origin_x);
  out->set_origin_y(s.geometry.origin_y);
  out->set_generation(s.generation);
  out->set_ttl_seconds(std::uint32_t(s.ttl_s));
  out->set_created_unix_ms(s.created_unix_ms);
  out->set_expires_unix_ms(s.expires_unix_ms);
  out->set_mismatch_factor(s.mismatch_factor);
  FillBeliefInfo(s, false, out->mutable_belief());
  if (!s.maps) return;
  const MapSet& maps = *s.maps;
  out->set_memory_bytes(std::int64_t(maps.MemoryBytes()));
  const CellCounts* counts = s.counts.get();
  out->set_fixed_cells(counts ? counts->fixed_cells : 0);
  out->set_random_cells(counts ? counts->random_cells : 0);
  for (int i = 0; i < maps.size(); ++i) {
    const Hypothesis& h = maps.hypothesis(i);
    pb::HypothesisSummary* hs = out->add_hypotheses();
    hs->set_index(i);
    hs->set_name(h.name);
    hs->set_weight(h.weight);
    if (counts && std::size_t(i) < counts->blocked_cells.size())
      hs->set_blocked_cells(counts->blocked_cells[std::size_t(i)]);
    if (include_rows) {
      for (int r = 0; r < h.grid.rows(); ++r) {
        std::string row(std::size_t(h.grid.cols()), '.');
        for (int c = 0; c < h.grid.cols(); ++c)
          if (h.grid.Blocked(r, c)) row[std::size_t(c)] = '#';
        hs->add_rows(std::move(row));
      }
    }
  }
}

void FillBeliefInfo(const SessionSnapshot& session, bool include_known_rows, pb::BeliefInfo* out) {
  out->set_generation(session.belief_generation);
  out->set_mismatch_factor(session.mismatch_factor);
  if (!session.maps) {
    out->set_usable(true);
    return;
  }
  const BeliefState* state = session.belief.get();
  if (state == nullptr) {
    FillPriorBelief(*session.maps, out);
    return;
  }
  const Belief& belief = state->belief;
  const BeliefSnapshot snap = belief.Snapshot();
  out->set_active(true);
  out->set_known_cells(snap.known_cells);
  out->set_known_blocked_cells(state->known_blocked);
  out->set_known_free_cells(snap.known_cells - state->known_blocked);
  out->set_usable(snap.usable);
  const MapSet& maps = belief.prior();
  for (int i = 0; i < maps.size(); ++i) {
    const HypothesisBelief& hb = snap.hypotheses[std::size_t(i)];
    pb::HypothesisBelief* h = out->add_hypotheses();
    h->set_index(i);
    h->set_name(maps.hypothesis(i).name);
    h->set_prior_weight(maps.weight(i));
    h->set_weight(hb.weight);
    h->set_consistent(hb.consistent);
    h->set_wrong_cells(hb.wrong);
    h->set_right_cells(hb.right);
    h->set_negligible(hb.negligible);
  }
  if (include_known_rows) FillKnownRows(belief, maps.rows(), maps.cols(), out);
}

void FillStrategyReport(const StrategyResult& r, const MapSet& maps,
                        const std::vector<double>& opt_lengths, double clairvoyant_bound,
                        bool omit_paths, pb::StrategyReport* out) {
  out->set_label(r.label);
  out->set_strategy(ToProtoStrategy(r.spec.kind));
  out->set_map_index(r.spec.kind == StrategyKind::kMapK ? r.spec.map_index : 0);
  out->set_gamma(r.spec.kind == StrategyKind::kFused ? r.spec.gamma : 0.0);
  out->set_has_path(r.status.ok());
  out->set_status_code(StatusCodeName(r.status.code()));
  out->set_status_message(r.status.message());
  out->set_expansions(r.expansions);
  out->set_seconds(r.seconds);
  out->set_auto_pick(r.auto_pick);
  if (!r.status.ok()) return;
  if (!omit_paths) FillPath(r.planning_path, maps.cols(), out->mutable_planning_path());
  FillTurns(r.planning_turns, out->mutable_planning_turns());
  double cev_sum = 0, cev_weighted = 0;
  for (std::size_t i = 0; i < r.per_hypothesis.size(); ++i) {
    const HypothesisOutcome& o = r.per_hypothesis[i];
    pb::HypothesisOutcome* po = out->add_hypotheses();
    const int idx = int(i);
    po->set_index(idx);
    if (idx < maps.size()) {
      po->set_name(maps.hypothesis(idx).name);
      po->set_weight(maps.weight(idx));
      cev_weighted += maps.weight(idx) * o.cev;
    }
    if (!omit_paths) FillPath(o.obs_path, maps.cols(), po->mutable_obs_path());
    po->set_obs_length(o.obs_length);
    po->set_opt_length(i < opt_lengths.size() ? opt_lengths[i] : o.obs_length - o.closeness.c);
    po->set_closeness(o.closeness.c);
    po->set_closeness_percent(o.closeness.percent);
    po->set_conflicts(o.conflicts);
    FillTurns(o.turns, po->mutable_turns());
    po->set_cev(o.cev);
    cev_sum += o.cev;
  }
  pb::StrategySummary* s = out->mutable_summary();
  s->set_planning_length(r.planning_length);
  s->set_weighted_length(r.weighted_length);
  s->set_redundancy_percent(r.redundancy);
  s->set_clairvoyant_bound(clairvoyant_bound);
  s->set_gap_percent(r.gap);
  s->set_closeness_mean_percent(r.closeness_mean);
  s->set_closeness_std_percent(r.closeness_std);
  if (!r.per_hypothesis.empty()) s->set_cev_mean(cev_sum / double(r.per_hypothesis.size()));
  s->set_cev_weighted(cev_weighted);
}

void FillPlanResponse(const PlanReport& report, const MapSet& maps, bool omit_paths,
                      pb::PlanResponse* out) {
  FillStrategyReport(report.primary, maps, report.opt_lengths, report.clairvoyant_bound, omit_paths,
                     out->mutable_primary());
  for (const StrategyResult& b : report.baselines)
    FillStrategyReport(b, maps, report.opt_lengths, report.clairvoyant_bound, omit_paths,
                       out->add_baselines());
  for (int i = 0; i < maps.size(); ++i) {
    pb::HypothesisReference* h = out->add_hypotheses();
    h->set_index(i);
    h->set_name(maps.hypothesis(i).name);
    h->set_weight(maps.weight(i));
    if (std::size_t(i) < report.opt_paths.size()) {
      if (!omit_paths) FillPath(report.opt_paths[i], maps.cols(), h->mutable_opt_path());
      FillTurns(ComputeTurnStats(report.opt_paths[i], maps.cols()), h->mutable_turns());
    }
    if (std::size_t(i) < report.opt_lengths.size()) h->set_opt_length(report.opt_lengths[i]);
  }
  out->set_clairvoyant_bound(report.clairvoyant_bound);
  out->set_repair(report.repair == RepairRule::kReplan ? pb::REPAIR_RULE_REPLAN
                                                       : pb::REPAIR_RULE_LOCAL);
  out->set_connectivity(report.search.connectivity == Connectivity::kFour ? pb::CONNECTIVITY_FOUR
                                                                          : pb::CONNECTIVITY_EIGHT);
  out->set_heuristic(report.search.heuristic == Heuristic::kEuclidean ? pb::HEURISTIC_EUCLIDEAN
                                                                      : pb::HEURISTIC_MOVE_MODEL);
  out->set_allow_corner_cutting(report.search.allow_corner_cutting);
  out->set_cev_set(report.cev_set);
  out->set_seconds(report.seconds);
  // Exact's optimality depends on the rule (planner.proto, Strategy).
  if (report.primary.spec.kind == StrategyKind::kExact && report.repair == RepairRule::kLocal)
    out->set_note(
        "STRATEGY_EXACT minimises L_w under the replan repair rule; these obs paths use "
        "the local rule, under which exact is not optimal and other strategies may beat "
        "it. Set options.repair = REPAIR_RULE_REPLAN for the optimum exact finds.");
}

}  // namespace rescueplan::api
