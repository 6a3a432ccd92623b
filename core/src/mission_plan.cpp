// Planning under a belief: the effective map set and the mission strategies (mission.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <string>
#include <utility>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/cell_text.h"
#include "rescueplan/core/exact.h"
#include "rescueplan/core/fused_astar.h"
#include "rescueplan/core/mission.h"

namespace rescueplan {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string GammaText(double gamma) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", gamma);
  if (std::fabs(std::strtod(buf, nullptr) - gamma) > 1e-12)
    std::snprintf(buf, sizeof buf, "%.10g", gamma);
  return buf;
}

// Shared request checks of BuildBeliefMapSet and PlanUnderBelief, in the documented order.
Status CheckEnds(const Belief& belief, Cell robot, Cell goal) {
  const MapSet& maps = belief.prior();
  auto inside = [&](Cell c) {
    return c.row >= 0 && c.col >= 0 && c.row < maps.rows() && c.col < maps.cols();
  };
  const std::string size = std::to_string(maps.rows()) + " x " + std::to_string(maps.cols());
  if (!inside(robot))
    return Status::InvalidArgument("robot cell " + FormatCell(robot) + " is outside the " + size +
                                   " grid");
  if (!inside(goal))
    return Status::InvalidArgument("goal " + FormatCell(goal) + " is outside the " + size +
                                   " grid");
  if (robot == goal)
    return Status::InvalidArgument("robot cell equals the goal " + FormatCell(goal));
  if (belief.Known(robot.row * maps.cols() + robot.col) == CellKnowledge::kBlocked)
    return Status::FailedPrecondition("robot cell " + FormatCell(robot) + " is known blocked");
  if (belief.Known(goal.row * maps.cols() + goal.col) == CellKnowledge::kBlocked)
    return Status::FailedPrecondition("goal " + FormatCell(goal) + " is known blocked");
  return Status::Ok();
}

// A* on the known world: with prior fixed obstacles known, else (they wall the goal off)
// without them. kFailedPrecondition when even that has no path.
Result<SearchResult> KnownWorldPath(const Belief& belief, int robot, int goal,
                                    const SearchOptions& options, const StopCheck& stop,
                                    Grid* world_out) {
  AStar astar;
  for (bool fixed_known : {true, false}) {
    Grid world = KnownWorld(belief, fixed_known);
    Result<SearchResult> r = astar.Search(world, robot, goal, options, stop);
    if (r.ok()) {
      if (world_out) *world_out = std::move(world);
      return r;
    }
    if (r.status().code() != StatusCode::kNotFound) return r.status();
  }
  const int cols = belief.prior().cols();
  return Status::FailedPrecondition("goal " + FormatCell(Cell{goal / cols, goal % cols}) +
                                    " cannot be reached from the robot cell " +
                                    FormatCell(Cell{robot / cols, robot % cols}) +
                                    " even with every unknown cell free");
}

// L_w under repair = replan (algorithms.md §5, Formula 9) of `path` over `maps` with fields `d`.
double ReplanExpectedLength(const MapSet& maps, const Path& path,
                            const std::vector<const std::vector<double>*>& d,
                            const SearchOptions& o) {
  const int cols = maps.cols();
  double total = 0;
  for (int i = 0; i < maps.size(); ++i) {
    const Grid& g = maps.grid(i);
    double len = 0, cost = -1;
    for (std::size_t j = 1; j < path.size(); ++j) {
      const int a = path[j - 1], b = path[j];
      const int dr = b / cols - a / cols, dc = b % cols - a % cols;
      if (!g.MoveLegal(a / cols, a % cols, dr, dc, o.allow_corner_cutting)) {
        cost = len + (*d[i])[a];
        break;
      }
      len += (dr != 0 && dc != 0) ? kSqrt2 : 1.0;
    }
    total += maps.weight(i) * (cost < 0 ? len : cost);
  }
  return total;
}

// Everything one plan under the belief shares.
struct PlanContext {
  const Belief& belief;
  int robot, goal;
  const PlanOptions& options;
  const StopCheck& stop;
  BeliefMapSet bms;
  std::vector<GoalField> own_fields;          // when no BeliefFields were given
  std::vector<const std::vector<double>*> d;  // per effective hypothesis
  AStar astar;
};

Status EnsureFields(PlanContext& ctx, const BeliefFields* fields) {
  if (!ctx.d.empty()) return Status::Ok();
  const MapSet& m = *ctx.bms.maps;
  for (int k = 0; k < m.size(); ++k) {
    if (fields != nullptr && !ctx.bms.fallback) {
      ctx.d.push_back(&fields->field(ctx.bms.source[k]).distances());
      continue;
    }
    Result<GoalField> f = GoalField::Compute(m.grid(k), ctx.goal, ctx.options.search, ctx.stop);
    if (!f.ok()) return f.status();
    ctx.own_fields.push_back(std::move(f).value());
  }
  for (const GoalField& f : ctx.own_fields) ctx.d.push_back(&f.distances());
  return Status::Ok();
}

int MostLikelyIndex(const MapSet& m) {
  int best = 0;
  for (int k = 1; k < m.size(); ++k)
    if (m.weight(k) > m.weight(best)) best = k;
  return best;
}

// One candidate plan: its path, or the status saying why it has none.
Result<Path> CandidatePath(PlanContext& ctx, const MissionStrategy& s, const BeliefFields* fields) {
  const MapSet& m = *ctx.bms.maps;
  const SearchOptions& so = ctx.options.search;
  switch (s.kind) {
    case MissionStrategyKind::kFreeSpace: {
      Result<SearchResult> r =
          KnownWorldPath(ctx.belief, ctx.robot, ctx.goal, so, ctx.stop, nullptr);
      if (!r.ok()) return r.status();
      return std::move(r->path);
    }
    case MissionStrategyKind::kMostLikely:
    case MissionStrategyKind::kPessimistic: {
      const Grid& g =
          s.kind == MissionStrategyKind::kMostLikely ? m.grid(MostLikelyIndex(m)) : m.any_blocked();
      Result<SearchResult> r = ctx.astar.Search(g, ctx.robot, ctx.goal, so, ctx.stop);
      if (!r.ok()) return r.status();
      return std::move(r->path);
    }
    case MissionStrategyKind::kFused: {
      FusedAStar fused;
      Result<FusedResult> r =
          fused.Search(m, ctx.robot, ctx.goal, so, s.gamma, ctx.stop, kFusedMinRelativeWeight);
      if (!r.ok()) return r.status();
      return std::move(r->planning_path);
    }
    case MissionStrategyKind::kExact: {
      if (Status st = EnsureFields(ctx, fields); !st.ok()) return st;
      Result<ExactResult> r = ExactPlanWithFields(m, ctx.robot, ctx.goal, so,
                                                  ctx.options.exact_state_budget, ctx.d, ctx.stop);
      if (!r.ok()) return r.status();
      return std::move(r->planning_path);
    }
    case MissionStrategyKind::kAuto: break;
  }
  return Status::Internal("auto is not a candidate of itself");
}

bool Aborts(const Status& s) {
  return s.code() == StatusCode::kDeadlineExceeded || s.code() == StatusCode::kCancelled;
}

// The order a strategy falls back through when it has no path (docs/decisions.md).
std::vector<MissionStrategy> FallbackChain(const MissionStrategy& s) {
  const MissionStrategy ml{MissionStrategyKind::kMostLikely, 1.0};
  switch (s.kind) {
    case MissionStrategyKind::kPessimistic: return {s, ml};
    case MissionStrategyKind::kFused: return {s, ml};
    case MissionStrategyKind::kExact: return {s, {MissionStrategyKind::kFused, s.gamma}, ml};
    default: return {s};
  }
}

// Auto: exact when it fits its budget (it minimises L_w under replan over every path that
// algorithms.md §7.1 admits, those whose every step keeps some hypothesis alive; a candidate that
// steps where every used hypothesis is blocked is outside that set: algorithms.md §10.7);
// otherwise the least L_w among fused(gamma), fused(1.0), most likely,
// pessimistic and FREESPACE, ties (within kCostEpsilon) to the earlier of that order.
Status PlanAuto(PlanContext& ctx, const BeliefFields* fields, double gamma, MissionPlan* out) {
  Result<Path> exact = CandidatePath(ctx, {MissionStrategyKind::kExact, gamma}, fields);
  if (exact.ok()) {
    out->path = std::move(exact).value();
    out->auto_pick = "exact";
    return Status::Ok();
  }
  if (Aborts(exact.status())) return exact.status();
  if (Status st = EnsureFields(ctx, fields); !st.ok()) return st;
  std::vector<MissionStrategy> candidates = {{MissionStrategyKind::kFused, gamma}};
  if (std::fabs(gamma - 1.0) > 1e-12) candidates.push_back({MissionStrategyKind::kFused, 1.0});
  candidates.push_back({MissionStrategyKind::kMostLikely, 1.0});
  candidates.push_back({MissionStrategyKind::kPessimistic, 1.0});
  candidates.push_back({MissionStrategyKind::kFreeSpace, 1.0});
  double best = kInf;
  for (const MissionStrategy& c : candidates) {
    Result<Path> p = CandidatePath(ctx, c, fields);
    if (!p.ok()) {
      if (Aborts(p.status())) return p.status();
      continue;
    }
    const double lw = ReplanExpectedLength(*ctx.bms.maps, *p, ctx.d, ctx.options.search);
    if (lw < best - kCostEpsilon) {
      best = lw;
      out->path = std::move(p).value();
      out->auto_pick = MissionStrategyLabel(c);
    }
  }
  if (out->path.empty()) return Status::Internal("auto: no candidate found a path");
  return Status::Ok();
}

}  // namespace

const char* HypothesisUseName(HypothesisUse u) {
  switch (u) {
    case HypothesisUse::kUsed: return "used";
    case HypothesisUse::kNegligible: return "negligible";
    case HypothesisUse::kRobotCellBlocked: return "robot_cell_blocked";
    case HypothesisUse::kGoalUnreachable: return "goal_unreachable";
  }
  return "unknown";
}

std::string MissionStrategyLabel(const MissionStrategy& s) {
  switch (s.kind) {
    case MissionStrategyKind::kFreeSpace: return "freespace";
    case MissionStrategyKind::kMostLikely: return "most_likely";
    case MissionStrategyKind::kPessimistic: return "pessimistic";
    case MissionStrategyKind::kFused: return "fused(" + GammaText(s.gamma) + ")";
    case MissionStrategyKind::kExact: return "exact";
    case MissionStrategyKind::kAuto: return "auto";
  }
  return "unknown";
}

Result<BeliefMapSet> BuildBeliefMapSet(const Belief& belief, Cell robot_cell, Cell goal_cell,
                                       const SearchOptions& options, const BeliefFields* fields,
                                       const StopCheck& stop) {
  if (Status s = CheckEnds(belief, robot_cell, goal_cell); !s.ok()) return s;
  const MapSet& prior = belief.prior();
  const int robot = robot_cell.row * prior.cols() + robot_cell.col;
  const int goal = goal_cell.row * prior.cols() + goal_cell.col;
  const BeliefSnapshot snap = belief.Snapshot();
  BeliefMapSet out;
  MapSetInput in = InputLike(prior);
  std::vector<double> weights;
  AStar astar;
  for (int i = 0; i < prior.size(); ++i) {
    const HypothesisBelief& h = snap.hypotheses[i];
    if (h.negligible) {
      out.use.push_back(HypothesisUse::kNegligible);
      continue;
    }
    // With fields their grids are read in place; without, each plan makes its own.
    Grid own = fields != nullptr ? Grid() : EffectiveGrid(belief, i);
    const Grid& g = fields != nullptr ? fields->grid(i) : own;
    HypothesisUse use = HypothesisUse::kUsed;
    if (g.Blocked(robot)) {
      use = HypothesisUse::kRobotCellBlocked;
    } else if (fields != nullptr) {
      if (!std::isfinite(fields->field(i).distances()[robot]))
        use = HypothesisUse::kGoalUnreachable;
    } else {
      Result<SearchResult> r = astar.Search(g, robot, goal, options, stop);
      if (!r.ok() && r.status().code() != StatusCode::kNotFound) return r.status();
      if (!r.ok()) use = HypothesisUse::kGoalUnreachable;
    }
    out.use.push_back(use);
    if (use != HypothesisUse::kUsed) continue;
    out.source.push_back(i);
    weights.push_back(h.weight);
    if (fields == nullptr)
      in.hypotheses.push_back({prior.hypothesis(i).name, h.weight, std::move(own)});
  }
  if (out.source.empty()) {
    out.fallback = true;
    out.fallback_reason = !snap.usable ? "every hypothesis is eliminated (zero posterior)"
                                       : "no hypothesis can reach the goal from the robot cell";
    Grid world;
    Result<SearchResult> r = KnownWorldPath(belief, robot, goal, options, stop, &world);
    if (!r.ok()) return r.status();
    in.hypotheses.clear();
    in.hypotheses.push_back({"known_world", 1.0, std::move(world)});
  } else if (fields != nullptr) {
    // The fields keep the effective map set between plans (no copy of N grids when warm).
    Result<std::shared_ptr<const MapSet>> m = fields->EffectiveMapSet(prior, out.source, weights);
    if (!m.ok()) return Status::Internal("effective map set: " + m.status().message());
    out.maps = std::move(m).value();
    return out;
  }
  Result<MapSet> m = MapSet::Create(std::move(in));
  if (!m.ok()) return Status::Internal("effective map set: " + m.status().message());
  out.maps = std::make_shared<const MapSet>(std::move(m).value());
  return out;
}

Result<MissionPlan> PlanUnderBelief(const Belief& belief, Cell robot_cell, Cell goal_cell,
                                    const MissionStrategy& strategy, const PlanOptions& options,
                                    const BeliefFields* fields, const StopCheck& stop) {
  if (Status s = ValidateOptions(options); !s.ok()) return s;
  if (!std::isfinite(strategy.gamma) || strategy.gamma < 1)
    return Status::InvalidArgument("strategy.gamma must be finite and >= 1, got " +
                                   std::to_string(strategy.gamma));
  if (Status s = CheckEnds(belief, robot_cell, goal_cell); !s.ok()) return s;
  if (fields != nullptr &&
      (fields->goal() != goal_cell.row * belief.prior().cols() + goal_cell.col ||
       fields->size() != belief.prior().size() ||
       fields->options().connectivity != options.search.connectivity ||
       fields->options().allow_corner_cutting != options.search.allow_corner_cutting))
    return Status::InvalidArgument("belief fields are for another goal, map set or move model");
  Result<BeliefMapSet> bms =
      BuildBeliefMapSet(belief, robot_cell, goal_cell, options.search, fields, stop);
  if (!bms.ok()) return bms.status();
  const int cols = belief.prior().cols();
  PlanContext ctx{belief,
                  robot_cell.row * cols + robot_cell.col,
                  goal_cell.row * cols + goal_cell.col,
                  options,
                  stop,
                  std::move(bms).value(),
                  {},
                  {},
                  AStar()};
  MissionPlan plan;
  plan.belief_fallback = ctx.bms.fallback;
  plan.fallback_reason = ctx.bms.fallback_reason;
  plan.use = ctx.bms.use;
  plan.weights.assign(std::size_t(belief.prior().size()), 0.0);
  for (std::size_t k = 0; k < ctx.bms.source.size(); ++k)
    plan.weights[std::size_t(ctx.bms.source[k])] = ctx.bms.maps->weight(int(k));
  if (ctx.bms.fallback) {
    // Every strategy reduces to A* on the known world when no hypothesis is usable.
    Result<SearchResult> r =
        ctx.astar.Search(ctx.bms.maps->grid(0), ctx.robot, ctx.goal, options.search, stop);
    if (!r.ok()) return r.status();
    plan.path = std::move(r->path);
    plan.planner =
        MissionStrategyLabel(strategy) + " on the known world (" + ctx.bms.fallback_reason + ")";
  } else if (strategy.kind == MissionStrategyKind::kAuto) {
    if (Status s = PlanAuto(ctx, fields, strategy.gamma, &plan); !s.ok()) return s;
    plan.planner = "auto: " + plan.auto_pick;
  } else {
    std::vector<MissionStrategy> chain = FallbackChain(strategy);
    Status last;
    for (std::size_t k = 0; k < chain.size() && plan.path.empty(); ++k) {
      Result<Path> p = CandidatePath(ctx, chain[k], fields);
      if (!p.ok()) {
        if (Aborts(p.status()) || p.status().code() == StatusCode::kFailedPrecondition)
          return p.status();
        plan.planner +=
            MissionStrategyLabel(chain[k]) + " had no path (" + p.status().message() + "); ";
        last = p.status();
        continue;
      }
      plan.path = std::move(p).value();
      plan.strategy_fallback = k > 0;
      plan.planner += MissionStrategyLabel(chain[k]);
    }
    if (plan.path.empty())
      return Status::Internal("no mission strategy found a path: " + last.message());
  }
  plan.length = PathLengthCells(plan.path, cols);
  if (Status s = EnsureFields(ctx, fields); !s.ok()) return s;
  plan.expected_length = ReplanExpectedLength(*ctx.bms.maps, plan.path, ctx.d, options.search);
  return plan;
}

Result<double> ExpectedLengthUnderBelief(const Belief& belief, const Path& path, Cell goal_cell,
                                         const SearchOptions& options, const BeliefFields* fields,
                                         const StopCheck& stop) {
  const int cols = belief.prior().cols();
  if (path.size() < 2 || path.back() != goal_cell.row * cols + goal_cell.col)
    return Status::InvalidArgument("the path must have two or more cells and end at the goal");
  const Cell robot{path.front() / cols, path.front() % cols};
  if (fields != nullptr && fields->goal() != path.back())
    return Status::InvalidArgument("belief fields are for another goal");
  Result<BeliefMapSet> bms = BuildBeliefMapSet(belief, robot, goal_cell, options, fields, stop);
  if (!bms.ok()) return bms.status();
  PlanOptions plan_options;
  plan_options.search = options;
  PlanContext ctx{belief, path.front(), path.back(), plan_options, stop, std::move(bms).value(),
                  {},     {},           AStar()};
  if (Status s = EnsureFields(ctx, fields); !s.ok()) return s;
  return ReplanExpectedLength(*ctx.bms.maps, path, ctx.d, options);
}

}  // namespace rescueplan
